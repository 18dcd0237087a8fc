"""The Zenoh router's ``access_control`` for one daedalus run: one implementation for
``daedalus run`` and ``daedalus world`` (which secure every run with it) and for
``deploy/make_acl.py`` (by hand, the multi-host deployment of docs/deploy.md).

Default deny; every permission is an explicit ``allow`` rule for one message kind and
one direction, on key expressions built as ``agents/protocol/keys.py`` builds them. A
rule's key expression must *include* the message's: a rule on ``daedalus/<run>/command/*``
matches ``command/pause``, while a wildcard wider than the rules (an agent subscribing
to ``daedalus/<run>/**``) matches nothing and is denied.

Who may do what (``<r>`` = ``daedalus/<run>``; docs/security.md has the threat model):

- agent K (user ``agent-K``): put ``<r>/agent/K/action`` and ``<r>/agent/K/pose``;
  subscribe to and receive ``<r>/agent/K/perception``, ``<r>/world/status`` and
  ``<r>/command/*``; query ``<r>/world/join/K`` and receive its reply; declare the
  liveliness token ``<r>/alive/agent/K``; watch and query ``<r>/alive/world/*``. It also
  sees the declarations of the world's subscribers ``<r>/agent/*/action`` and
  ``<r>/agent/*/pose``: a Zenoh 1.x client drops its own puts unless it knows of a
  matching subscriber, and declarations pass the ACL too (key expressions only).
- a group (``--group NAME=30-59``): one user name with the union of those agents'
  rights, for ``daedalus launch`` (one ``--user`` for all the agents it starts), and
  the tick bundles of the host named NAME (``daedalus agent --ids 30-59 --host NAME``,
  K robots in one process): put ``<r>/host/NAME/action``, subscribe to and receive
  ``<r>/host/NAME/perception``.
- a router (``--router NAME=30-59``): a host router linked to this one; the union of its
  agents' rights, plus the declarations under ``<r>/**`` it must see to forward
  anything. This router sees one session for the whole host: the host router enforces
  the per-agent rules itself (``--upstream``).
- world (user ``world``): everything under ``<r>/**`` both ways (when the world is a
  client of a standalone router; an embedded router's own session is not a subject).
- observer (``observer``): subscribe to ``<r>/telemetry/**`` and ``<r>/world/status``,
  query ``<r>/world/info``, watch and query the world's liveliness token.
- operator (``operator``): put ``<r>/command/*``, plus what ``daedalus command`` needs to
  confirm the effect (status, the world's liveliness).
- ``--upstream CN`` (host-router mode): the router this one connects to, recognised by
  its TLS certificate's common name (usrpwd identifies only the side that opens a link),
  may do everything under ``<r>/**``; no world, observer or operator subjects.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

ROOT = "daedalus"
_RUN = re.compile(r"^[A-Za-z0-9_.-]{1,64}$")
BEGIN = "// BEGIN access_control"
END = "// END access_control"
ALL_MESSAGES = ["put", "delete", "declare_subscriber", "query", "declare_queryable", "reply",
                "liveliness_token", "declare_liveliness_subscriber", "liveliness_query"]


def parse_ids(text: str) -> list[int]:
    """``"4"`` -> 0..3; ``"0-29,40"`` -> those ids (a range needs a dash)."""
    text = str(text).strip()
    if text.isdigit():
        return list(range(int(text)))
    ids: set[int] = set()
    for part in text.split(","):
        lo, sep, hi = part.strip().partition("-")
        if not lo.isdigit() or (sep and not hi.isdigit()):
            raise ValueError(f"agent ids {text!r}: expected N or e.g. 0-29,40")
        a, b = int(lo), int(hi) if sep else int(lo)
        if b < a:
            raise ValueError(f"agent ids {text!r}: bad range {part!r}")
        ids.update(range(a, b + 1))
    return sorted(ids)


def _rule(rid: str, messages: list[str], flow: str, key_exprs: list[str]) -> dict:
    return {"id": rid, "messages": messages, "flows": [flow], "permission": "allow",
            "key_exprs": key_exprs}


def _agent_rules(rid: str, r: str, ids: list[int]) -> list[dict]:
    """The id-specific rights of agents ``ids`` (one rule per message kind and flow)."""
    return [
        _rule(f"{rid}-put", ["put"], "ingress",
              [f"{r}/agent/{k}/{what}" for k in ids for what in ("action", "pose")]),
        _rule(f"{rid}-sub", ["declare_subscriber"], "ingress",
              [f"{r}/agent/{k}/perception" for k in ids]),
        _rule(f"{rid}-recv", ["put"], "egress", [f"{r}/agent/{k}/perception" for k in ids]),
        _rule(f"{rid}-token", ["liveliness_token"], "ingress",
              [f"{r}/alive/agent/{k}" for k in ids]),
        _rule(f"{rid}-join", ["query"], "ingress", [f"{r}/world/join/{k}" for k in ids]),
        _rule(f"{rid}-join-reply", ["reply"], "egress", [f"{r}/world/join/{k}" for k in ids]),
    ]


def _host_rules(rid: str, r: str, name: str) -> list[dict]:
    """The tick bundles of host ``name`` (its robots' perceptions in, actions out)."""
    if not _RUN.match(name):
        raise ValueError(f"host name {name!r}: use 1-64 letters, digits, '_', '.', '-'")
    return [
        _rule(f"{rid}-host-put", ["put"], "ingress", [f"{r}/host/{name}/action"]),
        _rule(f"{rid}-host-sub", ["declare_subscriber"], "ingress",
              [f"{r}/host/{name}/perception"]),
        _rule(f"{rid}-host-recv", ["put"], "egress", [f"{r}/host/{name}/perception"]),
    ]


def _shared_rules(r: str) -> dict[str, dict]:
    status, commands, world_alive = f"{r}/world/status", f"{r}/command/*", f"{r}/alive/world/*"
    rules = [
        _rule("world-all-in", ALL_MESSAGES, "ingress", [f"{r}/**"]),
        _rule("world-all-out", ALL_MESSAGES, "egress", [f"{r}/**"]),
        # every agent: run-wide state, commands, joining, the world's liveliness
        _rule("agents-sub", ["declare_subscriber"], "ingress", [status, commands]),
        _rule("agents-recv", ["put"], "egress", [status, commands]),
        # joining is per id (world/join/<K>): see the per-agent rules
        _rule("watch-world-sub", ["declare_liveliness_subscriber"], "ingress", [world_alive]),
        _rule("watch-world-token", ["liveliness_token"], "egress", [world_alive]),
        _rule("find-world", ["liveliness_query"], "ingress", [world_alive]),
        # A Zenoh 1.x client drops its own puts unless the router has declared a matching
        # subscriber to it (write-side filtering), and those declarations pass the ACL
        # too: show agents the world's subscriptions exactly as the world declares them
        # (a superset key expression matches no narrower rule). Declarations carry key
        # expressions only, never payloads.
        _rule("agents-see-world", ["declare_subscriber"], "egress",
              [f"{r}/agent/*/action", f"{r}/agent/*/pose", f"{r}/host/*/action"]),
        # a downstream router only forwards what it knows someone here subscribes to or
        # answers: let it see the declarations (key expressions, never payloads)
        _rule("link-declarations", ["declare_subscriber", "declare_queryable",
                                    "declare_liveliness_subscriber"], "egress", [f"{r}/**"]),
        # observers: the read-only view
        _rule("observer-sub", ["declare_subscriber"], "ingress", [f"{r}/telemetry/**", status]),
        _rule("observer-recv", ["put"], "egress", [f"{r}/telemetry/**", status]),
        _rule("observer-info", ["query"], "ingress", [f"{r}/world/info"]),
        _rule("observer-info-reply", ["reply"], "egress", [f"{r}/world/info"]),
        # operators: commands, and the status that confirms them
        _rule("operator-command", ["put"], "ingress", [commands]),
        _rule("operator-sub", ["declare_subscriber"], "ingress", [status]),
        _rule("operator-recv", ["put"], "egress", [status]),
        _rule("operator-see-world", ["declare_subscriber"], "egress", [commands]),
    ]
    return {x["id"]: x for x in rules}


AGENT_COMMON = ["agents-sub", "agents-recv", "agents-see-world", "watch-world-sub",
                "watch-world-token", "find-world"]
WATCH = ["watch-world-sub", "watch-world-token", "find-world"]


def access_control(run: str, agents=(), *, groups: dict[str, list[int]] | None = None,
                   routers: dict[str, list[int]] | None = None, world: str | None = "world",
                   observers=("observer",), operators=("operator",), upstream: str | None = None,
                   by: str = "username", router_by: str | None = None) -> dict:
    """The ``access_control`` map for ``run``.

    agents: ids with their own subject (username ``agent-K``); groups: name -> ids, one
    subject with the union of those agents' rights (clients sharing a user name);
    routers: name -> ids, a downstream (host) router serving those agents: a group that
    also sees the declarations it must forward; world / observers / operators: their
    user names (None or empty: no such subject); upstream: the certificate common name
    of the router this one connects to (a host router's link to the world's router:
    usrpwd identifies only the side that opens a link, so the upstream router is
    recognised by its TLS certificate). by: match the subjects above on ``username``,
    on the TLS certificate's common name (``cert``; the CN equals the name) or
    ``both`` (both must match); router_by: the same for the routers (default: by;
    ``both`` binds a host router's password to its certificate)."""
    if not isinstance(run, str) or not _RUN.match(run):
        raise ValueError(f"run name {run!r}: use 1-64 letters, digits, '_', '.', '-'")
    router_by = router_by or by
    for how in (by, router_by):
        if how not in ("username", "cert", "both"):
            raise ValueError(f"{how!r}: username, cert or both")
    r = f"{ROOT}/{run}"
    shared = _shared_rules(r)
    rules: dict[str, dict] = {}
    subjects: list[dict] = []
    policies: list[dict] = []

    def subject(sid: str, names, how: str = by) -> None:
        s = {"id": sid}
        if how in ("username", "both"):
            s["usernames"] = list(names)
        if how in ("cert", "both"):
            s["cert_common_names"] = list(names)
        subjects.append(s)

    def policy(pid: str, rule_ids: list[str], extra: list[dict] = ()) -> None:
        for rid in rule_ids:
            rules.setdefault(rid, shared[rid])
        for x in extra:
            rules[x["id"]] = x
        policies.append({"id": pid, "rules": [*rule_ids, *(x["id"] for x in extra)],
                         "subjects": [pid]})

    if upstream:
        subjects.append({"id": "upstream", "cert_common_names": [upstream]})
        policy("upstream", ["world-all-in", "world-all-out"])
    if world:
        subject("world", [world])
        policy("world", ["world-all-in", "world-all-out"])
    if observers:
        subject("observers", observers)
        policy("observers", ["observer-sub", "observer-recv", "observer-info",
                             "observer-info-reply", *WATCH])
    if operators:
        subject("operators", operators)
        policy("operators", ["operator-command", "operator-sub", "operator-recv",
                                 "operator-see-world", *WATCH])
    for k in sorted(set(int(k) for k in agents)):
        subject(f"agent-{k}", [f"agent-{k}"])
        policy(f"agent-{k}", AGENT_COMMON, _agent_rules(f"agent-{k}", r, [k]))
    for kind, table in (("group", groups or {}), ("router", routers or {})):
        for name, ids in sorted(table.items()):
            ids = sorted(set(int(k) for k in ids))
            if not ids:
                raise ValueError(f"{kind} {name!r} has no agent ids")
            sid = f"{kind}-{name}"
            subject(sid, [name], router_by if kind == "router" else by)
            extra = ["link-declarations"] if kind == "router" else []
            own = _agent_rules(sid, r, ids) + (_host_rules(sid, r, name) if kind == "group"
                                               else [])
            policy(sid, [*AGENT_COMMON, *extra], own)
    if len({s["id"] for s in subjects}) != len(subjects):
        raise ValueError("two subjects share a name (an agent, group or router id twice?)")
    return {"enabled": True, "default_permission": "deny", "rules": list(rules.values()),
            "subjects": subjects, "policies": policies}


def block(acl: dict, indent: str = "  ") -> str:
    """``access_control: {...},`` as JSON5 text (one rule, subject, policy a line)."""
    pad = indent + "  "
    lines = [f"{indent}{BEGIN} (generated by daedalus.security.acl; do not edit by hand)",
             f"{indent}access_control: {{"]
    for key, value in acl.items():
        if isinstance(value, list):
            lines.append(f"{pad}{json.dumps(key)}: [")
            lines += [f"{pad}  {json.dumps(item)}," for item in value]
            lines.append(f"{pad}],")
        else:
            lines.append(f"{pad}{json.dumps(key)}: {json.dumps(value)},")
    lines += [f"{indent}}},", f"{indent}{END}"]
    return "\n".join(lines)


def fill_template(template: str, acl: dict) -> str:
    """The template's text with its marked block replaced by ``acl``."""
    start = template.find(BEGIN)
    stop = template.find(END)
    if start < 0 or stop < start:
        raise ValueError(f"template has no '{BEGIN}' ... '{END}' block")
    line_start = template.rfind("\n", 0, start) + 1
    indent = template[line_start:start]
    stop_end = template.find("\n", stop)
    stop_end = len(template) if stop_end < 0 else stop_end
    return template[:line_start] + block(acl, indent) + template[stop_end:]


def check_config(path: Path) -> None:
    """Raise if Zenoh refuses the file (unknown keys, message types, bad JSON5)."""
    import zenoh

    zenoh.Config.from_file(str(path))
