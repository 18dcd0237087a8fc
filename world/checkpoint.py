"""The world's checkpoint: enough to resume a killed world where its record stops.

Written atomically (temporary file, fsync, rename) right after the record is flushed,
at most every ``every`` seconds, with the record's size at that moment. Resuming
truncates the record to that size (dropping any tick frames written after the
checkpoint), logs a ``resume`` event and continues from the checkpointed tick, so the
record and the world's state always agree. Agents notice the world's death (its
liveliness token), stop their bodies and keep asking to join; the resumed world
admits them back (they keep their own minds; their bodies continue from the
checkpointed poses).
"""

from __future__ import annotations

import os
from pathlib import Path

import msgpack
import numpy as np

from agents.learner_registry import learner_config, name_of
from world import scenario
from world.options import WorldOptions

FILE = "world.ckpt"
VERSION = 2  # 2: ever_at_goal (who reached the stage's goal) decides who goes on
_ENGINE = ("pos", "vel", "inside", "hit", "damaged", "at_goal", "ever_at_goal", "stage",
           "active", "stage_tick", "done")
_WORLD = ("rules", "worthiness", "mutation_rates", "rules_version", "ever_joined", "stuck")
_STATS = ("joins", "rejoins", "deaths", "coasted", "late")


def _pack(a: np.ndarray) -> dict:
    a = np.ascontiguousarray(a)
    return {"dtype": a.dtype.str, "shape": list(a.shape), "data": a.tobytes()}


def _unpack(d: dict) -> np.ndarray:
    return np.frombuffer(d["data"], dtype=np.dtype(d["dtype"])).reshape(d["shape"]).copy()


def save(world, record_bytes: int) -> Path:
    """Write the checkpoint of ``world`` (a ``world.process.World``) into its run directory."""
    eng = world.engine
    o = world.o
    doc = {
        "v": VERSION, "run": world.run, "seed": int(eng.seeds[0]), "tick": int(eng.tick),
        "record_bytes": int(record_bytes),
        "options": {
            "scenario": o.scenario.to_dict(), "rules": _pack(np.asarray(o.rules)),
            "mutation_rates": None if o.mutation_rates is None else _pack(o.mutation_rates),
            "learner": None if o.learner is None else o.learner.to_dict(),
            "learner_name": None if o.learner is None else name_of(o.learner),
            "deadline": o.deadline, "rate": o.rate, "max_ticks": o.max_ticks,
            "join_timeout": o.join_timeout, "silence_timeout": o.silence_timeout,
            "death_after": o.death_after, "checkpoint_every": o.checkpoint_every,
        },
        "was_joined": _pack(world.joined),
        "engine": {k: _pack(getattr(eng, k)) for k in _ENGINE},
        "world": {k: _pack(getattr(world, k)) for k in _WORLD},
        "stats": {k: int(getattr(world.stats, k)) for k in _STATS},
        "invalid": dict(world.stats.invalid),
        "survivors": list(world.survivors), "exchanges_total": int(world.exchanges_total),
        "inbox": {str(k): v for k, v in world.inbox.items()},
    }
    path = Path(world.o.run_dir) / FILE
    tmp = path.with_suffix(".tmp")
    with open(tmp, "wb") as fh:
        fh.write(msgpack.packb(doc, use_bin_type=True, default=_default))
        fh.flush()
        os.fsync(fh.fileno())
    tmp.replace(path)
    return path


def _default(obj):
    if isinstance(obj, np.ndarray):
        return obj.astype("<f8").tobytes()
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"cannot checkpoint {type(obj)}")


class CheckpointError(ValueError):
    """A checkpoint that does not belong to this world (one-line message)."""


def load(run_dir: Path) -> dict:
    path = Path(run_dir) / FILE
    try:
        doc = msgpack.unpackb(path.read_bytes(), raw=False)
    except FileNotFoundError:
        raise CheckpointError(f"{run_dir}: no {FILE} to resume from") from None
    except (OSError, ValueError, msgpack.UnpackException) as exc:
        raise CheckpointError(f"{path}: unreadable checkpoint ({exc})") from None
    if doc.get("v") != VERSION:
        raise CheckpointError(f"{path}: checkpoint version {doc.get('v')}, expected {VERSION}")
    return doc


def options(run_dir: Path, listen=None, connect=None, zenoh_kwargs=None):
    """``WorldOptions`` to resume the run in ``run_dir`` (everything from its checkpoint)."""
    doc = load(run_dir)
    o = doc["options"]
    was = _unpack(doc["was_joined"])
    return WorldOptions(
        scenario=scenario.from_dict(o["scenario"], f"{run_dir}/{FILE}"), run=doc["run"],
        seed=int(doc["seed"]), rules=_unpack(o["rules"]), listen=listen, connect=connect,
        expected=int(was.sum()), join_timeout=float(o["join_timeout"]),
        deadline=float(o["deadline"]), rate=o["rate"], max_ticks=o["max_ticks"],
        run_dir=Path(run_dir),
        mutation_rates=None if o["mutation_rates"] is None else _unpack(o["mutation_rates"]),
        learner=None if o["learner"] is None else learner_config(
            o.get("learner_name") or "daedalus", o["learner"]),
        silence_timeout=float(o["silence_timeout"]),
        death_after=float(o.get("death_after", 10.0)),
        checkpoint_every=float(o.get("checkpoint_every", 1.0)), zenoh_kwargs=zenoh_kwargs or {},
        resume=True)


def restore(world, doc: dict) -> int:
    """Put the checkpointed state into ``world``; returns the record size to keep."""
    eng = world.engine
    if doc["run"] != world.run or doc["seed"] != int(eng.seeds[0]):
        raise CheckpointError(f"the checkpoint is of run {doc['run']!r} seed {doc['seed']}, not "
                              f"{world.run!r} seed {int(eng.seeds[0])}: resume with the same "
                              "options")
    for k in _ENGINE:
        setattr(eng, k, _unpack(doc["engine"][k]))
    eng.tick = int(doc["tick"])
    eng._goal_cache = None
    eng._spare = None
    for k in _WORLD:
        setattr(world, k, _unpack(doc["world"][k]))
    for k, v in doc["stats"].items():
        setattr(world.stats, k, int(v))
    world.stats.invalid = dict(doc["invalid"])
    world.stats.ticks = eng.tick
    world.survivors = list(doc["survivors"])
    world.exchanges_total = int(doc["exchanges_total"])
    world.inbox = {int(k): [_radio(m) for m in v] for k, v in doc["inbox"].items()}
    return int(doc["record_bytes"])


def _radio(m: dict) -> dict:
    if "g" in m and isinstance(m["g"], bytes):
        m = dict(m, g=np.frombuffer(m["g"], "<f8").copy())
    return m
