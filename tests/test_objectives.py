"""The work and cost-of-transport objectives: derivatives, and the trade against Eq. (7)."""

from __future__ import annotations

import numpy as np
import pytest

from pinbiped import Biped, GaitOptions, GaitProblem
from pinbiped.errors import InputError
from pinbiped.problem import GRAVITY
from pinbiped.solver import solve
from pinbiped.work_problem import WorkProblem


def _point(problem: GaitProblem) -> np.ndarray:
    x = problem.initial_guess()
    return x + 0.05 * np.random.default_rng(2).normal(size=len(x))


def test_work_is_the_integral_of_joint_power(biped: Biped) -> None:
    # |p| has kinks where a joint's power changes sign: Gauss-Legendre converges
    # slowly on it (30 points: ~4e-4 relative here), so compare with 200 points.
    problem = GaitProblem(biped, GaitOptions(objective="work", quadrature=200))
    x = _point(problem)
    # Independently: |u · q'| summed over joints on a fine uniform grid (trapezoid rule).
    t = np.linspace(0.0, problem.options.period, 4001)
    u = problem.torques(t, x)
    qd = problem.joint_trajectory(t, x, 1) * biped.axis_sign  # joint rates, paper sign
    power = np.abs(u * qd).sum(axis=1)
    expected = np.sum((power[1:] + power[:-1]) / 2 * np.diff(t))
    assert problem.mechanical_work(x) == pytest.approx(expected, rel=1e-5)
    cot = problem.cost_of_transport(x)
    assert cot == pytest.approx(expected / (biped.total_mass * GRAVITY * 0.35), rel=1e-5)


@pytest.mark.parametrize(
    ("objective", "options"),
    [("work", {}), ("cot", {"lock_knee": "stance", "weights": (1.0, 0.0, 1.0, 1.0)})],
)
def test_epigraph_derivatives_against_central_differences(
    biped: Biped, objective: str, options: dict
) -> None:
    """The work program's constraint Jacobian and Hessian (∇²p from RNEA curvature)."""
    problem = WorkProblem(GaitProblem(biped, GaitOptions(objective=objective, **options)))
    y = problem.initial_guess() + 0.01 * np.random.default_rng(0).normal(size=problem.n_x)
    step, eye = 1e-6, np.eye(problem.n_x)

    def fd(f):
        return np.array([(f(y + step * e) - f(y - step * e)) / (2 * step) for e in eye]).T

    jac = problem.inequality_jacobian(y)
    np.testing.assert_allclose(jac, fd(problem.inequality), atol=1e-8 * np.abs(jac).max())
    v = np.random.default_rng(1).normal(size=len(jac))
    hess = problem.inequality_hessian(y, v)
    ref = fd(lambda z: problem.inequality_jacobian(z).T @ v)
    np.testing.assert_allclose(hess, ref, atol=1e-6 * np.abs(ref).max())
    x = y[: problem.n_base]
    lifted = problem.lift(x)  # s above |p|: strictly feasible, W above the work
    assert np.all(problem.inequality(lifted)[problem._n_toe :] > 0)
    assert problem.objective(lifted) > problem.base.objective(x)


@pytest.mark.parametrize("objective", ["work", "cot"])
def test_work_objectives_converge_with_the_knees_free(biped: Biped, objective: str) -> None:
    """At the optimum s = |p|: the minimised W is the quadrature of the work itself."""
    sol = solve(biped, objective=objective)
    assert sol.info.success and sol.info.status == 3, sol.info.message
    # three solves: the torque optimum (31 iterations), the work from it (49, 47 for the
    # cost of transport) and from the initial guess (360, 354), whose is lower (by 1.1 %)
    counts = [int(c) for c in sol.info.message.rsplit(": ", 1)[1].split(", ")]
    assert len(counts) == 3 and sum(counts) == sol.info.iterations <= 500
    assert "from the initial guess (kept, the lower)" in sol.info.message
    torque = solve(biped)
    assert sol.problem.objective(sol.x) < sol.problem.objective(torque.x)


def test_minimum_work_trades_against_minimum_torque(rod_biped: Biped) -> None:
    case = {"lock_knee": "both", "clearance": False}  # a compass gait: quick to solve
    by_torque = solve(rod_biped, **case)
    by_work = solve(rod_biped, objective="work", **case)
    assert by_torque.info.success and by_work.info.success
    work = by_work.problem.mechanical_work
    assert work(by_work.x) < work(by_torque.x)  # less work ...
    assert by_work.J > by_torque.J  # ... for more of Eq. (7)
    assert np.abs(by_work.problem.equality(by_work.x)).max() < 1e-8


def test_free_period_takes_the_torque_objective_only() -> None:
    with pytest.raises(InputError, match="torque objective"):
        GaitOptions(objective="work", period_bounds=(0.3, 1.0))
    with pytest.raises(InputError, match="objective must be one of"):
        GaitOptions(objective="speed")
