"""README.md's performance tables, generated from the measurement artifacts.

Each table lives between ``<!-- tables:begin NAME -->`` and ``<!-- tables:end NAME -->``
in README.md; :func:`render` rewrites what is between the markers from the artifact
files (docs/artifacts/bench-*.json, written by ``daedalus bench ... --artifact``) and
from the provenance of the shipped evolved parameter sets (agents/params/*-evolved.json).
Every block cites its file and the command, commit and date that produced it; a missing
file gives "not measured yet: run <command>", a field the file does not carry gives
"not recorded". Nothing is estimated or filled in by hand.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

from daedalus import artifacts
from daedalus.evolve_table import SHIPPED, evolve_rows
from daedalus.table_cells import NOT_RECORDED
from daedalus.table_cells import num as _num
from daedalus.table_cells import yes as _yes
from daedalus.tables_distributed import costs_table, distributed_table, in_situ_table, scale_table
from observer.experiments import online_report
from observer.experiments.rooms_report import markdown, title
from observer.law_shapes_report import shapes_markdown

ROOT = artifacts.ROOT
README = ROOT / "README.md"
PARAMS = ROOT / "agents" / "params"


class TablesError(ValueError):
    """README.md lacks a block's markers, or an artifact is unreadable."""


@dataclass(frozen=True)
class Block:
    name: str
    file: str  # artifact file name in the artifacts directory
    command: str  # the command that writes it
    render: object  # (raw, provenance) -> list of lines


def _cite(doc: dict, path: str) -> str:
    prov = doc.get("provenance") or {}
    commit = prov.get("commit")
    commit = commit[:7] if isinstance(commit, str) and commit != "unknown" else NOT_RECORDED
    if prov.get("dirty"):
        commit += " (working tree had uncommitted changes)"
    load = prov.get("loadavg")
    load = f"{load[0]}" if isinstance(load, list) and load else NOT_RECORDED
    return (f"From `{path}`, written by `{prov.get('command', NOT_RECORDED)}` at commit "
            f"{commit}, {prov.get('date', NOT_RECORDED)}; {prov.get('nproc', NOT_RECORDED)} "
            f"cores, load average {load} at the end, "
            f"{_num(prov.get('seconds'), '.0f', ' s')} in all.")


def _kernel(raw: dict) -> list[str]:
    against = raw.get("against")
    lines = [f"Against commit {against[:7] if isinstance(against, str) else NOT_RECORDED}; "
             f"timing: {raw.get('timing', NOT_RECORDED)}; {raw.get('envs')} environments.", "",
             "| world | robot-steps per call | earlier kernel, robot-steps/s | this kernel, "
             "robot-steps/s | speed-up (median of paired ratios) | same outputs |",
             "|---|---|---|---|---|---|"]
    for w in raw.get("worlds", []):
        lines.append(f"| {w.get('world')} | {w.get('robot_steps_per_call')} | "
                     f"{_num(w.get('old_robot_steps_per_s'), ',.0f')} | "
                     f"{_num(w.get('new_robot_steps_per_s'), ',.0f')} | "
                     f"{_num(w.get('speedup_median_paired'), '.2f', 'x')} | "
                     f"{_yes(w.get('same_outputs'))} |")
    return lines


def _engine(raw: dict) -> list[str]:
    envs, n, steps = raw.get("envs"), raw.get("robots"), raw.get("steps")
    win = raw.get("window_steps")
    lines = [f"Timing: {raw.get('timing', NOT_RECORDED)}; {raw.get('threads')} numba "
             f"thread(s); {raw.get('obstacles')} obstacles.", "",
             "| path | work | robot-steps/s |", "|---|---|---|",
             f"| kernel | {envs} envs x {n} robots x {steps} steps | "
             f"{_num(raw.get('robot_steps_per_s'), ',.0f')} |",
             f"| kernel, first {win} steps | {envs} envs x {n} robots x {win} steps | "
             f"{_num(raw.get('window_robot_steps_per_s'), ',.0f')} |",
             f"| reference (numpy perceive, mind step, body) | {envs} envs x {n} robots x "
             f"{win} steps | {_num(raw.get('reference_robot_steps_per_s'), ',.0f')} |"]
    def row(label, robots, rate, note=""):
        return (f"| kernel, {label} | {envs} envs x {robots} robots x {steps} steps | "
                f"{_num(rate, ',.0f')}{note} |")

    every = raw.get("all_threads")
    if every:
        lines.append(row(f"all {every.get('threads')} threads", n,
                         every.get("robot_steps_per_s"),
                         f" ({_num(every.get('vs_beside'), '.2f', 'x')} one thread's beside it)"))
    rooms = raw.get("rooms")
    if rooms:  # artifacts older than the walls have no rooms row
        lines.append(row(f"rooms world ({rooms.get('walls')} walls, {rooms.get('obstacles')} "
                         "obstacles, occlusion)", rooms.get("robots"),
                         rooms.get("robot_steps_per_s")))
    for v in raw.get("rooms_variants", []):
        lines.append(row(f"the rooms world, {v.get('label')}",
                         rooms.get("robots") if rooms else NOT_RECORDED,
                         v.get("robot_steps_per_s"),
                         f" ({_num(v.get('vs_field'), '.2f', 'x')} the field's run beside it)"))
    occ = raw.get("field_occluded")
    if occ:
        lines.append(row(f"the field with occlusion and {occ.get('robots')} robots",
                         occ.get("robots"), occ.get("robot_steps_per_s"),
                         f" (the rooms beside it: {_num(occ.get('rooms_vs'), '.2f', 'x')})"))
    rooms40 = raw.get("rooms40")
    if rooms40:
        lines.append(row(f"the same rooms world with {rooms40.get('robots')} robots",
                         rooms40.get("robots"), rooms40.get("robot_steps_per_s")))
    lines += ["",
             f"Kernel / reference on the same window: "
             f"{_num(raw.get('ratio'), '.0f', 'x')}; identical positions: "
             f"{_yes(raw.get('reference_identical'))}; every timed window live (all "
             f"environments advancing, robots moving on the last step): "
             f"{_yes(raw.get('live'))}."
             + (f" Rooms / field robot-steps/s: {_num(raw.get('rooms_vs_field'), '.2f', 'x')}"
                + (f" ({_num(raw.get('rooms40_vs_field'), '.2f', 'x')} with the field's robot "
                   "count)" if rooms40 else "") + "." if rooms else ""), "",
             "| robots | obstacles | steps | steps/s | robot-steps/s | cost per robot-step "
             f"vs {n} robots | steps/s, wide step on all threads | wide / one thread | "
             "same positions |", "|---|---|---|---|---|---|---|---|---|"]
    for row in raw.get("scale", []):
        wide = row.get("wide_threads")
        lines.append(f"| {row.get('robots')} | {row.get('obstacles')} | {row.get('steps')} | "
                     f"{_num(row.get('steps_per_s'), '.0f')} | "
                     f"{_num(row.get('robot_steps_per_s'), ',.0f')} | "
                     f"{_num(row.get('cost_vs_40'), '.2f', 'x')} | "
                     + (f"{_num(row.get('wide_steps_per_s'), '.0f')} ({wide} threads) | "
                        f"{_num(row.get('wide_vs_one_thread'), '.2f', 'x')} | "
                        f"{_yes(row.get('wide_identical'))} |" if wide else
                        f"{NOT_RECORDED} | {NOT_RECORDED} | {NOT_RECORDED} |"))
    return lines + _beside_load(raw.get("beside_load"))


def _beside_load(load: dict | None) -> list[str]:
    """The engine's own choice of step against the one-thread fused step, quiet and
    beside a busy core (daedalus.bench.engine_busy)."""
    if not load:
        return []
    lines = ["", f"The engine's own choice (`kernel_step=\"auto\"`) on {load['threads']} "
             f"threads against the fused step on one, windows of about "
             f"{load['window_s']:g} s, quiet and beside one busy loop on core "
             f"{load['busy_core']} (best of the repeats; what auto kept, per repeat):", "",
             "| world | load | fused, one thread (steps/s) | auto (steps/s) | auto / fused | "
             "auto kept | every thread forced / fused | same positions |",
             "|---|---|---|---|---|---|---|---|"]
    for row in load["rows"]:
        for key, label in (("quiet", "quiet"), ("busy", "a busy core")):
            r = row[key]
            lines.append(f"| {row['what']} | {label} | {_num(r['fused_steps_per_s'], '.0f')} "
                         f"| {_num(r['auto_steps_per_s'], '.0f')} | "
                         f"{_num(r['auto_vs_fused'], '.2f', 'x')} | "
                         f"{', '.join(r['auto_kept'])} | "
                         f"{_num(r.get('forced_vs_fused'), '.2f', 'x')} | "
                         f"{_yes(r['identical'])} |")
    return lines


def _start(raw: dict) -> list[str]:
    """Command to first tick of ``daedalus run``, empty numba cache and filled."""
    tgt = raw.get("targets_s") or {}
    lines = [f"Median of {raw.get('repeats', NOT_RECORDED)} rounds, each a run on an empty "
             f"numba cache and then one on the cache it filled; {raw.get('ticks')} ticks a run. "
             f"Targets: first tick within {_num(tgt.get('cold'), '.0f', ' s')} cold, "
             f"{_num(tgt.get('warm'), '.0f', ' s')} warm.", "",
             "| agents | cold: command to first tick | warm: command to first tick | "
             "cold: kernels compiled after | agents that logged \"world silent\" |",
             "|---|---|---|---|---|"]
    for row in raw.get("rows") or []:
        lines.append(f"| {row.get('agents')} | {_num(row.get('cold_first_tick_s'), '.1f', ' s')} "
                     f"| {_num(row.get('warm_first_tick_s'), '.1f', ' s')} "
                     f"| {_num(row.get('cold_kernels_ready_s'), '.0f', ' s')} "
                     f"| {_num(row.get('world_silent'), 'd')} |")
    return lines


def _tests(raw: dict) -> list[str]:
    """The README's test command on a fresh clone."""
    c = raw.get("counts") or {}
    told = ", ".join(f"{n} {k}" for k, n in c.items()) or NOT_RECORDED
    return [f"`{raw.get('command', NOT_RECORDED)}` on a fresh clone: "
            f"{_num(raw.get('seconds'), '.0f', ' s')} in all — the install "
            f"{_num(raw.get('install_seconds'), '.0f', ' s')}, the numba kernels' compile "
            f"{_num(raw.get('warmup_seconds'), '.0f', ' s')}, the tests "
            f"{_num(raw.get('pytest_seconds'), '.0f', ' s')} ({told}; exit code "
            f"{raw.get('returncode', NOT_RECORDED)})."]


BLOCKS = [
    Block("start", "bench-start.json", "daedalus bench start --artifact "
          "docs/artifacts/bench-start.json", _start),
    Block("tests", "test-suite.json", "daedalus bench tests --artifact "
          "docs/artifacts/test-suite.json", _tests),
    Block("engine", "bench-engine.json", "daedalus bench engine --artifact "
          "docs/artifacts/bench-engine.json", _engine),
    Block("kernel", "bench-kernel.json", "daedalus bench kernel --against 8541295 --artifact "
          "docs/artifacts/bench-kernel.json", _kernel),
    Block("kernel-package", "bench-kernel-package.json", "daedalus bench kernel --against "
          "48422e7 --artifact docs/artifacts/bench-kernel-package.json", _kernel),
    Block("distributed", "bench-distributed.json", "daedalus bench distributed --counts "
          "60,100 --ticks 300 --artifact docs/artifacts/bench-distributed.json", distributed_table),
    Block("scale", "bench-scale.json", "daedalus bench scale --robots 1000 --per-process "
          "50,100,250,500 --ticks 300 --artifact docs/artifacts/bench-scale.json", scale_table),
    Block("scale-10000", "bench-scale-10000.json", "daedalus bench scale --robots 10000 "
          "--per-process 500 --ticks 300 --artifact docs/artifacts/bench-scale-10000.json",
          scale_table),
    Block("scale-netns", "bench-scale-netns.json", "daedalus bench scale --netns --robots 1000 "
          "--ticks 100 --artifact docs/artifacts/bench-scale-netns.json", scale_table),
    Block("realtime-100", "bench-realtime-100.json", "daedalus bench scale --robots 100 "
          "--per-process 1 --scenario corridor --rate 10 --ticks 300 --artifact "
          "docs/artifacts/bench-realtime-100.json", scale_table),
    Block("realtime-1000", "bench-realtime-1000.json", "daedalus bench scale --robots 1000 "
          "--rate 10 --ticks 300 --artifact docs/artifacts/bench-realtime-1000.json", scale_table),
]
# Blocks of docs/distributed.md (rendered there when its markers are present)
DOC_BLOCKS = [
    Block("costs", "bench-distributed.json", "daedalus bench distributed --counts 60,100 "
          "--ticks 300 --artifact docs/artifacts/bench-distributed.json", costs_table),
    Block("tick-in-situ", "bench-distributed.json", "daedalus bench distributed --counts "
          "60,100 --ticks 300 --artifact docs/artifacts/bench-distributed.json", in_situ_table),
    Block("costs-scale", "bench-scale.json", "daedalus bench scale --robots 1000 --per-process "
          "50,100,250,500 --ticks 300 --artifact docs/artifacts/bench-scale.json", costs_table),
    Block("costs-scale-10000", "bench-scale-10000.json", "daedalus bench scale --robots 10000 "
          "--per-process 500 --ticks 300 --artifact docs/artifacts/bench-scale-10000.json",
          costs_table),
]
DOCS = ROOT / "docs" / "distributed.md"
FIRST_HOUR = ROOT / "docs" / "first-hour.md"


def _first_hour(raw: dict) -> list[str]:
    """docs/first-hour.md's commands: the seconds each took here, then what each printed."""
    lines = ["| command | seconds | timed |", "|---|---|---|"]
    lines += [f"| `{s['command']}` | {s['seconds']:.1f} | {s['until']} |" for s in raw["steps"]]
    lines += ["", f"{raw['seconds']:.0f} s for the whole page; not run: "
              + ", ".join(f"`{c}`" for c in raw.get("pip", [])) + " (it needs the registry).",
              "", "What each printed (stdout, then stderr; long outputs cut in the middle):", ""]
    for s in raw["steps"]:
        printed = [*s["stdout"], *s["stderr"]] or ["(nothing)"]
        lines += [f"`{s['command']}`", "", "```", *printed, "```", ""]
    return lines[:-1]


FIRST_HOUR_BLOCKS = [
    Block("first-hour", "first-hour.json", "daedalus bench first-hour --artifact "
          "docs/artifacts/first-hour.json", _first_hour),
]


def _rooms(raw: dict) -> list[str]:
    """The rooms experiment's table (the same text as the rooms.md it wrote)."""
    rows = raw.get("curves") or []
    if not rows:
        return [f"The artifact has no curves ({NOT_RECORDED})."]
    return markdown(rows, title(raw)).rstrip("\n").splitlines()


# Blocks of docs/results.md (the artifact's own directory is cited beside it)
def _shapes(raw: dict) -> list[str]:
    return shapes_markdown(raw)


def _online(part: str):
    def render(raw: dict) -> list[str]:
        return getattr(online_report, f"{part}_markdown")(raw)
    return render


_ONLINE = ("daedalus experiment online --figure all --runs 100 --workers 2 --out "
           "docs/artifacts/experiment-online --artifact docs/artifacts/experiment-online.json")

RESULTS_BLOCKS = [
    *[Block(f"online-{part}", "experiment-online.json", _ONLINE, _online(part))
      for part in ("survivors", "collided", "paired", "events", "losses")],
    Block("law-shapes", "law-shapes.json", "daedalus shapes --artifact "
          "docs/artifacts/law-shapes.json", _shapes),
    Block("rooms", "experiment-rooms.json", "daedalus experiment rooms --runs 100 --workers 2 "
          "--pictures --out docs/artifacts/experiment-rooms --artifact "
          "docs/artifacts/experiment-rooms.json", _rooms),
]
RESULTS = ROOT / "docs" / "results.md"
EVOLVED = [("lj", "lj-evolved.json"), ("newtonian", "newtonian-evolved.json")]


def _shown(path: Path) -> str:
    try:
        return str(path.resolve().relative_to(ROOT))
    except ValueError:
        return str(path)


def _bench_block(block: Block, directory: Path) -> list[str]:
    path = directory / block.file
    if not path.exists():
        return [f"Not measured yet: run `{block.command}`."]
    try:
        doc = artifacts.read(path)
    except artifacts.ArtifactError as exc:
        raise TablesError(str(exc)) from None
    shown = _shown(path)
    return [f"<!-- artifacts: {shown} -->", _cite(doc, shown), ""] + block.render(doc["raw"])


def _shipped_params(path: Path) -> list[float] | None:
    try:
        values = json.loads(path.read_text(encoding="utf-8")).get("params")
    except (OSError, ValueError):
        return None
    values = list(values.values()) if isinstance(values, dict) else values
    return [float(v) for v in values] if isinstance(values, list) else None


def _evolution_block(params_dir: Path, directory: Path | None = None) -> list[str]:
    """One row per law: the evolve artifact (docs/artifacts/evolve-LAW.json) if it was
    measured, else the provenance stored in the shipped parameter set."""
    directory = artifacts.DIR if directory is None else directory
    rows, cited = [], []
    for law, name in EVOLVED:
        art = directory / f"evolve-{law}.json"
        path = params_dir / name
        if art.exists():
            try:
                doc = artifacts.read(art)
            except artifacts.ArtifactError as exc:
                raise TablesError(str(exc)) from None
            prov, raw = doc["provenance"], doc["raw"]
            shown = _shown(art)
            cited.append(shown)
            shipped = _shipped_params(path)
            same = ("yes" if shipped == [float(v) for v in raw.get("best_params") or []]
                    else "no")
            commit = prov.get("commit")
            commit = commit[:7] if isinstance(commit, str) else NOT_RECORDED
            if prov.get("dirty"):
                commit += " (uncommitted changes)"
            load = prov.get("loadavg") or [None]
            rows.append(f"| {law} | `{shown}` | `{prov.get('command', NOT_RECORDED)}` | "
                        f"{_num(prov.get('seconds'), '.1f', ' s')} | "
                        f"{_num(raw.get('workers'), 'd')} | "
                        f"{_num(raw.get('best_penalty'), '.4f')} | "
                        f"{_num(raw.get('evaluated_total'), 'd')} | {same} | {commit} | "
                        f"{prov.get('date', NOT_RECORDED)} | {_num(load[0], '.2f')} |")
            continue
        shown = _shown(path)
        try:
            prov = json.loads(path.read_text(encoding="utf-8")).get("provenance") or {}
        except FileNotFoundError:
            rows.append(f"| {law} | | not measured yet: run `daedalus evolve --law {law} "
                        f"--artifact docs/artifacts/evolve-{law}.json` | | | | | | | | |")
            continue
        except (OSError, ValueError) as exc:
            raise TablesError(f"{path}: not readable as JSON ({exc})") from None
        cited.append(shown)
        secs = prov.get("wall_seconds", prov.get("seconds"))
        rows.append(f"| {law} | `{shown}` (provenance) | `{prov.get('command', NOT_RECORDED)}`"
                    f" | {_num(secs, '.1f', ' s')} | {NOT_RECORDED} | "
                    f"{_num(prov.get('best_penalty'), '.4f')} | {NOT_RECORDED} | yes | "
                    f"{NOT_RECORDED} | {prov.get('machine', NOT_RECORDED)} | "
                    f"{NOT_RECORDED} |")
    # the training world's sizes come from its scenario file, cited beside the runs
    cited.append("world/scenarios/field.toml")
    head = ([f"<!-- artifacts: {' '.join(cited)} -->"] if cited else []) + [
        "Offline evolution at thesis scale (population 100, 100 generations, 5 environments, "
        "40 robots, 90 obstacles, 2000 steps): wall time of the whole command, and whether "
        "it produced exactly the shipped parameter set:", "",
        "| law | from | command | wall time | workers | best penalty | genomes run | "
        "same parameters as shipped | commit | date | load average at the end |",
        "|---|---|---|---|---|---|---|---|---|---|---|"]
    return head + rows


def generate(directory: Path | None = None, params_dir: Path | None = None) -> dict[str, str]:
    """Every README block's text (between its markers), by name."""
    directory = artifacts.DIR if directory is None else Path(directory)
    params_dir = PARAMS if params_dir is None else Path(params_dir)
    out = {b.name: "\n".join(_bench_block(b, directory)) for b in BLOCKS}
    out["evolution"] = "\n".join(_evolution_block(params_dir, directory))
    return out


def generate_docs(directory: Path | None = None) -> dict[str, str]:
    """The blocks of docs/distributed.md, by name."""
    directory = artifacts.DIR if directory is None else Path(directory)
    return {b.name: "\n".join(_bench_block(b, directory)) for b in DOC_BLOCKS}


def generate_first_hour(directory: Path | None = None) -> dict[str, str]:
    """The blocks of docs/first-hour.md, by name."""
    directory = artifacts.DIR if directory is None else Path(directory)
    return {b.name: "\n".join(_bench_block(b, directory)) for b in FIRST_HOUR_BLOCKS}


def generate_results(directory: Path | None = None) -> dict[str, str]:
    """The blocks of docs/results.md, by name."""
    directory = artifacts.DIR if directory is None else Path(directory)
    out = {b.name: "\n".join(_bench_block(b, directory)) for b in RESULTS_BLOCKS}
    cited = " ".join(_shown(directory / f"{s}.json") for s in SHIPPED
                     if (directory / f"{s}.json").exists())
    out["evolve-runs"] = "\n".join([f"<!-- artifacts: {cited} -->", ""]
                                   + evolve_rows(directory, PARAMS))
    return out


def _pattern(name: str) -> re.Pattern:
    return re.compile(rf"(<!-- tables:begin {re.escape(name)} -->\n)(.*?)"
                      rf"(<!-- tables:end {re.escape(name)} -->)", re.S)


def render(text: str, blocks: dict[str, str]) -> str:
    """``text`` with every block's markers filled with ``blocks``; TablesError if absent."""
    for name, body in blocks.items():
        pat = _pattern(name)
        if not pat.search(text):
            raise TablesError(f"README lacks the markers <!-- tables:begin {name} --> / "
                              f"<!-- tables:end {name} -->")
        text = pat.sub(lambda m, body=body: m.group(1) + body + "\n" + m.group(3), text,
                       count=1)
    return text


def differing(text: str, blocks: dict[str, str]) -> list[str]:
    """Names of the blocks whose text in ``text`` is not what the artifacts give."""
    out = []
    for name, body in blocks.items():
        m = _pattern(name).search(text)
        if m is None or m.group(2) != body + "\n":
            out.append(name)
    return out
