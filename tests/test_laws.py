"""Force laws against hand-computed values, and the kernel's scalar twins against them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents import laws
from agents.genome import LENNARD_JONES, LJ_SPEC, NEWTONIAN, NEWTONIAN_SPEC
from world.kernel import laws as kernels

R = 50.0


def lj(eps=1.0, c=2.0, d=1.0, fmax=5.0, **other):
    base = dict(eps_r=eps, c_r=c, d_r=d, fmax_r=fmax, eps_o=1.0, c_o=1.0, d_o=1.0, fmax_o=5.0,
                eps_g=1.0, c_g=1.0, d_g=1.0, fmax_g=5.0, fr=0.1)
    base.update(other)
    return LJ_SPEC.from_dict(base)


def newton(G=1000.0, p=2.0, fmax=5.0, **other):
    base = dict(G_r=G, p_r=p, fmax_r=fmax, G_o=1000.0, p_o=1.0, fmax_o=5.0, G_g=1000.0,
                p_g=1.0, fmax_g=5.0, fr=0.1)
    base.update(other)
    return NEWTONIAN_SPEC.from_dict(base)


def test_genome_sizes_and_bounds():
    assert NEWTONIAN_SPEC.size == 10 and LJ_SPEC.size == 13
    assert LJ_SPEC.low[LJ_SPEC.names.index("eps_r")] == 1.0
    assert LJ_SPEC.high[LJ_SPEC.names.index("eps_r")] == 20.0
    assert NEWTONIAN_SPEC.high[NEWTONIAN_SPEC.names.index("G_g")] == 5000.0
    with pytest.raises(ValueError, match="outside"):
        LJ_SPEC.check(np.full(13, 30.0))
    with pytest.raises(ValueError, match="13 alleles"):
        LJ_SPEC.check(np.ones(10))


def test_lj_hand_computed_value():
    # eps=1, c=2, d=1 at r = R: 24 (2 - 2) / R = 0 (equilibrium at R because 2d = c).
    g = lj()
    assert laws.robot_robot(LENNARD_JONES, g, np.array(R), R) == pytest.approx(0.0, abs=1e-15)
    # r = 2R: q = 1/2 -> 24 (2 * 2**-12 - 2 * 2**-6) / 100
    want = 24.0 * (2.0 * 2.0**-12 - 2.0 * 2.0**-6) / (2 * R)
    assert laws.robot_robot(LENNARD_JONES, g, np.array(2 * R), R) == pytest.approx(want, rel=1e-12)


def test_lj_sign_changes_at_the_desired_distance():
    g = lj(eps=5.0, c=4.0, d=2.0, fmax=5.0)
    r = np.array([0.8 * R, 0.99 * R, 1.01 * R, 1.4 * R])
    f = laws.robot_robot(LENNARD_JONES, g, r, R)
    assert f[0] > 0 and f[1] > 0, "repulsive below R"
    assert f[2] < 0 and f[3] < 0, "attractive above R"


def test_fmax_clamps_both_ways():
    g = lj(eps=20.0, c=10.0, d=10.0, fmax=2.5)
    assert laws.robot_robot(LENNARD_JONES, g, np.array(5.0), R) == 2.5
    g = lj(eps=20.0, c=10.0, d=1.0, fmax=1.5)
    assert laws.robot_robot(LENNARD_JONES, g, np.array(1.2 * R), R) == -1.5


def test_newtonian_sign_cutoff_and_clamp():
    g = newton(G=1000.0, p=1.0, fmax=5.0)
    assert laws.robot_robot(NEWTONIAN, g, np.array(40.0), R) == 5.0  # 1000 / 40 = 25 > fmax
    g = newton(G=100.0, p=2.0, fmax=5.0)
    assert laws.robot_robot(NEWTONIAN, g, np.array(40.0), R) == pytest.approx(100.0 / 1600.0)
    assert laws.robot_robot(NEWTONIAN, g, np.array(60.0), R) == pytest.approx(-100.0 / 3600.0)
    assert laws.robot_robot(NEWTONIAN, g, np.array(1.5 * R), R) == pytest.approx(-100.0 / 75.0**2)
    assert laws.robot_robot(NEWTONIAN, g, np.array(1.5 * R + 1e-9), R) == 0.0


def test_obstacles_only_repel_and_safety_zone_gives_fmax():
    g = lj(eps_o=1.0, c_o=10.0, d_o=1.0, fmax_o=4.0)  # attractive near the sensing edge
    f = laws.obstacle_robot(LENNARD_JONES, g, np.array([25.0, 29.0]), 30.0, 0.0)
    assert np.all(f >= 0.0)
    f = laws.obstacle_robot(LENNARD_JONES, g, np.array([15.0, 25.0]), 35.0, 20.0)
    assert f[0] == 4.0


def test_goal_force_is_constant_far_from_the_goal():
    g = lj(eps_g=10.0, c_g=10.0, d_g=1.0, fmax_g=2.0)
    f = laws.goal_robot(LENNARD_JONES, g, np.array([100.0, 500.0, 5000.0]), R)
    assert f[0] == f[1] == f[2] == -2.0, "attractive, saturated at fmax_g"


@pytest.mark.parametrize("law,spec", [(LENNARD_JONES, LJ_SPEC), (NEWTONIAN, NEWTONIAN_SPEC)])
def test_kernel_twins_are_bit_identical(law, spec):
    rng = np.random.default_rng(3)
    for _ in range(300):
        g = spec.low + rng.uniform(size=spec.size) * (spec.high - spec.low)
        r = float(rng.uniform(0.5, 200.0))
        want = float(rng.choice([R, math.sqrt(2) * R]))
        gp = np.zeros(13)
        gp[: spec.size] = g
        assert kernels.robot_robot(law, gp, r, want) == laws.robot_robot(law, g, np.array(r), want)
        assert kernels.obstacle_robot(law, gp, r, 30.0, 20.0) == laws.obstacle_robot(
            law, g, np.array(r), 30.0, 20.0)
        assert kernels.goal_robot(law, gp, r, R) == laws.goal_robot(law, g, np.array(r), R)
