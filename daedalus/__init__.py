"""daedalus: distributed evolution for swarm robotics.

The version is defined once, in ``agents`` (the bottom layer, so the world can stamp
its records without importing the CLI package); pyproject.toml reads it there.
"""

from agents import __version__

__all__ = ["__version__"]
