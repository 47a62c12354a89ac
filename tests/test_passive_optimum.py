"""The minimum-input gait's zero-input limit: the optimiser finds the passive compass gait.

Given the compass gait's model, slope, period and step length from Newton
shooting (and clearance off, as the compass-gait literature), the optimal
Hermite gait needs less torque with every refinement of the trajectory, and
its start approaches the shooting fixed point; with the period free it finds
the passive period itself.
"""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import pytest

from pinbiped import Biped
from pinbiped.passive import compass_gait_table
from pinbiped.shooting import PassiveCycle, find_cycle, passive_walker, symmetric_guess
from pinbiped.solver import solve
from pinbiped.urdf import biped_urdf

SLOPE = np.radians(3.0)


@pytest.fixture(scope="module")
def biped() -> Biped:
    return Biped(biped_urdf(compass_gait_table()))


@pytest.fixture(scope="module")
def cycle(biped: Biped) -> PassiveCycle:
    walker = passive_walker(biped, SLOPE)
    cycle = find_cycle(walker, symmetric_guess(walker, 0.22, 1.0))
    assert cycle.spectral_radius < 1  # the stable cycle (period 0.734 s), see docs/PASSIVE.md
    return cycle


def _options(cycle: PassiveCycle) -> dict[str, object]:
    return {
        "slope": SLOPE,
        "lock_knee": "both",
        "clearance": False,
        "step_length": cycle.step_length,
    }


def test_j_falls_to_zero_and_the_start_reaches_the_fixed_point(
    biped: Biped, cycle: PassiveCycle
) -> None:
    j, rate_error = [], []
    for m in (1, 2, 4, 8):
        sol = solve(biped, period=cycle.period, segments=m, **_options(cycle))
        assert sol.info.success, m
        start = sol.problem.knots(sol.x)[0]
        np.testing.assert_allclose(start[0], cycle.state[:4], atol=1e-9)  # the touchdown pose
        j.append(sol.J)
        rate_error.append(np.abs(start[1] - cycle.state[4:]).max())
    assert all(b < 0.01 * a for a, b in pairwise(j)), j
    assert j[-1] < 1e-9, j
    assert all(b < a for a, b in pairwise(rate_error)), rate_error
    assert rate_error[-1] < 1e-6, rate_error


def test_free_period_finds_the_passive_period(biped: Biped, cycle: PassiveCycle) -> None:
    sol = solve(biped, period=0.6, period_bounds=(0.4, 1.2), segments=4, **_options(cycle))
    assert sol.info.success
    assert sol.problem.options.period == pytest.approx(cycle.period, rel=1e-6)
    assert sol.J < 1e-6


@pytest.mark.parametrize("control", ["feedforward", "passive"])
def test_the_optimal_compass_plan_walks_many_steps(
    biped: Biped, cycle: PassiveCycle, control: str
) -> None:
    """The J ~ 1e-10 plan, started as ``pinbiped.simulate`` starts it (both knees locked,
    no perturbation), walks 30 steps on the slope and stays on the passive cycle."""
    from pinbiped.control import Plan
    from pinbiped.simulate import controller, perturbed_start, walk, walker_for

    sol = solve(biped, period=cycle.period, segments=8, **_options(cycle))
    plan = Plan(sol.problem, sol.x)
    start = perturbed_start(plan, np.zeros(4))
    np.testing.assert_allclose(start, plan.initial_state(), atol=1e-12)
    steps = walk(walker_for(plan, controller(plan, control)), start, 30)
    assert len(steps) == 30 and all(s.fell is None for s in steps)
    after = steps[-1].after
    assert after is not None  # (θ+, θ'+), absolute, against the shooting fixed point
    assert np.abs(after - cycle.state).max() < 1e-6
