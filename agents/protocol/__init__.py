"""The wire: key expressions, messages, and the Zenoh transport settings.

``agents`` may import this package and nothing else of ``world``. It imports neither
numba nor the engine, so agent processes stay light.
"""

from agents.protocol.messages import SCHEMA_VERSION, ProtocolError

__all__ = ["SCHEMA_VERSION", "ProtocolError"]
