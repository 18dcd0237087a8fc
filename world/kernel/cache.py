"""numba's on-disk cache of the kernels, kept in step with every kernel source file.

numba keys a cached function on the file that defines it (its modification time and
size), not on the files of the functions it inlines or calls: the fused step of
``world/kernel/step.py`` inlines the pieces of ``world/kernel/motion.py``, and a change
there alone would leave the old machine code in use. So a digest of every kernel source
of ``world/kernel/`` (and numba's version) is kept beside the cache; when it differs, the
cache index of every compiled kernel function is emptied once, before any is loaded
(``world.kernel`` does it on import, for all its modules), and the kernels compile anew
on their first call.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

STAMP = "daedalus-kernel-sources.sha256"
# the package's modules that hold compiled code (the others choose or build kernels)
SOURCES = sorted(p for p in Path(__file__).parent.glob("*.py") if "@nb.njit" in p.read_text())


def sources_digest() -> str:
    """sha256 of every ``world/kernel/*.py`` file's bytes and numba's version."""
    h = hashlib.sha256(numba.__version__.encode())
    for path in SOURCES:
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _dispatchers(modules) -> list:
    out = []
    for module in modules:
        for value in vars(module).values():
            cache = getattr(value, "_cache", None)
            if getattr(value, "py_func", None) is not None and hasattr(cache, "flush") \
                    and getattr(value.py_func, "__module__", None) == module.__name__:
                out.append(value)
    return out


def _read(stamp: Path) -> str | None:
    """The stamp's digest; None when there is none yet (a fresh cache, or one written
    before the stamp existed)."""
    try:
        return stamp.read_text().strip()
    except OSError:
        return None


def stamp_name(anchor) -> str:
    """The stamp's file name: one per anchor, so each caller that drops its own stale
    kernels sees the change."""
    return f"{anchor.py_func.__module__}.{STAMP}"


def drop_stale(modules, anchor) -> bool:
    """Empty the cache of every cached kernel function of ``modules`` if the sources
    changed since the stamp beside ``anchor``'s cache was written; True if it did.
    A cache that cannot be read or written (a read-only install) is left alone: numba
    then compiles in memory, as it would anyway."""
    try:
        folder = Path(anchor._cache.cache_path)
    except (AttributeError, TypeError):  # no on-disk cache (cache=False, or numba's layout)
        return False
    stamp = folder / stamp_name(anchor)
    digest = sources_digest()
    if _read(stamp) == digest:
        return False
    try:
        for fn in _dispatchers(modules):
            fn._cache.flush()
        folder.mkdir(parents=True, exist_ok=True)
        tmp = folder / f".{STAMP}.{os.getpid()}"
        tmp.write_text(digest + "\n")
        os.replace(tmp, stamp)  # atomic: a process starting beside this one reads all or none
    except OSError:
        return False
    return True
