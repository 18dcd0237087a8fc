"""The mind's configuration and perception as they cross the wire (join reply, tick)."""

from __future__ import annotations

import os

import numpy as np

from agents.law_registry import get_law, is_known, law_name
from agents.mind import MindConfig
from agents.perception import Perception
from agents.protocol.messages import (
    FLAG_ACTIVE,
    FLAG_AT_GOAL,
    FLAG_DAMAGED,
    FLAG_HIT,
    PerceptionMsg,
    ProtocolError,
)


def perception_of(m: PerceptionMsg) -> Perception:
    """The mind's view (N = 1) of a decoded perception message."""
    dim = m.vel.size
    return Perception(
        velocity=m.vel.reshape(1, dim),
        goal=m.goal.reshape(1, dim),
        robot_rel=m.robot_rel.reshape(1, -1, dim),
        robot_id=m.robot_id.reshape(1, -1),
        robot_spin=m.robot_spin.astype(np.int8).reshape(1, -1),
        obstacle_rel=m.obstacle_rel.reshape(1, -1, dim),
        obstacle_radius=m.obstacle_radius.reshape(1, -1),
        hit=np.array([bool(m.flags & FLAG_HIT)]),
        damaged=np.array([bool(m.flags & FLAG_DAMAGED)]),
        at_goal=np.array([bool(m.flags & FLAG_AT_GOAL)]),
        stage=np.array([m.stage], np.int64),
        active=np.array([bool(m.flags & FLAG_ACTIVE)]),
    )


def mind_config_of(mind: dict) -> MindConfig:
    """MindConfig from the join reply's ``mind`` map (validated)."""
    try:
        learner = _learner(mind)
        return MindConfig(
            law=_law(mind), desired=float(mind["desired"]),
            formation=int(mind["formation"]), vmax=float(mind["vmax"]), dt=float(mind["dt"]),
            mass=float(mind["mass"]), obstacle_margin=float(mind["obstacle_margin"]),
            safety_zone=bool(mind["safety_zone"]), learner=learner,
            goal_model=_goal_model(mind.get("goal_model", 0)),
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise ProtocolError(f"bad mind config ({exc})") from None


ALLOW_ENV = "DAEDALUS_LAWS"
ALLOW_LEARNERS_ENV = "DAEDALUS_LEARNERS"


def allowed_imports(env: str = ALLOW_ENV) -> set[str]:
    """The ``module:attr`` names this agent may import when a world names them: the
    comma-separated list in ``$DAEDALUS_LAWS`` (laws) or ``$DAEDALUS_LEARNERS``
    (learners) (docs/security.md)."""
    return {v.strip() for v in os.environ.get(env, "").split(",") if v.strip()}


def allow_for_children(name: str, env: str = ALLOW_LEARNERS_ENV) -> None:
    """Add a ``module:attr`` name to ``$env`` of this process, so the agent processes it
    starts may import it: its user named this code on this machine (a registered name or
    an entry point needs no allowing and is left out)."""
    if ":" not in name:
        return
    allowed = [v for v in os.environ.get(env, "").split(",") if v]
    os.environ[env] = ",".join(dict.fromkeys([*allowed, name]))


def _learner(mind: dict):
    """``MindConfig.learner`` of a mind map: ``learner`` (the settings map, or None) of
    the learner called ``learner_name`` (absent: ``daedalus``, today's maps). A
    ``module:attr`` name is imported only when ``$DAEDALUS_LEARNERS`` allows it; learners
    registered here or installed as entry points (``daedalus.learners``) need no allowing."""
    settings = mind.get("learner")
    name = mind.get("learner_name", "daedalus")
    if settings is None:
        return None
    if name == "daedalus":
        # lazy: the learner (about 25 ms) loads only when a world names one
        from agents.learner import LearnerConfig

        return LearnerConfig.from_dict(settings)
    # lazy: the learner (about 25 ms) loads only when a world names one
    from agents.learner_registry import is_known, learner_config

    name = str(name)
    if ":" in name and not is_known(name) and name not in allowed_imports(ALLOW_LEARNERS_ENV):
        raise ProtocolError(f"the world names learner {name!r}, code this agent would "
                            f"import; allow it with {ALLOW_LEARNERS_ENV}={name}")
    return learner_config(name, settings)


def _law(mind: dict) -> int:
    """This process's law id: a user law crosses by ``law_name`` (its id is process-local)
    and is resolved here (agents.law_registry). A ``module:attr`` name would import code
    a network peer chose, so it is imported only when this agent's owner allows it in
    ``$DAEDALUS_LAWS``; laws registered in this process or installed as entry points
    (group ``daedalus.laws``) need no allowing."""
    name = mind.get("law_name")
    if name is None or name in ("lj", "newtonian"):
        return int(mind["law"])
    name = str(name)
    if ":" in name and not is_known(name) and name not in allowed_imports():
        raise ProtocolError(f"the world names law {name!r}, code this agent would import; "
                            f"allow it with {ALLOW_ENV}={name}")
    return get_law(name).id


def _goal_model(value) -> int:
    """The ``goal_model`` of a mind map: an integer of ``agents.laws.GOAL_MODELS``."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"goal_model must be an integer, got {value!r}")
    return value  # MindConfig checks the range


def mind_config_map(cfg: MindConfig) -> dict:
    """The inverse of :func:`mind_config_of` (the world sends this)."""
    return {
        "law": cfg.law, "law_name": law_name(cfg.law), "desired": cfg.desired,
        "formation": cfg.formation, "vmax": cfg.vmax,
        "dt": cfg.dt, "mass": cfg.mass, "obstacle_margin": cfg.obstacle_margin,
        "safety_zone": cfg.safety_zone, "goal_model": cfg.goal_model,
        **_learner_map(cfg.learner),
    }


def _learner_map(lc) -> dict:
    """``learner`` (settings map) and, with a learner, ``learner_name``."""
    if lc is None:
        return {"learner": None}
    # lazy: the learner (about 25 ms) loads only when a run has one
    from agents.learner_registry import name_of

    return {"learner": lc.to_dict(), "learner_name": name_of(lc)}
