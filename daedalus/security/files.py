"""Files only their owner can read: 0700 directories, 0600 files, never half-written."""

from __future__ import annotations

import os
import stat
from pathlib import Path


class CredentialsError(ValueError):
    """Credentials that are missing, unreadable or too open: one line for the user."""


def private_dir(path: Path) -> Path:
    """``path`` as a directory of mode 0700 (made if missing; an existing one tightened)."""
    path.mkdir(mode=0o700, parents=True, exist_ok=True)
    os.chmod(path, 0o700)  # mkdir's mode is filtered by the umask
    return path


def write_private(path: Path, data: bytes | str) -> Path:
    """Write ``data`` to ``path`` with mode 0600 from the first byte on (a temporary
    file renamed over it: a reader sees the old file or the whole new one)."""
    raw = data.encode() if isinstance(data, str) else data
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o600)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def read_private(path: Path) -> bytes:
    """The bytes of a file that must be private to its owner (like ssh's keys: a file
    others may read is refused, since its secret may already be known)."""
    try:
        st = path.stat()
        data = path.read_bytes()
    except FileNotFoundError:
        raise CredentialsError(f"{path}: no such file") from None
    except PermissionError:
        raise CredentialsError(f"{path}: not readable by you (permission denied)") from None
    except OSError as exc:
        raise CredentialsError(f"{path}: unreadable ({exc.strerror})") from None
    if st.st_mode & (stat.S_IRWXG | stat.S_IRWXO):
        raise CredentialsError(f"{path}: readable by others (mode {stat.S_IMODE(st.st_mode):o}); "
                               f"chmod 600 it, and replace its passwords if others read them")
    return data
