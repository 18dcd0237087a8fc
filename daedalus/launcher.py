"""Start agent processes on this machine and keep track of them: one per robot, or one
per K robots (``per_process``: ``daedalus agent --ids``, ``agents.host``).

Agents are started with ``subprocess`` (never ``fork``: a Zenoh session opened after a
fork in a process that holds one hangs). Each agent watches its parent and stops if
the launcher disappears, so a killed launcher leaves nothing running; a normal stop
sends SIGTERM, waits, then SIGKILLs stragglers. The last line an agent wrote on stderr
is kept as its ``reason`` (an agent that cannot find its world says why in one line).
The agents run the launcher's own code (:func:`own_daedalus`), even when it is started
from a folder that holds another checkout of daedalus.
"""

from __future__ import annotations

import asyncio
import os
import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from agents.host import host_name
from agents.protocol.transport import PASSWORD_ENV, agent_env

# The folder that holds the daedalus package this process runs (a checkout, or
# site-packages): the agents it starts import from there first.
CODE_ROOT = Path(__file__).resolve().parents[1]
# Python 3.10 has no -P: the same, by hand (the working directory is sys.path[0] of -c)
_WITHOUT_CWD = ("import runpy, sys; sys.path.pop(0); "
                "runpy.run_module('daedalus', run_name='__main__', alter_sys=True)")


def own_daedalus() -> list[str]:
    """The command that runs this process's own ``daedalus``: ``python -m daedalus``
    without the working directory first on the module path, where a checkout of another
    version would win (with :func:`own_code_env`, which puts :data:`CODE_ROOT` first)."""
    if sys.version_info >= (3, 11):
        return [sys.executable, "-P", "-m", "daedalus"]
    return [sys.executable, "-c", _WITHOUT_CWD]


def own_code_env(env: dict[str, str]) -> dict[str, str]:
    """``env`` with :data:`CODE_ROOT` first on ``PYTHONPATH``, unless it is this
    interpreter's site-packages (found there anyway; put first, it would come before the
    standard library)."""
    import sysconfig  # lazy: only where agents are started

    paths = sysconfig.get_paths()
    if str(CODE_ROOT) in {paths["purelib"], paths["platlib"]}:
        return dict(env)
    before = env.get("PYTHONPATH")
    return {**env, "PYTHONPATH": str(CODE_ROOT) + (os.pathsep + before if before else "")}


def parse_ids(text: str) -> list[int]:
    """``"0-59,70,80-82"`` -> sorted unique ids; raises ValueError on bad input."""
    ids: set[int] = set()
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        lo, sep, hi = part.partition("-")
        try:
            a = int(lo)
            b = int(hi) if sep else a
        except ValueError:
            raise ValueError(f"agent ids {text!r}: expected e.g. 0-59,70") from None
        if a < 0 or b < a:
            raise ValueError(f"agent ids {text!r}: bad range {part!r}")
        if b - a > 100_000:
            raise ValueError(f"agent ids {text!r}: range too large")
        ids.update(range(a, b + 1))
    if not ids:
        raise ValueError("no agent ids given")
    return sorted(ids)


def chunks(ids: list[int], size: int) -> list[list[int]]:
    """``ids`` in consecutive groups of at most ``size`` (the robots of each process)."""
    if size < 1:
        raise ValueError("robots per process must be >= 1")
    return [ids[i:i + size] for i in range(0, len(ids), size)]


def ids_text(ids: list[int]) -> str:
    """``[0, 1, 2, 5]`` -> ``"0-2,5"`` (what :func:`parse_ids` reads back)."""
    parts, i = [], 0
    while i < len(ids):
        j = i
        while j + 1 < len(ids) and ids[j + 1] == ids[j] + 1:
            j += 1
        parts.append(str(ids[i]) if i == j else f"{ids[i]}-{ids[j]}")
        i = j + 1
    return ",".join(parts)


@dataclass
class AgentProc:
    id: int  # the process's first robot
    proc: asyncio.subprocess.Process
    started: float
    returncode: int | None = None
    reason: str = ""  # the last line of its stderr once it has exited
    watcher: asyncio.Future | None = None
    ids: list[int] = field(default_factory=list)  # every robot it runs


@dataclass
class Launcher:
    """Agents ``ids`` of run ``run`` (None: each joins the only world) connecting to
    ``connect``.

    extra: more ``daedalus agent`` arguments; log_dir: one log file per process (else
    only the last line of their stderr is kept); on_exit(id, code) is called as each
    one exits, its ``procs[id].reason`` already set. per_process: robots per process
    (> 1: hosts, keyed by their first robot's id; ``per_agent_extra`` then gets that id
    and the host's name is ``agents.host.host_name`` of its robots).
    """

    ids: list[int]
    connect: str
    run: str | None
    extra: list[str] = field(default_factory=list)
    log_dir: Path | None = None
    on_exit: Callable[[int, int], None] | None = None
    per_agent_extra: Callable[[int], list[str]] | None = None
    nice: int = 0
    # Wraps agent k's command, e.g. ``ip netns exec HOST ...`` to start it in another
    # network namespace (a "host"; the benchmark's --netns mode).
    wrap: Callable[[int, list[str]], list[str]] | None = None
    per_process: int = 1
    # The run's credentials (daedalus.security.credentials): each process logs in as its
    # own user (agent-K, or its host's group) with its own password in its environment.
    credentials: object | None = None
    procs: dict[int, AgentProc] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.groups = {g[0]: g for g in chunks(list(self.ids), self.per_process)}
        self.leader = {k: lead for lead, g in self.groups.items() for k in g}
        if self.credentials is not None:
            for k in self.groups:
                self.credentials.password(self.user_of(k))  # every login exists, up front

    def user_of(self, k: int) -> str:
        """The Zenoh user of the process whose first robot is ``k``."""
        if self.per_process == 1:
            return f"agent-{k}"
        return host_name(self.groups[k])

    def command(self, k: int) -> list[str]:
        """The command of the process whose first robot is ``k``."""
        group = self.groups.get(k, [k])
        who = (["--id", str(k)] if self.per_process == 1
               else ["--ids", ids_text(group)])
        cmd = [*own_daedalus(), "agent", *who, "--connect",
               self.connect, *(["--run", self.run] if self.run is not None else []),
               "--parent-pid", str(os.getpid()), "--nice", str(self.nice), *self.extra]
        if self.per_agent_extra is not None:
            cmd += self.per_agent_extra(k)
        if self.credentials is not None:  # a user name and a CA path: nothing secret
            cmd += ["--user", self.user_of(k)]
            if self.per_process > 1:
                cmd += ["--host", self.user_of(k)]
            if self.credentials.ca is not None:
                cmd += ["--tls-ca", str(self.credentials.ca)]
        return cmd if self.wrap is None else self.wrap(k, cmd)

    async def start(self) -> None:
        for k in self.groups:
            await self.start_one(k)

    async def start_one(self, k: int) -> AgentProc:
        """Start (or restart) the process that runs robot ``k``."""
        k = self.leader.get(k, k)
        out, err = asyncio.subprocess.DEVNULL, asyncio.subprocess.PIPE
        if self.log_dir is not None:
            self.log_dir.mkdir(parents=True, exist_ok=True)
            out = err = open(self.log_dir / f"agent-{k}.log", "ab")
        # the agents run this launcher's code, wherever it is started from
        env = own_code_env({**agent_env(), "PYTHONUNBUFFERED": "1"})
        env.pop("PYTHONDONTWRITEBYTECODE", None)  # let a hundred starts share cached bytecode
        if self.credentials is not None:
            # Its own password alone: none of the others', none from this environment.
            for name in [n for n in env if n.startswith(PASSWORD_ENV)]:
                del env[name]
            env[PASSWORD_ENV] = self.credentials.password(self.user_of(k))
        # Its own session: a Ctrl-C in the terminal signals the launcher (and a world in
        # its process), which ends the run; the agents then leave on the world's "ended"
        # instead of dying under it mid-tick (recorded as deaths). A launcher that is
        # killed outright still takes them along (--parent-pid).
        proc = await asyncio.create_subprocess_exec(
            *self.command(k), stdin=asyncio.subprocess.DEVNULL, stdout=out, stderr=err, env=env,
            start_new_session=True)
        if out is not asyncio.subprocess.DEVNULL:
            out.close()
        ap = AgentProc(k, proc, time.monotonic(), ids=list(self.groups.get(k, [k])))
        self.procs[k] = ap
        ap.watcher = asyncio.ensure_future(self._watch(ap))
        return ap

    async def _watch(self, ap: AgentProc) -> None:
        tail = b""
        if ap.proc.stderr is not None:
            # Drained as it comes (a full pipe would block the agent); the tail is kept.
            while chunk := await ap.proc.stderr.read(65536):
                tail = (tail + chunk)[-4096:]
        code = await ap.proc.wait()
        if self.log_dir is not None:
            tail = _tail(self.log_dir / f"agent-{ap.id}.log")
        ap.reason = _last_line(tail)
        ap.returncode = code
        if self.on_exit is not None:
            self.on_exit(ap.id, code)

    def running(self) -> list[int]:
        """The processes still running (each by its first robot's id)."""
        return [k for k, ap in self.procs.items() if ap.returncode is None]


    async def wait(self, timeout: float | None = None) -> bool:
        """Wait for every agent to exit (and its exit to be reported); False on timeout."""
        waits = {ap.watcher for ap in self.procs.values() if ap.returncode is None}
        if not waits:
            return True
        _, pending = await asyncio.wait(waits, timeout=timeout)  # never cancels a watcher
        return not pending

    def kill(self, k: int, sig: int = signal.SIGKILL) -> None:
        """Signal the process that runs robot ``k`` (with all its robots)."""
        ap = self.procs.get(self.leader.get(k, k))
        if ap is not None and ap.returncode is None:
            try:
                ap.proc.send_signal(sig)
            except ProcessLookupError:
                pass

    async def stop(self, grace: float = 5.0) -> None:
        """SIGTERM everyone, wait ``grace`` seconds, SIGKILL the rest, reap all."""
        for k in self.running():
            self.kill(k, signal.SIGTERM)
        if not await self.wait(grace):
            for k in self.running():
                self.kill(k, signal.SIGKILL)
            await self.wait(5.0)
        await asyncio.sleep(0)  # let the exit watchers run


def _tail(path: Path, size: int = 4096) -> bytes:
    try:
        with open(path, "rb") as f:
            f.seek(max(0, f.seek(0, os.SEEK_END) - size))
            return f.read()
    except OSError:
        return b""


def _last_line(data: bytes) -> str:
    """The last non-empty line, without the CLI's ``daedalus agent: error:`` prefix."""
    lines = [ln.strip() for ln in data.decode("utf-8", "replace").splitlines() if ln.strip()]
    return lines[-1].removeprefix("daedalus agent: error: ") if lines else ""
