"""The plain tick compiled: one numba call per perception instead of the Python path.

With a hundred agent processes on two cores every tick of every agent runs with cold
caches, and each step of the Python tick (the record's checks, the controller, the
action record) then costs many times its warm price (docs/distributed.md, "The tick
messages"). Compiled, reading, validating and answering a perception is one call that
touches a few cache lines: ``agents.plane.answer_record``, compiled from the same source
the Python path runs, so the two give the same command bit for bit.

- :func:`load` imports numba and returns the compiled function (from numba's on-disk
  cache when filled: ``world.warm`` fills it beside a world's kernels); the agent calls
  it on a thread of its own after joining, and ticks on the Python path until then.
- :class:`CompiledTick` holds one robot's arguments and scratch arrays; calling it on a
  perception's bytes gives ``(action bytes, tick, command)`` or None (the Python path
  then reads the record: it has the last word on validity and on the error's words).
"""

from __future__ import annotations

import fcntl
import os
import struct
import tempfile
import threading

import numpy as np

from agents import plane
from agents.protocol import codec, tick

SCRATCH_FLOATS = 4096  # a larger perception (over about 1,300 neighbours) takes the Python path
_LOCK = threading.Lock()
_COMPILED = None
_CMD = struct.Struct("<2d")
LOCK_FILE = os.path.join(tempfile.gettempdir(), "daedalus-tick-kernel.lock")


def _dispatcher():
    """The numba dispatcher of ``answer_record`` (not compiled yet), made once."""
    global _COMPILED
    with _LOCK:
        if _COMPILED is None:
            # lazy: numba (about 0.3 s and 60 MB) loads only for an agent that uses it
            import numba as nb
            from numba.extending import register_jitable  # lazy: with numba, above

            for fn in (plane.pair_builtin, plane.plane_command, plane._uint,
                       plane._field_finite):
                register_jitable(fn)
            _COMPILED = nb.njit(cache=True, error_model="numpy")(plane.answer_record)
        return _COMPILED


def cached() -> bool | None:
    """Whether numba's on-disk cache holds the compiled tick (None: cannot tell)."""
    try:
        return bool(_dispatcher()._cache._cache_file._load_index())
    except Exception:  # noqa: BLE001  (numba's internals changed: cannot tell)
        return None


def load():
    """The compiled ``answer_record``, compiled (a few seconds) or loaded from the cache
    (well under a second) by one throwaway call. On an empty cache one process of the
    machine compiles at a time (a lock file): a hundred agents starting together then
    compile once and load it, instead of compiling a hundred times over."""
    fn = _dispatcher()
    if cached():
        _first_call(fn)
        return fn
    try:
        lock = open(LOCK_FILE, "a")  # noqa: SIM115  (held across the compile below)
    except OSError:  # another user's lock file: compile without it
        _first_call(fn)
        return fn
    with lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes
        _first_call(fn)
    return fn


def _first_call(fn) -> None:
    CompiledTick(fn, "warm", 0, (plane.LJ, 0, 0, 0), (1.0, 0.0, 1.0, 1.0, 1.0), [0.0] * 13,
                 0, 1000.0, 0.0, 0)(b"")


def robot_ints(ints, spin: int, ident: int, run_b: bytes) -> np.ndarray:
    """``answer_record``'s ints: the controller's, the robot's spin and id, the wire's
    limits (``plane.L_*``), the run's bytes."""
    out = np.zeros(plane.I_RUN + len(run_b), np.int64)
    out[:plane.I_SPIN] = ints
    out[plane.I_SPIN], out[plane.I_ID] = spin, ident
    out[plane.L_MESSAGE] = codec.MAX_MESSAGE
    out[plane.L_ID] = codec.MAX_ID
    out[plane.L_TICK] = tick.MAX_TICK
    out[plane.L_NEIGHBOURS] = codec.MAX_NEIGHBOURS
    out[plane.L_OBSTACLES] = codec.MAX_OBSTACLES
    out[plane.L_RUN] = tick.MAX_RUN
    out[plane.L_CMD_AT] = tick.ACTION.size + len(run_b)
    out[plane.L_TICK_AT] = tick.TICK_AT
    out[plane.I_RUN:] = np.frombuffer(run_b, np.uint8)
    return out


class CompiledTick:
    """Robot ``ident``'s compiled plain tick on run ``run``: ``ints`` and ``reals`` as
    ``plane.plane_command`` takes them (``mind_one.plane_ints``/``plane_reals``),
    ``genes`` its rules, ``spin``, and its fixed self-report (worthiness, mutation rate,
    rules version) for the action record."""

    def __init__(self, fn, run: str, ident: int, ints, reals, genes, spin: int,
                 worthiness: float, mutation_rate: float, rules_version: int) -> None:
        run_b = run.encode()
        self._out = np.frombuffer(bytearray(tick.ActionMsg(
            run, 0, ident, [0.0, 0.0], worthiness=worthiness, mutation_rate=mutation_rate,
            rules_version=rules_version).encode()), np.uint8)
        self._cmd_at = tick.ACTION.size + len(run_b)
        self._args = (robot_ints(ints, spin, ident, run_b), np.array(reals, np.float64),
                      np.array(genes, np.float64), np.zeros(SCRATCH_FLOATS),
                      np.zeros(SCRATCH_FLOATS, np.int64), np.zeros(SCRATCH_FLOATS, np.int64),
                      self._out)
        # The compiled entry point of this one signature skips the dispatcher's type
        # matching (a large part of a cold call); the dispatcher if numba has none.
        fn(*self._args, b"")
        sigs = [sig for sig in fn.overloads if "bytes" in str(sig[-1])]
        self._fn = fn.overloads[sigs[0]].entry_point if len(sigs) == 1 else fn

    def __call__(self, data: bytes) -> tuple[bytes, int, tuple] | None:
        """``(action record, tick, command)`` answering perception ``data``, or None."""
        if type(data) is not bytes:  # the entry point takes exactly bytes
            return None
        t = self._fn(*self._args, data)
        if t < 0:
            return None
        out = self._out.tobytes()
        return out, t, _CMD.unpack_from(out, self._cmd_at)
