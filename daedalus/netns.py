"""Linux network namespaces as "hosts" on one switched LAN, for the multihost tests.

Topology (every name starts with :data:`PREFIX`, so a crashed run's leftovers can be
found and removed by name)::

      netns dmh-a           netns dmh-b           netns dmh-c
      eth0 10.77.0.1/24     eth0 10.77.0.2/24     eth0 10.77.0.3/24
        |                     |                     |
      veth                  veth                  veth
        |                     |                     |
      port-a ------------- port-b -------------- port-c
      \\__________ bridge br0 in netns dmh-sw (the "switch") __________/

The switch lives in its own namespace, so nothing is added to the root namespace (no
interference with the machine's own interfaces, routes or firewall). Each host has its
loopback up and one interface; commands run inside a host with ``ip netns exec``.
:meth:`Host.link_down` pulls the host's cable at the switch (the switch-side port goes
down, the host's eth0 loses carrier) and :meth:`Host.link_up` plugs it back in.

Used by the multihost tests and by ``daedalus bench scale --netns``.

:class:`Network` is a context manager: on exit, even after a failure, every process
inside the hosts is stopped (SIGTERM, then SIGKILL) and every namespace deleted. On
entry it first removes leftovers of a previous run that crashed (namespaces and root
links named with the prefix, and the processes still inside them).

Needs root and a working ``ip netns``; :func:`unavailable_reason` says why not, and
:func:`skip_unless_available` skips a test with that reason.
"""

from __future__ import annotations

import fcntl
import os
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field

PREFIX = "dmh-"
SUBNET = "10.77.0"  # 10.77.0.0/24: private, and unlikely to clash with a real network
SWITCH = PREFIX + "sw"
BRIDGE = "br0"
IP_TIMEOUT = 20.0
# One network of hosts at a time on a machine: every network uses the same names (and
# removes a crashed run's leftovers by them), so a second run waits for this lock
# instead of deleting the first one's namespaces. The kernel drops the lock of a
# process that dies, so a crash never leaves it held.
LOCK_PATH = "/run/daedalus-netns.lock"
LOCK_TIMEOUT = 900.0


class NetnsError(RuntimeError):
    """An ``ip`` command failed."""


def _ip(*args: str, check: bool = True, timeout: float = IP_TIMEOUT) -> subprocess.CompletedProcess:
    p = subprocess.run(["ip", *args], stdin=subprocess.DEVNULL, capture_output=True, text=True,
                       timeout=timeout)
    if check and p.returncode != 0:
        raise NetnsError(f"ip {' '.join(args)}: exit {p.returncode}: {p.stderr.strip()}")
    return p


def unavailable_reason() -> str | None:
    """Why network namespaces cannot be used here, or None when they can."""
    if not sys.platform.startswith("linux"):
        return f"network namespaces need Linux (this is {sys.platform})"
    if os.geteuid() != 0:
        return "network namespaces need root (run the multihost tests as root)"
    if shutil.which("ip") is None:
        return "iproute2's `ip` command is not installed"
    probe = PREFIX + "probe"
    try:
        _ip("netns", "del", probe, check=False)
        _ip("netns", "add", probe)
        _ip("-n", probe, "link", "set", "lo", "up")
        made = _ip("link", "add", PREFIX + "pv0", "netns", probe, "type", "veth", "peer",
                   "name", PREFIX + "pv1", "netns", probe, check=False)
        if made.returncode != 0:
            return f"veth pairs unavailable: {made.stderr.strip()}"
        made = _ip("-n", probe, "link", "add", BRIDGE, "type", "bridge", check=False)
        if made.returncode != 0:
            return f"bridges unavailable: {made.stderr.strip()}"
    except (NetnsError, OSError, subprocess.TimeoutExpired) as exc:
        return f"`ip netns` is unavailable: {exc}"
    finally:
        try:
            _ip("netns", "del", probe, check=False)
        except (OSError, subprocess.TimeoutExpired):
            pass
    return None


def skip_unless_available() -> None:
    """``pytest.skip`` with the reason when namespaces cannot be used."""
    import pytest

    reason = unavailable_reason()
    if reason:
        pytest.skip(reason)


def namespace_pids(netns: str) -> list[int]:
    """Pids of the processes inside ``netns`` (``ip netns pids``)."""
    p = _ip("netns", "pids", netns, check=False)
    return [int(x) for x in p.stdout.split() if x.isdigit()]


def _signal(pids, sig) -> None:
    for pid in pids:
        try:
            os.kill(pid, sig)
        except (ProcessLookupError, PermissionError):
            pass


def stop_namespace_processes(netns: str, grace: float = 10.0) -> list[int]:
    """SIGTERM every process in ``netns``, wait up to ``grace`` s, SIGKILL the rest.

    Returns the pids that had to be killed."""
    pids = namespace_pids(netns)
    if not pids:
        return []
    _signal(pids, signal.SIGTERM)
    end = time.monotonic() + grace
    while time.monotonic() < end and namespace_pids(netns):
        time.sleep(0.1)  # polling interval of a bounded wait
    left = namespace_pids(netns)
    _signal(left, signal.SIGKILL)
    end = time.monotonic() + 10.0
    while time.monotonic() < end and namespace_pids(netns):
        time.sleep(0.1)
    return left


def cleanup_leftovers(prefix: str = PREFIX) -> list[str]:
    """Remove namespaces and root-namespace links named ``prefix*`` (a crashed run's),
    stopping the processes still inside them first. Returns what was removed."""
    removed = []
    listing = _ip("netns", "list", check=False).stdout.split("\n")
    for line in listing:
        name = line.split(" ")[0].strip()
        if name.startswith(prefix):
            stop_namespace_processes(name, grace=5.0)
            _ip("netns", "del", name, check=False)
            removed.append(name)
    for line in _ip("-o", "link", "show", check=False).stdout.splitlines():
        parts = line.split(":")
        if len(parts) > 1:
            name = parts[1].strip().split("@")[0]
            if name.startswith(prefix):
                _ip("link", "del", name, check=False)
                removed.append(name)
    return removed


@dataclass
class Host:
    """One namespace: ``name`` (a, b, ...), its netns, its address and switch port."""

    name: str
    netns: str
    ip: str
    port: str  # the veth end on the switch
    procs: list[subprocess.Popen] = field(default_factory=list)

    def command(self, cmd: list[str]) -> list[str]:
        return ["ip", "netns", "exec", self.netns, *cmd]

    def popen(self, cmd: list[str], **kw) -> subprocess.Popen:
        """Start ``cmd`` inside this host (``ip netns exec`` execs it: same pid)."""
        kw.setdefault("stdin", subprocess.DEVNULL)
        p = subprocess.Popen(self.command(cmd), **kw)
        self.procs.append(p)
        return p

    def run(self, cmd: list[str], timeout: float = 30.0, check: bool = True,
            **kw) -> subprocess.CompletedProcess:
        kw.setdefault("capture_output", True)
        kw.setdefault("text", True)
        p = subprocess.run(self.command(cmd), stdin=subprocess.DEVNULL, timeout=timeout, **kw)
        if check and p.returncode != 0:
            raise NetnsError(f"{self.name}: {' '.join(cmd)}: exit {p.returncode}: {p.stderr}")
        return p

    def pids(self) -> list[int]:
        return namespace_pids(self.netns)

    def tcp_open(self, ip: str, port: int, timeout: float = 1.0) -> bool:
        """True if a TCP connection from this host to ``ip:port`` succeeds."""
        code = ("import socket,sys\n"
                f"s=socket.create_connection(({ip!r},{int(port)}),timeout={timeout})\n"
                "s.close()")
        try:
            return self.run([sys.executable, "-c", code], timeout=timeout + 15,
                            check=False).returncode == 0
        except subprocess.TimeoutExpired:
            return False

    def link_down(self) -> None:
        """Pull this host's cable: its port on the switch goes down."""
        _ip("-n", SWITCH, "link", "set", self.port, "down")

    def link_up(self) -> None:
        _ip("-n", SWITCH, "link", "set", self.port, "up")

    def stop_processes(self, grace: float = 10.0) -> list[int]:
        """Stop what this host runs: SIGTERM to the processes started here, then every
        process left in the namespace (SIGTERM, then SIGKILL); reap our children."""
        for p in self.procs:
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        end = time.monotonic() + grace
        for p in self.procs:
            try:
                p.wait(timeout=max(0.1, end - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
        killed = stop_namespace_processes(self.netns, grace=max(1.0, end - time.monotonic()))
        for p in self.procs:
            if p.poll() is None:
                p.kill()
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                pass
        return killed


class Network:
    """``hosts`` (names, or a count: a, b, c, ...) on one bridge; a context manager."""

    def __init__(self, hosts: int | list[str] = 3, *, subnet: str = SUBNET,
                 prefix: str = PREFIX):
        names = [chr(ord("a") + i) for i in range(hosts)] if isinstance(hosts, int) else hosts
        if not 0 < len(names) < 250:
            raise ValueError("between 1 and 249 hosts")
        self.prefix = prefix
        self.switch = prefix + "sw"
        if self.switch != SWITCH:
            raise ValueError("the switch namespace is named by the module's PREFIX")
        self.hosts: dict[str, Host] = {
            n: Host(n, prefix + n, f"{subnet}.{i + 1}", f"port-{n}") for i, n in enumerate(names)
        }
        self.up = False

    def __getitem__(self, name: str) -> Host:
        return self.hosts[name]

    def __enter__(self) -> Network:
        self._lock = _acquire_lock()
        cleanup_leftovers(self.prefix)
        try:
            self._build()
        except BaseException:
            self.teardown()
            raise
        return self

    def __exit__(self, *exc) -> None:
        self.teardown()

    def _build(self) -> None:
        _ip("netns", "add", self.switch)
        _ip("-n", self.switch, "link", "set", "lo", "up")
        _ip("-n", self.switch, "link", "add", BRIDGE, "type", "bridge", "stp_state", "0",
            "forward_delay", "0")
        _ip("-n", self.switch, "link", "set", BRIDGE, "up")
        for h in self.hosts.values():
            _ip("netns", "add", h.netns)
            _ip("-n", h.netns, "link", "set", "lo", "up")
            # the pair is created directly in its two namespaces: nothing in the root one
            _ip("link", "add", "eth0", "netns", h.netns, "type", "veth", "peer", "name", h.port,
                "netns", self.switch)
            _ip("-n", self.switch, "link", "set", h.port, "master", BRIDGE)
            _ip("-n", self.switch, "link", "set", h.port, "up")
            _ip("-n", h.netns, "addr", "add", f"{h.ip}/24", "dev", "eth0")
            _ip("-n", h.netns, "link", "set", "eth0", "up")
        self.up = True

    def pids(self) -> dict[str, list[int]]:
        """Processes still inside each host (and the switch)."""
        out = {n: h.pids() for n, h in self.hosts.items()}
        out[self.switch] = namespace_pids(self.switch)
        return {n: p for n, p in out.items() if p}

    def teardown(self) -> None:
        """Stop every process in every host, delete every namespace. Idempotent."""
        for h in self.hosts.values():
            try:
                h.stop_processes()
            except (OSError, subprocess.TimeoutExpired):
                pass
        stop_namespace_processes(self.switch, grace=2.0)
        for ns in [*(h.netns for h in self.hosts.values()), self.switch]:
            _ip("netns", "del", ns, check=False)
        cleanup_leftovers(self.prefix)
        self.up = False
        lock, self._lock = getattr(self, "_lock", None), None
        if lock is not None:
            lock.close()  # releases the flock


def _acquire_lock(timeout: float = LOCK_TIMEOUT):
    """The machine-wide lock of the namespace network (an open file holding a flock)."""
    fh = open(LOCK_PATH, "a")  # noqa: SIM115 (held for the network's lifetime)
    end = time.monotonic() + timeout
    said = False
    while True:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return fh
        except BlockingIOError:
            if time.monotonic() >= end:
                fh.close()
                raise NetnsError(f"another network of namespace hosts has been up for "
                                 f"{timeout:g} s (lock {LOCK_PATH}); is a run stuck?") from None
            if not said:
                print(f"waiting for another network of namespace hosts to end ({LOCK_PATH})",
                      file=sys.stderr, flush=True)
                said = True
            time.sleep(0.5)
