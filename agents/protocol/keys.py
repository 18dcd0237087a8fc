"""Every Zenoh key expression of a run, built in one place.

```
daedalus/<run>/agent/<id>/perception   world -> agent
daedalus/<run>/agent/<id>/action       agent -> world
daedalus/<run>/agent/<id>/pose         hardware body -> world (external pose)
daedalus/<run>/host/<name>/perception  world -> host: its robots' perceptions, one message
daedalus/<run>/host/<name>/action      host -> world: its robots' actions, one message
daedalus/<run>/alive/<role>/<id>       liveliness tokens (world, agent, observer)
daedalus/<run>/telemetry/<topic>       world and agents -> observers (read-only view)
daedalus/<run>/command/<verb>          operator -> world and agents
daedalus/<run>/world/join/<id>         queryable: agent <id> asks to join, gets its config
daedalus/<run>/world/status            world -> everyone: running, paused, ended
daedalus/<run>/world/info              queryable: static world for observers
```
Run names and ids are validated so a key can never contain ``/``, ``*`` or ``$``.
"""

from __future__ import annotations

import re

_RUN = re.compile(r"^[A-Za-z0-9_.-]{1,64}$")
ROOT = "daedalus"
# The run of a world started without --run. Agents and launchers started without --run
# join the only world on their router, whatever its name (``any_world``).
DEFAULT_RUN = "default"


def check_run(run: str) -> str:
    if not isinstance(run, str) or not _RUN.match(run):
        raise ValueError(f"run name {run!r}: use 1-64 letters, digits, '_', '.', '-'")
    return run


def _id(agent_id: int) -> int:
    if isinstance(agent_id, bool) or not isinstance(agent_id, int) or agent_id < 0:
        raise ValueError(f"agent id must be an integer >= 0, got {agent_id!r}")
    return agent_id


def perception(run: str, agent_id: int) -> str:
    return f"{ROOT}/{check_run(run)}/agent/{_id(agent_id)}/perception"


def action(run: str, agent_id: int) -> str:
    return f"{ROOT}/{check_run(run)}/agent/{_id(agent_id)}/action"


def pose(run: str, agent_id: int) -> str:
    return f"{ROOT}/{check_run(run)}/agent/{_id(agent_id)}/pose"


def check_host(name: str) -> str:
    """A host name (``--per-process``: K robots in one process) is a key chunk like a run."""
    if not isinstance(name, str) or not _RUN.match(name):
        raise ValueError(f"host name {name!r}: use 1-64 letters, digits, '_', '.', '-'")
    return name


def host_perception(run: str, host: str) -> str:
    return f"{ROOT}/{check_run(run)}/host/{check_host(host)}/perception"


def host_action(run: str, host: str) -> str:
    return f"{ROOT}/{check_run(run)}/host/{check_host(host)}/action"


def all_host_actions(run: str) -> str:
    return f"{ROOT}/{check_run(run)}/host/*/action"


def host_of(key: str) -> str | None:
    """The host name in ``daedalus/<run>/host/<name>/...``, or None."""
    parts = key.split("/")
    if len(parts) >= 5 and parts[2] == "host" and _RUN.match(parts[3]):
        return parts[3]
    return None


def all_actions(run: str) -> str:
    return f"{ROOT}/{check_run(run)}/agent/*/action"


def all_poses(run: str) -> str:
    return f"{ROOT}/{check_run(run)}/agent/*/pose"


def alive(run: str, role: str, ident: int | str) -> str:
    if role not in ("world", "agent", "observer", "operator"):
        raise ValueError(f"unknown role {role!r}")
    return f"{ROOT}/{check_run(run)}/alive/{role}/{ident}"


def alive_role(run: str, role: str) -> str:
    return f"{ROOT}/{check_run(run)}/alive/{role}/*"


def any_world(run: str | None = None) -> str:
    """The worlds' liveliness tokens: of ``run``, or of every run on the router (the
    latter is wider than any access-control rule, so it is denied under an ACL)."""
    return f"{ROOT}/{'*' if run is None else check_run(run)}/alive/world/*"


def run_of(key: str) -> str | None:
    """The run name in ``daedalus/<run>/...``, or None for a foreign key."""
    parts = key.split("/")
    if len(parts) >= 2 and parts[0] == ROOT and _RUN.match(parts[1]):
        return parts[1]
    return None


def telemetry(run: str, topic: str) -> str:
    return f"{ROOT}/{check_run(run)}/telemetry/{topic}"


def all_telemetry(run: str) -> str:
    return f"{ROOT}/{check_run(run)}/telemetry/**"


def command(run: str, verb: str) -> str:
    return f"{ROOT}/{check_run(run)}/command/{verb}"


def all_commands(run: str) -> str:
    return f"{ROOT}/{check_run(run)}/command/*"


def join(run: str, agent_id: int) -> str:
    """Agent ``agent_id`` asks to join here: one key per id, so the router's access
    control can let agent K ask only for robot K."""
    return f"{ROOT}/{check_run(run)}/world/join/{_id(agent_id)}"


def all_joins(run: str) -> str:
    return f"{ROOT}/{check_run(run)}/world/join/*"


def info(run: str) -> str:
    return f"{ROOT}/{check_run(run)}/world/info"


def status(run: str) -> str:
    return f"{ROOT}/{check_run(run)}/world/status"


def agent_id_of(key: str) -> int | None:
    """The agent id in ``daedalus/<run>/agent/<id>/...`` or ``.../alive/agent/<id>``."""
    parts = key.split("/")
    try:
        if len(parts) >= 5 and parts[2] in ("agent",):
            return int(parts[3])
        if len(parts) >= 5 and parts[2] == "alive":
            return int(parts[4])
    except ValueError:
        return None
    return None
