"""agents: the mind of one robot, and everything an agent process needs to speak.

The bottom layer: imports nothing of ``world``, ``observer``, ``firmware_bridge`` or
``daedalus``. The project's version is defined here once (pyproject.toml reads it),
so every layer can stamp its records with it.
"""

__version__ = "0.1.0"
