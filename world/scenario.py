"""Scenario files: TOML, every knob of the thesis' Java tool, validated before a run.

A scenario names its world (the offline field or the online corridor of SPEC §2), the
robots, the obstacles, the goal, noise and the controller. Built-in scenarios live in
``world/scenarios/*.toml`` and are loaded by name (``field``, ``corridor``, ...); any
other argument is a path. Command-line options override single keys.

A file with an unknown key, a wrong type or a value out of range raises
:class:`ScenarioError` whose message names the file, the key and what is allowed.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from importlib import resources
from pathlib import Path
from typing import Any

import tomllib

from agents.law_registry import LawError, get_law
from world.errors import ScenarioError  # noqa: F401  (raised here; this module's API)


@dataclass(frozen=True)
class Knob:
    section: str
    key: str
    kind: type
    default: Any
    low: float | None = None
    high: float | None = None
    choices: tuple | None = None
    help: str = ""


# fmt: off
KNOBS: tuple[Knob, ...] = (
    Knob("world", "name", str, "field", help="a label for records"),
    Knob("world", "kind", str, "field", choices=("field", "corridor"),
         help="field: one goal (Ch. 4-5); corridor: stages of obstacle courses (Ch. 6-7)"),
    Knob("world", "dimension", int, 2, choices=(2, 3), help="2D or 3D"),
    Knob("world", "width", float, 900.0, 1.0, 1e7, help="extent along x (per stage), units"),
    Knob("world", "height", float, 700.0, 1.0, 1e7, help="extent along y, units"),
    Knob("world", "depth", float, 700.0, 1.0, 1e7, help="extent along z (3D only), units"),
    Knob("world", "stages", int, 1, 1, 100, help="number of goals (corridor: 5)"),
    Knob("world", "steps", int, 2000, 1, 10_000_000, help="time allowed per stage, steps"),
    Knob("world", "walls", bool, False, help="keep robots inside the y (and z) extent"),
    Knob("world", "seed", int, 1, 0, 2**62,
         help="run seed of daedalus world/run (their --seed wins)"),
    Knob("robots", "count", int, 40, 1, 100_000, help="number of robots"),
    Knob("robots", "formation", str, "hexagonal", choices=("hexagonal", "square"),
         help="lattice: hexagonal (triangular) or square (two spins)"),
    Knob("robots", "desired_distance", float, 50.0, 1.0, 1e4, help="R, units"),
    Knob("robots", "sensor_range", float, 1.5, 0.1, 19.9, help="robot sensing range, x R"),
    Knob("robots", "start_radius", float, 2.0, 0.1, 100.0, help="start cluster radius, x R"),
    Knob("robots", "vmax", float, 20.0, 0.01, 1e4, help="maximum speed, units/step"),
    Knob("robots", "dt", float, 1.0, 0.1, 5.0, help="time step"),
    Knob("robots", "mass", float, 1.0, 0.01, 1e4, help="robot mass"),
    Knob("robots", "friction", float, 0.1, 0.0, 1.0,
         help="body damping while a robot coasts without a command (v <- (1-f) v)"),
    Knob("robots", "radius", float, 1.0, 0.0, 100.0, help="robot radius, units"),
    Knob("obstacles", "count", int, 90, 0, 100_000, help="obstacles per stage"),
    Knob("obstacles", "radius", float, 10.0, 0.1, 1e4, help="Ro, units"),
    Knob("obstacles", "sense_margin", float, 20.0, 0.0, 1e4,
         help="obstacles sensed within Ro + margin of their centre"),
    Knob("obstacles", "safety_zone", bool, False,
         help="Sec 5.7: sensed from Ro + 25; fmax repulsion inside Ro + 10"),
    Knob("obstacles", "keep_out", float, 50.0, 0.0, 1e4,
         help="clearance from the start cluster and the goal, units"),
    Knob("obstacles", "occlusion", bool, False, help="obstructed perception (Sec 7.2)"),
    Knob("obstacles", "placed", tuple, (),
         help="obstacles placed by hand: a list of (x, y, r) entries, (x, y, z, r) in 3D, "
              "written as TOML arrays; added to the count random ones of every layout "
              "(no keep-out); docs/culdesac.md"),
    Knob("goal", "size", float, 20.0, 0.1, 1e4, help="side of the square goal, units"),
    Knob("goal", "reach", float, 4.0, 0.1, 100.0, help="goal reached within reach x R"),
    Knob("goal", "model", str, "constant", choices=("particle", "constant", "true-distance"),
         help="goal force: particle (the law at min(r, 1.5 R)); constant (a pull of fmax_g at "
              "any distance, the thesis' text); true-distance (the law at r)"),
    Knob("noise", "sensor", float, 0.0, 0.0, 1.0,
         help="relative std of perceived distances (uniform, zero mean)"),
    Knob("noise", "actuation", float, 0.0, 0.0, 1.0,
         help="std of velocity noise as a fraction of vmax (uniform, zero mean)"),
    Knob("controller", "law", str, "lj", choices=("lj", "newtonian"),
         help="force law: a built-in, or a law of your own by its registered name or "
              "package.module:attr (docs/api.md)"),
    Knob("controller", "rules", str, "default",
         help="parameter set: 'default' (shipped for the law) or a JSON file"),
    Knob("medium", "radio_range", float, 0.0, 0.0, 19.9,
         help="message range x R (0: the sensor range); line of sight as perception"),
    Knob("walls", "segments", tuple, (),
         help="walls drawn by hand (2D): a list of [x1, y1, x2, y2, thickness] entries; a "
              "wall is every point within thickness/2 of its segment, sensed, hit and (with "
              "occlusion) blocking sight and radio as an obstacle does; docs/worlds.md"),
    Knob("walls", "map", str, "",
         help="a PNG occupancy picture (dark = wall) turned into walls, beside the segments; "
              "a path relative to the scenario file; origin at its bottom-left corner"),
    Knob("walls", "map_scale", float, 1.0, 1e-6, 1e6, help="world units per map pixel"),
    Knob("walls", "map_threshold", float, 0.5, 0.001, 1.0,
         help="a map pixel is wall when its luminance (0 black .. 1 white) is below this"),
)
# fmt: on

_BY_NAME = {f"{k.section}.{k.key}": k for k in KNOBS}


@dataclass(frozen=True)
class Scenario:
    """A validated scenario; attribute names are ``section_key``."""

    source: str
    world_name: str
    world_kind: str
    world_dimension: int
    world_width: float
    world_height: float
    world_depth: float
    world_stages: int
    world_steps: int
    world_walls: bool
    world_seed: int
    robots_count: int
    robots_formation: str
    robots_desired_distance: float
    robots_sensor_range: float
    robots_start_radius: float
    robots_vmax: float
    robots_dt: float
    robots_mass: float
    robots_friction: float
    robots_radius: float
    obstacles_count: int
    obstacles_radius: float
    obstacles_sense_margin: float
    obstacles_safety_zone: bool
    obstacles_keep_out: float
    obstacles_occlusion: bool
    goal_size: float
    goal_reach: float
    goal_model: str
    noise_sensor: float
    noise_actuation: float
    controller_law: str
    controller_rules: str
    medium_radio_range: float
    obstacles_placed: tuple = ()  # ((x, y[, z], r), ...), validated by from_dict
    walls_segments: tuple = ()  # ((x1, y1, x2, y2, thickness), ...)
    walls_map: str = ""
    walls_map_scale: float = 1.0
    walls_map_threshold: float = 0.5

    # Derived quantities, in world units.
    @property
    def R(self) -> float:
        return self.robots_desired_distance

    @property
    def sensor_range(self) -> float:
        return self.robots_sensor_range * self.R

    @property
    def radio_range(self) -> float:
        return (self.medium_radio_range or self.robots_sensor_range) * self.R

    @property
    def obstacle_margin(self) -> float:
        """Sensing margin beyond the obstacle radius (Ro + 20, or Ro + 25 with safety)."""
        return self.obstacles_sense_margin + (5.0 if self.obstacles_safety_zone else 0.0)

    @property
    def goal_radius(self) -> float:
        return self.goal_reach * self.R

    @property
    def extent(self) -> tuple[float, ...]:
        """World extent of one stage, ``(W, H)`` or ``(W, H, Z)``."""
        e = (self.world_width, self.world_height, self.world_depth)
        return e[: self.world_dimension]

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """Nested ``{section: {key: value}}``, loadable by :func:`from_dict`."""
        out: dict[str, dict[str, Any]] = {}
        for k in KNOBS:
            value = getattr(self, f"{k.section}_{k.key}")
            if (k.kind is tuple or k.section == "walls") and value == k.default:
                if k.section != "walls":  # absent when unset: older dicts stay as they were
                    out.setdefault(k.section, {})
                continue
            if k.kind is tuple:
                value = [list(v) for v in value]
            out.setdefault(k.section, {})[k.key] = value
        return out

    def with_overrides(self, **overrides: Any) -> Scenario:
        """A copy with ``section_key=value`` overrides, validated."""
        data = self.to_dict()
        for name, value in overrides.items():
            section, _, key = name.partition("_")
            if f"{section}.{key}" not in _BY_NAME:
                raise ScenarioError(f"{self.source}: unknown setting {name!r}")
            data.setdefault(section, {})[key] = value
        return from_dict(data, self.source)


def _check(source: str, knob: Knob, value: Any) -> Any:
    where = f"{source}: [{knob.section}] {knob.key}"
    if knob.kind is bool:
        if not isinstance(value, bool):
            raise ScenarioError(f"{where} must be true or false, got {value!r}")
        return value
    if knob.kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ScenarioError(f"{where} must be an integer, got {value!r}")
    elif knob.kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ScenarioError(f"{where} must be a number, got {value!r}")
        value = float(value)
        if value != value or value in (float("inf"), float("-inf")):
            raise ScenarioError(f"{where} must be finite, got {value!r}")
    elif knob.kind is str and not isinstance(value, str):
        raise ScenarioError(f"{where} must be a string, got {value!r}")
    elif knob.kind is tuple:
        if knob.key == "segments":
            return _entries(where, value, (5,), "[x1, y1, x2, y2, thickness]", "thickness")
        return _entries(where, value, (3, 4), "[x, y, r]", "r", " (or [x, y, z, r] in 3D)")
    if knob.section == "controller" and knob.key == "law" and value not in knob.choices:
        return _user_law(where, value)
    if knob.choices is not None and value not in knob.choices:
        allowed = ", ".join(repr(c) for c in knob.choices)
        raise ScenarioError(f"{where} = {value!r} is not allowed; choose one of {allowed}")
    if knob.low is not None and not (knob.low <= value <= knob.high):
        raise ScenarioError(f"{where} = {value!r} is out of range [{knob.low:g}, {knob.high:g}]")
    return value


def _user_law(where: str, value: str) -> str:
    """A law of ``agents.law_registry`` (registered name or ``module:attr``), kept by name."""
    try:
        get_law(value)
    except LawError as exc:
        raise ScenarioError(f"{where}: {exc}") from None
    return value


def _entries(where: str, value: Any, lengths: tuple, form: str, last: str,
             alt: str = "") -> tuple:
    """A list of number lists (``[[x, y, r], ...]``, walls' ``[x1, y1, x2, y2, t]``) as a
    tuple of float tuples whose last value (a radius or thickness) is in [0.1, 1e4]; the
    length of placed obstacles against the dimension is checked by :func:`from_dict`."""
    if not isinstance(value, (list, tuple)):
        raise ScenarioError(f"{where} must be a list of {form} entries, got {value!r}")
    out = []
    for i, entry in enumerate(value):
        ok = isinstance(entry, (list, tuple)) and len(entry) in lengths and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and v == v
            and abs(v) != float("inf") for v in entry)
        if not ok or not 0.1 <= entry[-1] <= 1e4:
            raise ScenarioError(f"{where}: entry {i} {entry!r} must be {form}{alt} of finite "
                                f"numbers with {last} in [0.1, 1e4]")
        out.append(tuple(float(v) for v in entry))
    return tuple(out)


def from_dict(data: dict[str, Any], source: str = "<scenario>") -> Scenario:
    """Validate a nested ``{section: {key: value}}`` mapping into a :class:`Scenario`."""
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: a scenario is a table of sections")
    sections = {k.section for k in KNOBS}
    values: dict[str, Any] = {}
    for section, table in data.items():
        if section not in sections:
            raise ScenarioError(
                f"{source}: unknown section [{section}]; sections are {', '.join(sorted(sections))}"
            )
        if not isinstance(table, dict):
            raise ScenarioError(f"{source}: [{section}] must be a table")
        for key, value in table.items():
            knob = _BY_NAME.get(f"{section}.{key}")
            if knob is None:
                known = ", ".join(k.key for k in KNOBS if k.section == section)
                raise ScenarioError(f"{source}: unknown key [{section}] {key}; known: {known}")
            values[f"{section}_{key}"] = _check(source, knob, value)
    for knob in KNOBS:
        values.setdefault(f"{knob.section}_{knob.key}", knob.default)
    names = {f.name for f in fields(Scenario)}
    scenario = Scenario(source=source, **{k: v for k, v in values.items() if k in names})
    for i, entry in enumerate(scenario.obstacles_placed):
        if len(entry) != scenario.world_dimension + 1:
            form = "[x, y, r]" if scenario.world_dimension == 2 else "[x, y, z, r]"
            raise ScenarioError(f"{source}: [obstacles] placed: entry {i} {list(entry)!r} "
                                f"must be {form} in {scenario.world_dimension}D")
    if (scenario.walls_segments or scenario.walls_map) and scenario.world_dimension != 2:
        raise ScenarioError(f"{source}: [walls] are 2D only (the world has dimension "
                            f"{scenario.world_dimension})")
    if scenario.walls_map:
        # lazy: Pillow costs every process that reads a scenario (sixty agents) start-up time
        from world.maps import walls_from_png  # a bad file is caught here, before a run

        walls_from_png(scenario.walls_map, scenario.walls_map_scale,
                       scenario.walls_map_threshold, source=f"{source}: [walls] map")
    if scenario.world_kind == "field" and scenario.world_stages != 1:
        raise ScenarioError(f"{source}: [world] stages must be 1 for a field "
                            f"(got {scenario.world_stages})")
    return scenario


def builtin_names() -> list[str]:
    root = resources.files("world") / "scenarios"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".toml"))


def load(name_or_path: str, **overrides: Any) -> Scenario:
    """Load a built-in scenario by name or a TOML file by path, then apply overrides."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise ScenarioError(f"{name_or_path}: no such scenario file")
        text, source = path.read_text(encoding="utf-8"), str(path)
    else:
        names = builtin_names()
        if name_or_path not in names:
            raise ScenarioError(
                f"unknown scenario {name_or_path!r}; built-in: {', '.join(names)} (or a .toml path)"
            )
        text = (resources.files("world") / "scenarios" / f"{name_or_path}.toml").read_text("utf-8")
        source = f"{name_or_path}.toml"
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{source}: not valid TOML ({exc})") from None
    walls = data.get("walls")
    if isinstance(walls, dict) and isinstance(walls.get("map"), str) and walls["map"]:
        # a map is relative to its scenario file (a built-in's: world/scenarios)
        base = path.parent if source == str(path) else Path(str(resources.files("world")))
        map_path = Path(walls["map"])
        if not map_path.is_absolute():
            map_path = (base / map_path) if source == str(path) else base / "scenarios" / map_path
        walls["map"] = str(map_path)
    scenario = from_dict(data, source)
    return scenario.with_overrides(**overrides) if overrides else scenario
