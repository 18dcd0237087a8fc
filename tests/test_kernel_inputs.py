"""The steps' inputs are defined once (``world.kernel.inputs``): both steps take the same
groups and unpack each into its fields' names, in order; no compiled function takes
more than 16 parameters."""

from __future__ import annotations

import ast
import inspect
import textwrap

import numba
import numpy as np

import world.kernel as kernel_package
from world.kernel import inputs, step, wide

MAX_PARAMETERS = 16


def _unpacked(fn) -> dict[str, list[str]]:
    """parameter -> the names its tuple is unpacked into, in the function's body."""
    tree = ast.parse(textwrap.dedent(inspect.getsource(fn.py_func)))
    out = {}
    for node in ast.walk(tree):
        if (isinstance(node, ast.Assign) and isinstance(node.value, ast.Name)
                and isinstance(node.targets[0], ast.Tuple)):
            out[node.value.id] = [t.id for t in node.targets[0].elts]
    return out


def test_both_steps_take_the_groups_and_unpack_each_as_defined():
    for fn in (step.fused_step, wide.wide_step):
        assert tuple(inspect.signature(fn.py_func).parameters) == inputs.STEP_PARAMETERS
        got = _unpacked(fn)
        for group in inputs.STEP_INPUTS:
            name = group.__name__.lower()
            assert got.get(name) == list(group._fields), (fn.__name__, name)


@numba.njit(parallel=True)
def _write_from_a_tuple(outs, n):
    (out,) = outs
    for b in numba.prange(n):
        out[b] = 1.0


def test_numba_still_drops_a_parallel_loops_writes_to_an_array_from_a_tuple():
    """Why the outputs are parameters of their own. If numba ever keeps these writes,
    this fails: the outputs may then join the groups."""
    out = np.zeros(4)
    _write_from_a_tuple((out,), 4)
    assert not out.any()


def test_no_compiled_kernel_takes_more_than_16_parameters():
    seen = 0
    for name in kernel_package.__all__ if hasattr(kernel_package, "__all__") else dir(
            kernel_package):
        module = getattr(kernel_package, name)
        if not inspect.ismodule(module) or not module.__name__.startswith("world.kernel."):
            continue
        for value in vars(module).values():
            if isinstance(value, numba.core.registry.CPUDispatcher) \
                    and value.py_func.__module__ == module.__name__:
                seen += 1
                count = len(inspect.signature(value.py_func).parameters)
                assert count <= MAX_PARAMETERS, f"{module.__name__}.{value.__name__}: {count}"
    assert seen > 40
