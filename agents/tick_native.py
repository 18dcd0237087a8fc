"""The plain tick compiled to a small shared library: one C call per perception.

With a hundred agent processes on two cores every tick of every agent runs with cold
caches, and each step of the Python tick (the record's checks, the controller, the
action record) then costs many times its warm price (docs/distributed.md, "The tick
messages"). Compiled, reading, validating and answering a perception is one call that
touches a few cache lines.

The library is ``agents.plane.answer_record``, the source the Python path runs, compiled
by numba once per machine and source (so the two give the same command bit for bit) and
linked by the C compiler into ``plain-tick-<hash>.so`` under the kernel cache
(``$DAEDALUS_KERNEL_CACHE``, else ``$XDG_CACHE_HOME/daedalus/kernels`` or
``~/.cache/daedalus/kernels``). An agent only loads it with ``ctypes``: no numba in the
agent process, a millisecond to load, no memory to speak of.

- :func:`build` compiles it (numba and a C compiler ``cc``; a few seconds), one process
  of the machine at a time (a lock file), so a hundred agents starting together on an
  empty cache build it once; ``world.warm`` builds it beside a world's kernels.
- :func:`load` opens it (building it first if it is missing); :class:`NativeTick`
  holds one robot's arguments and calls it.

The hash covers this file, ``agents/plane.py``, numba's and llvmlite's versions and the
CPU the code is compiled for (the host's: the library is built where it runs).
"""

from __future__ import annotations

import ctypes
import fcntl
import functools
import hashlib
import json
import os
import platform
import shutil
import struct
import subprocess
import tempfile
from importlib import metadata
from pathlib import Path
from typing import NamedTuple

import numpy as np

from agents import plane
from agents.protocol import codec, tick

SCRATCH_FLOATS = 4096  # a larger perception (over about 1,300 neighbours) takes the Python path
_CMD = struct.Struct("<2d")
_LOADED: dict[str, object] = {}
# numba's compiled code names these helpers of its runtime on paths that raise or free
# memory; the tick does neither (no allocation, no exception), so they are never
# reached: each one stops the process loudly rather than go on wrong.
_STUBS = r"""
#include <stdio.h>
#include <stdlib.h>
static void unreachable(const char *name) {
    fprintf(stderr, "daedalus plain tick: numba runtime helper %s reached\n", name);
    abort();
}
void NRT_Free(void *p) { unreachable("NRT_Free"); }
void NRT_MemInfo_call_dtor(void *m) { unreachable("NRT_MemInfo_call_dtor"); }
void numba_do_raise(void *e) { unreachable("numba_do_raise"); }
int numba_gil_ensure(void *s) { unreachable("numba_gil_ensure"); return 0; }
void numba_gil_release(void *s) { unreachable("numba_gil_release"); }
void *numba_runtime_build_excinfo_struct(void *a, void *b) {
    unreachable("numba_runtime_build_excinfo_struct"); return 0; }
void *numba_unpickle(const char *d, int n, const char *h) {
    unreachable("numba_unpickle"); return 0; }

/* The call an agent makes per perception: three arguments, a pointer, a buffer and an
   int, none converted through argtypes (measured warm: fourteen converted arguments
   took longer than the tick they called). a: the entry's address, then its first
   twelve arguments as 64-bit words (NativeTick's argument block). */
typedef long long (*daedalus_entry)(void *, long long, void *, void *, long long, void *,
                                    void *, void *, void *, long long, void *, long long,
                                    const char *, long long);
long long daedalus_plain_tick(const long long *a, const char *rec, int size) {
    daedalus_entry f = (daedalus_entry)a[0];
    return f((void *)a[1], a[2], (void *)a[3], (void *)a[4], a[5], (void *)a[6],
             (void *)a[7], (void *)a[8], (void *)a[9], a[10], (void *)a[11], a[12],
             rec, (long long)size);
}
"""


class Library(NamedTuple):
    """The loaded library: ``entry``, the address of the compiled ``answer_record``
    (ints, n ints, reals, genes, n genes, f, f as bytes, ids, spins, scratch size, out,
    out size, the perception record, its size); ``call``, the C function an agent calls
    with an argument block (``NativeTick``), a record and its size."""

    entry: int
    call: object


class NativeError(RuntimeError):
    """The library cannot be built or loaded here (no numba, no C compiler, ...)."""


def cache_dir() -> Path:
    """Where compiled kernels are kept (the world's user-law steps too)."""
    env = os.environ.get("DAEDALUS_KERNEL_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "daedalus" / "kernels"


def _versions() -> str:
    out = []
    for name in ("numba", "llvmlite"):
        try:
            out.append(f"{name} {metadata.version(name)}")
        except metadata.PackageNotFoundError:
            out.append(f"{name} none")
    return ", ".join(out)


@functools.cache
def library_path() -> Path:
    """The library of this source, these compilers and this machine (computed once per
    process: it reads two files and two packages' metadata)."""
    h = hashlib.sha256()
    for f in (Path(plane.__file__), Path(__file__)):
        h.update(f.read_bytes())
    h.update(_versions().encode())
    h.update(f"{platform.machine()} {_cpu_name()}".encode())
    return cache_dir() / f"plain-tick-{h.hexdigest()[:20]}.so"


def _cpu_name() -> str:
    """The CPU the library is compiled for: llvm's name of the host's (read from
    /proc/cpuinfo's model line where llvmlite is not installed: the name only keys the
    cache, a build always asks llvmlite)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith(("model name", "CPU part")):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def build(path: Path | None = None) -> Path:
    """Compile the library into ``path`` (default :func:`library_path`) unless another
    process did meanwhile; NativeError if it cannot be built here."""
    path = path or library_path()
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.with_suffix(".lock"), "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # one builder at a time; released on close
        if path.is_file() and path.with_suffix(".json").is_file():
            return path
        cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
        if cc is None:
            raise NativeError("no C compiler (cc) to link the plain tick")
        try:
            obj, name = _object_code()
        except ImportError as exc:
            raise NativeError(f"numba is not installed ({exc})") from None
        with tempfile.TemporaryDirectory(dir=path.parent) as tmp:
            t = Path(tmp)
            (t / "tick.o").write_bytes(obj)
            (t / "stubs.c").write_text(_STUBS)
            run = subprocess.run([cc, "-shared", "-fPIC", "-O2", "-o", str(t / "tick.so"),
                                  str(t / "tick.o"), str(t / "stubs.c"), "-lm"],
                                 capture_output=True, text=True, timeout=120)
            if run.returncode != 0:
                raise NativeError(f"linking the plain tick failed: {run.stderr.strip()[:300]}")
            (t / "tick.json").write_text(json.dumps({"symbol": name, "built_by": _versions()}))
            os.replace(t / "tick.json", path.with_suffix(".json"))
            os.replace(t / "tick.so", path)
    return path


def _object_code() -> tuple[bytes, str]:
    """(relocatable object code, its function's symbol) of ``answer_record`` behind a
    C entry point taking pointers and sizes, for this machine's CPU. No fastmath: FMA
    contraction would change the last bit."""
    # lazy: numba and llvmlite only where the library is built, never in a ticking agent
    import llvmlite.binding as llvm
    import numba as nb  # lazy: as above
    from numba import types  # lazy: as above
    from numba.extending import register_jitable  # lazy: as above

    for fn in (plane.pair_builtin, plane.plane_command, plane._uint, plane._field_finite,
               plane.answer_record):
        register_jitable(fn)
    answer = plane.answer_record
    p = types.CPointer
    i8, f8, u8 = types.int64, types.float64, types.uint8
    sig = i8(p(i8), i8, p(f8), p(f8), i8, p(f8), p(u8), p(i8), p(i8), i8, p(u8), i8, p(u8), i8)

    def entry(ints, n_ints, reals, g, n_g, f, fb, ids, spins, cap, out, n_out, rec, size):
        return answer(nb.carray(ints, n_ints), nb.carray(reals, 5), nb.carray(g, n_g),
                      nb.carray(f, cap), nb.carray(fb, 8 * cap), nb.carray(ids, cap),
                      nb.carray(spins, cap), nb.carray(out, n_out), nb.carray(rec, size))

    cf = nb.cfunc(sig, error_model="numpy")(entry)
    module = llvm.parse_assembly(cf._library.get_llvm_str())
    module.verify()
    machine = llvm.Target.from_default_triple().create_target_machine(
        cpu=llvm.get_host_cpu_name(), features=llvm.get_host_cpu_features().flatten(),
        opt=2, reloc="pic", codemodel="default")
    return machine.emit_object(module), cf.native_name


def load(build_missing: bool = True) -> Library:
    """The library (:class:`Library`), building it first if it is missing and
    ``build_missing``; NativeError if it cannot be had."""
    path = library_path()
    key = str(path)
    if key in _LOADED:
        return _LOADED[key]
    if not (path.is_file() and path.with_suffix(".json").is_file()):
        if not build_missing:
            raise NativeError(f"{path} is not built")
        build(path)
    try:
        symbol = json.loads(path.with_suffix(".json").read_text())["symbol"]
        lib = ctypes.CDLL(str(path))
        entry = ctypes.cast(getattr(lib, symbol), ctypes.c_void_p).value
        call = lib.daedalus_plain_tick
    except (OSError, ValueError, KeyError, AttributeError) as exc:
        raise NativeError(f"cannot load {path}: {exc}") from None
    call.restype = ctypes.c_int64  # no argtypes: each one would be converted every call
    _LOADED[key] = got = Library(entry, call)
    return got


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


class NativeTick:
    """Robot ``ident``'s compiled plain tick on run ``run``: ``ints`` and ``reals`` as
    ``plane.plane_command`` takes them (``mind_one.plane_ints``/``plane_reals``),
    ``genes`` its rules, ``spin``, and its fixed self-report (worthiness, mutation rate,
    rules version) for the action record. Calling it on a perception's bytes gives
    ``(action record, tick, command)``, or None: the Python path then reads the record
    (it has the last word on validity and on the error's words)."""

    def __init__(self, lib: Library, run: str, ident: int, ints, reals, genes, spin: int,
                 worthiness: float, mutation_rate: float, rules_version: int) -> None:
        run_b = run.encode()
        out = np.frombuffer(bytearray(tick.ActionMsg(
            run, 0, ident, [0.0, 0.0], worthiness=worthiness, mutation_rate=mutation_rate,
            rules_version=rules_version).encode()), np.uint8)
        ints = robot_ints(ints, spin, ident, run_b)
        reals = np.array(reals, np.float64)
        genes = np.array(genes, np.float64)
        f = np.zeros(SCRATCH_FLOATS)
        ids = np.zeros(SCRATCH_FLOATS, np.int64)
        spins = np.zeros(SCRATCH_FLOATS, np.int64)
        # the argument block daedalus_plain_tick hands on: the entry, then its arguments
        block = np.array([lib.entry, ints.ctypes.data, ints.size, reals.ctypes.data,
                          genes.ctypes.data, genes.size, f.ctypes.data, f.ctypes.data,
                          ids.ctypes.data, spins.ctypes.data, SCRATCH_FLOATS,
                          out.ctypes.data, out.size], np.uint64).view(np.int64)
        self._keep = (ints, reals, genes, f, ids, spins, out, block)  # what the block names
        self._block = ctypes.c_void_p(block.ctypes.data)
        self._out = out
        self._cmd_at = tick.ACTION.size + len(run_b)
        self._fn = lib.call
        # what agents.lifecycle.fast_callback calls, without a Python frame of this class
        self.parts = (lib.call, self._block, out, _CMD.unpack_from, self._cmd_at)

    def __call__(self, data: bytes) -> tuple[bytes, int, tuple] | None:
        if type(data) is not bytes or len(data) > codec.MAX_MESSAGE:
            return None  # the C side reads exactly a bytes object's buffer, its size an int
        t = self._fn(self._block, data, len(data))
        if t < 0:
            return None
        out = self._out.tobytes()
        return out, t, _CMD.unpack_from(out, self._cmd_at)
