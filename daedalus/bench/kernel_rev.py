"""This tree's fused step against the one of an earlier commit, in one process, paired.

The machines this runs on are shared: two runs minutes apart differ by 2x. So both
kernels run here, on the same captured inputs, call after call in alternation, and the
figure is the median of the paired ratios (old / new time), beside each side's best.

How: the commit's kernel sources (``world/kernel/*.py``, or before the package the
``world/kernel*.py`` files) into a package of its own under the user cache
(``$XDG_CACHE_HOME/daedalus/rev-kernels/REV``, compiled once, then loaded from numba's
cache), its ``world.kernel*`` imports renamed to that package. Inputs: an engine of this
tree steps each world for ``warm`` steps, and its last call of the fused step is kept;
the earlier kernel gets the same arguments by parameter name (the ones it does not know
are dropped): the step's input groups by their names (``world.kernel.inputs``) and each
group's fields by theirs, so a kernel of either signature is fed. Both kernels are
bit-identical to the reference, so they also must give the same outputs, which is
checked.
"""

from __future__ import annotations

import inspect
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

WORLDS = (
    ("field", "field", {"robots_count": 40, "obstacles_count": 90, "controller_law": "lj"}),
    ("rooms", "rooms", {}),
    ("field, 1,000 robots", "field", {"robots_count": 1000, "obstacles_count": 100,
                                      "controller_law": "lj"}),
    # the corridor after a stage closed on robots left behind (the warm steps pass the
    # first stage's close): the steps an evolution on the corridor mostly runs
    ("corridor, robots left behind", "corridor", {"obstacles_occlusion": False,
                                                  "world_steps": 200, "controller_law": "lj"}),
)
OUTPUTS = ("out_pos", "out_vel", "out_inside", "out_hit", "out_at_goal", "out_dist_nbrs",
           "out_lcc", "out_vis_count")


class RevError(RuntimeError):
    """The earlier commit's kernel cannot be read: one line for the user."""


def _git(root: Path, *args: str) -> str:
    out = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True,
                         timeout=60)
    if out.returncode != 0:
        raise RevError(f"git {' '.join(args)}: {out.stderr.strip() or 'failed'}")
    return out.stdout


def rev_kernel(rev: str, root: Path | None = None):
    """The ``fused_step`` of commit ``rev`` (imported from its own package) and the full
    commit id."""
    root = root or Path(__file__).resolve().parents[2]
    commit = _git(root, "rev-parse", "--verify", f"{rev}^{{commit}}").strip()
    files = _git(root, "ls-tree", "-r", "--name-only", commit, "world/").split()
    pkg = f"daedalus_rev_{commit[:12]}"
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    folder = base / "daedalus" / "rev-kernels" / commit[:12]
    if "world/kernel/step.py" in files:  # the kernel package
        sources = [f for f in files if f.startswith("world/kernel/") and f.endswith(".py")]
        place, entry = (lambda f: folder / pkg / "kernel" / Path(f).name), f"{pkg}.kernel.step"
        (folder / pkg / "kernel").mkdir(parents=True, exist_ok=True)
    elif "world/kernels.py" in files:  # the files of world/ before the package
        sources = [f for f in files if f.count("/") == 1 and Path(f).name.startswith("kernel")
                   and f.endswith(".py")]
        place, entry = (lambda f: folder / pkg / Path(f).name), f"{pkg}.kernels"
        (folder / pkg).mkdir(parents=True, exist_ok=True)
    else:
        raise RevError(f"{rev}: no world/kernel/step.py or world/kernels.py in that commit")
    (folder / pkg / "__init__.py").write_text("")
    for f in sources:
        text = _git(root, "show", f"{commit}:{f}").replace("world.kernel", f"{pkg}.kernel")
        # the flat layout's imports of its sibling modules through the package
        text = text.replace("from world import (\n    kernel_", f"from {pkg} import (\n    kernel_")
        text = text.replace("from world import kernel_", f"from {pkg} import kernel_")
        target = place(f)
        if not target.exists() or target.read_text() != text:  # keep numba's cache valid
            target.write_text(text)
    if str(folder) not in sys.path:
        sys.path.insert(0, str(folder))
    module = __import__(entry, fromlist=["fused_step"])
    return module.fused_step, commit


def _captured(name: str, over: dict, envs: int, warm: int):
    """(the fused step's arguments by name, robot-steps per call) after ``warm`` steps."""
    from agents import params
    from world import scenario
    from world.engine import BatchEngine

    sc = scenario.load(name, **over)
    eng = BatchEngine(sc, list(range(1, envs + 1)), params.load(sc.controller_law))
    names = list(inspect.signature(eng._fused_step.py_func).parameters)
    kept = {}
    step = eng._fused_step

    def grab(*a):
        kept["args"] = a
        return step(*a)

    eng._fused_step = grab
    for _ in range(warm):
        eng.step()
    return _by_name(dict(zip(names, kept["args"]))), eng.B * eng.N


def _by_name(args: dict) -> dict:
    """The step's arguments by name, and each input group's fields by theirs."""
    from world.kernel.inputs import STEP_INPUTS

    out = dict(args)
    for group in STEP_INPUTS:
        name = group.__name__.lower()
        if name in args:
            out.update(zip(group._fields, args[name]))
    return out


def _call(fn, by_name: dict) -> tuple:
    names = list(inspect.signature(fn.py_func).parameters)
    missing = [n for n in names if n not in by_name]
    if missing:
        raise RevError(f"the earlier kernel takes arguments this tree has not: {missing}")
    return tuple(by_name[n] for n in names)


def _outputs(fn, args: tuple, by_name: dict) -> list[np.ndarray]:
    fn(*args)
    return [by_name[k].copy() for k in OUTPUTS if k in by_name]


def compare(rev: str, envs: int = 20, warm: int = 300, repeats: int = 7, calls: int = 20,
            report=print) -> dict:
    """Time this tree's kernel and ``rev``'s on each world of :data:`WORLDS`."""
    import numba

    from world.kernel.step import fused_step

    numba.set_num_threads(1)
    old, commit = rev_kernel(rev)
    report(f"against {commit[:12]} ({rev}); compiling or loading both kernels ...")
    rows = []
    for label, name, over in WORLDS:
        by_name, robots = _captured(name, over, envs, warm)
        new_args, old_args = _call(fused_step, by_name), _call(old, by_name)
        same = all(np.array_equal(a, b) for a, b in zip(_outputs(old, old_args, by_name),
                                                          _outputs(fused_step, new_args,
                                                                   by_name)))
        t_old, t_new = [], []
        for _ in range(repeats):
            for fn, args, out in ((old, old_args, t_old), (fused_step, new_args, t_new)):
                t0 = time.perf_counter()
                for _ in range(calls):
                    fn(*args)
                out.append((time.perf_counter() - t0) / calls)
        ratios = sorted(a / b for a, b in zip(t_old, t_new))
        row = {"world": label, "robot_steps_per_call": robots, "old_best_s": min(t_old),
               "new_best_s": min(t_new), "old_s": t_old, "new_s": t_new,
               "speedup_median_paired": ratios[len(ratios) // 2],
               "old_robot_steps_per_s": robots / min(t_old),
               "new_robot_steps_per_s": robots / min(t_new), "same_outputs": same}
        rows.append(row)
        report(f"{label}: {row['old_robot_steps_per_s'] / 1e6:.2f} -> "
               f"{row['new_robot_steps_per_s'] / 1e6:.2f} M robot-steps/s (best of {repeats}), "
               f"{row['speedup_median_paired']:.2f}x (median of the paired ratios); "
               f"same outputs: {same}")
    return {"against": commit, "rev": rev, "envs": envs, "warm_steps": warm,
            "repeats": repeats, "calls": calls, "threads": 1, "worlds": rows,
            "timing": "kernel call alone (no Python step around it), one thread; "
                      f"{repeats} alternated rounds of {calls} calls each side"}
