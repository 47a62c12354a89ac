"""The free period: derivatives in (x, ln T), and the optimum against fixed-period solves."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pinbiped import Biped, GaitOptions, GaitProblem, solve_problem
from pinbiped.errors import InputError
from pinbiped.free_period import FreePeriodProblem
from pinbiped.optimize import main
from pinbiped.paths import shipped_urdf
from pinbiped.solver import solve


@pytest.fixture(scope="module")
def free(rod_biped: Biped) -> FreePeriodProblem:
    return FreePeriodProblem(GaitProblem(rod_biped, GaitOptions(period_bounds=(0.4, 1.2))))


def _random_point(free: FreePeriodProblem, sigma: float) -> np.ndarray:
    y = free.initial_guess()
    y[:-1] += 0.02 * np.random.default_rng(1).normal(size=len(y) - 1)
    y[-1] = sigma
    return y


def test_objective_is_the_fixed_period_objective(free: FreePeriodProblem) -> None:
    y = _random_point(free, 0.3)
    fixed = free.at(0.6 * np.exp(0.3))
    assert free.objective(y) == pytest.approx(fixed.objective(y[:-1]), rel=1e-12)
    np.testing.assert_allclose(free.equality(y), free.base.equality(y[:-1]))


def test_gradient_against_central_differences(free: FreePeriodProblem) -> None:
    y = _random_point(free, -0.2)
    grad, step = free.gradient(y), 1e-6
    eye = np.eye(len(y))
    fd = [(free.objective(y + step * e) - free.objective(y - step * e)) / (2 * step) for e in eye]
    np.testing.assert_allclose(grad, fd, rtol=0, atol=1e-7 * np.abs(grad).max())
    # The Gauss-Newton Hessian's T-column: exact for J = Σ r², up to the residual term.
    assert free.gauss_newton_hessian(y)[-1, -1] > 0


def test_hessian_against_differences_of_the_gradient(free: FreePeriodProblem) -> None:
    y = _random_point(free, 0.25)
    step, eye = 1e-6, np.eye(len(y))
    ref = np.array(
        [(free.gradient(y + step * e) - free.gradient(y - step * e)) / (2 * step) for e in eye]
    ).T
    np.testing.assert_allclose(free.hessian(y), ref, rtol=0, atol=1e-6 * np.abs(ref).max())


def test_free_period_is_a_minimum_over_fixed_periods(rod_biped: Biped) -> None:
    # The uniform rods as a compass gait (knees locked, no clearance): an interior optimum.
    case = {"lock_knee": "both", "clearance": False}
    sol = solve(rod_biped, period=0.6, period_bounds=(0.3, 1.5), **case)
    assert sol.info.success
    best = sol.problem.options.period
    assert 0.3 + 1e-3 < best < 1.5 - 1e-3
    fixed = solve(rod_biped, period=best, **case)
    assert fixed.info.success
    assert abs(fixed.J - sol.J) <= 1e-6 * sol.J
    for neighbour in (best - 0.05, best + 0.05):
        assert solve(rod_biped, period=neighbour, **case).J > sol.J


def test_cli_free_period_at_its_bound(tmp_path: Path) -> None:
    # Table 1: J falls with T, so the optimum sits on the upper bound.
    argv = ["--period", "free", "--period-bounds", "0.4", "0.5", "--out", str(tmp_path)]
    assert main([*argv, "--quiet"]) == 0
    doc = json.loads((tmp_path / "gait.json").read_text())
    assert doc["problem"]["period"] == pytest.approx(0.5, abs=1e-6)
    assert doc["problem"]["period_bounds"] == [0.4, 0.5]
    assert doc["knots"]["t"][-1] == pytest.approx(doc["problem"]["period"])
    fixed = solve_problem(GaitProblem(Biped.from_urdf(shipped_urdf()), GaitOptions(period=0.5)))
    assert doc["J"] == pytest.approx(fixed.J, rel=1e-5)


def test_bounds_are_checked() -> None:
    with pytest.raises(InputError, match="period bounds"):
        GaitOptions(period=0.6, period_bounds=(0.7, 1.0))
    with pytest.raises(SystemExit) as exc:
        main(["--period", "free", "--period-bounds", "0.4", "-1"])
    assert exc.value.code == 2


def test_an_optimum_on_the_upper_bound_is_a_gait_within_the_bounds(biped: Biped) -> None:
    """T0 e^σ at the upper bound rounds above it (0.7000000000000001 for 0.5-0.7 s): the
    solution is the gait at the bound, not a refused GaitOptions after the solve."""
    sol = solve_problem(GaitProblem(biped, GaitOptions(period=0.6, period_bounds=(0.5, 0.7))))
    assert sol.info.success and sol.problem.options.period == 0.7


def test_the_budget_holds_the_fixed_period_start_and_the_fallback(biped: Biped) -> None:
    """--max-iterations is one budget: the fixed-period start's solve, the free solve and
    the solve from the initial guess together. With the stance knee locked from 1.2 s they
    take 84, 308 and 108 iterations: 450 leaves 58 to the fallback, 60 none to the free
    solve."""
    options = GaitOptions(period=1.2, lock_knee="stance", period_bounds=(0.3, 2.0))
    sol = solve_problem(GaitProblem(biped, options), maxiter=450)
    assert sol.info.success and sol.info.iterations == 450  # the free solve's optimum kept
    assert "and from the initial guess" in sol.info.message and "kept" not in sol.info.message
    short = solve_problem(GaitProblem(biped, options), maxiter=60)
    assert not short.info.success and short.info.iterations == 60
    assert "the iteration limit was reached in the solve of its start" in short.info.message


def test_with_physical_limits_a_free_period_starts_from_the_initial_guess(biped: Biped) -> None:
    """A torque limit of 0.8 N m binds hard at 0.6 s (1537 iterations from that start) and
    not at the free optimum (T = 1.2502 s): the free solve starts from the initial guess."""
    from pinbiped.limits import torque_limits

    options = GaitOptions(period_bounds=(0.3, 1.5), limits=torque_limits([0.8]))
    sol = solve_problem(GaitProblem(biped, options))
    assert sol.info.success and "started from the optimum" not in sol.info.message
    assert sol.problem.options.period == pytest.approx(1.2502, abs=1e-4)
    assert sol.info.iterations <= 150
