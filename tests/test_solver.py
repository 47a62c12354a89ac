"""The solver's active-set polish: the same optimum as the interior-point run, a KKT point."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from pinbiped import Biped, GaitOptions, GaitProblem, active_set, solve_problem, solver
from pinbiped.active_set import Constraints, activity, check_active, guess_active


def _kkt_residual(problem: GaitProblem, x: np.ndarray) -> tuple[float, float, float]:
    """Independent KKT check: ∇J = Jh' λ + Jg_A' μ by least squares, on g's near-zero rows.

    Returns the residual relative to |∇J|, the most negative μ (g >= 0 needs
    μ >= 0) relative to max |μ|, and the most violated inactive row.
    """
    cons = Constraints(problem, x)
    g = cons.inequality(x)
    active = np.flatnonzero(g < 1e-9)
    a = np.vstack([cons.equality_jacobian(x), cons.inequality_jacobian(x)[active]])
    grad = problem.gradient(x)
    lam, *_ = np.linalg.lstsq(a.T, grad, rcond=None)
    mu = lam[cons.n_eq :]
    residual = float(np.linalg.norm(a.T @ lam - grad) / np.linalg.norm(grad))
    worst_sign = float(min(0.0, mu.min(initial=0.0)) / max(1e-300, np.abs(mu).max(initial=1.0)))
    return residual, worst_sign, float(-g.min())


def _problem(request: pytest.FixtureRequest, model: str, **options: object) -> GaitProblem:
    return GaitProblem(request.getfixturevalue(model), GaitOptions(**options))  # type: ignore[arg-type]


STANCE_08 = ("biped", {"period": 0.8, "lock_knee": "stance"})  # one row active
ROD_06 = ("rod_biped", {"period": 0.6})  # seven rows active
CASES = {
    "none active": ("biped", {"period": 0.5}),
    "one active": STANCE_08,
    "seven active": ROD_06,
    "period bound active": ("biped", {"period": 0.5, "period_bounds": (0.4, 0.5)}),
}


@pytest.mark.parametrize("case", CASES.values(), ids=CASES.keys())
def test_polish_is_the_interior_point_optimum_and_kkt(
    request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch, case: tuple[str, dict]
) -> None:
    problem = _problem(request, case[0], **case[1])
    x0 = problem.initial_guess()  # a free period's default start is a fixed-period optimum
    polished = solve_problem(problem, x0)
    assert polished.info.success and "active set" in polished.info.message
    residual, worst_sign, violated = _kkt_residual(polished.problem, polished.x)
    assert residual < 1e-6 and worst_sign > -1e-9 and violated <= 1e-8
    monkeypatch.setattr(solver, "POLISH_BARRIER", 0.0)  # one interior-point run to the end
    monkeypatch.setattr(solver, "RESTARTS", 0)  # not started again where it crawls
    monkeypatch.setattr(solver, "STALL_BARRIER", 0.0)  # nor polished where it stalls
    barrier = solve_problem(problem, x0)
    assert barrier.info.success and "barrier parameter" in barrier.info.message
    assert abs(polished.J - barrier.J) <= 1e-6 * barrier.J
    assert polished.J <= barrier.J * (1 + 1e-9)  # the barrier's bias is upward
    if case[0] == "biped":  # on the rods the corrections cost about what they save
        # never more; with no row active (T = 0.5 s) the barrier's last reductions are as
        # quick as the polish since the objective is scaled by its start value
        assert polished.info.iterations <= barrier.info.iterations


WRONG_GUESSES = {  # ACTIVE_RATIO, and whether the polish ends confirmed
    "none guessed, corrected": (STANCE_08, 0.0, True),
    "all guessed, too many": (STANCE_08, 1e12, False),  # more equalities than unknowns
    "all guessed on the rods": (ROD_06, 1e12, False),
    "none of seven guessed": (ROD_06, 0.0, None),  # 7 joins or fall back: either is right
}


@pytest.mark.parametrize(("case", "ratio", "polished"), WRONG_GUESSES.values(), ids=WRONG_GUESSES)
def test_a_wrong_active_set_guess_is_corrected_or_abandoned(
    request: pytest.FixtureRequest,
    monkeypatch: pytest.MonkeyPatch,
    case: tuple[str, dict],
    ratio: float,
    polished: bool | None,
) -> None:
    problem = _problem(request, case[0], **case[1])
    right = solve_problem(problem)
    monkeypatch.setattr(active_set, "ACTIVE_RATIO", ratio)
    # Abandoned, the polish leaves the interior-point run to its end, which on the rods at
    # 0.6 s ends 7.6e-5 above the polish's optimum where it was started again (RESTARTS) from
    # where it crawled: the right set's polish is what finds that optimum on that path.
    monkeypatch.setattr(solver, "RESTARTS", 0)
    wrong = solve_problem(problem)
    assert wrong.info.success and wrong.info.constraint_violation <= 1e-8
    assert abs(wrong.J - right.J) <= 1e-6 * right.J
    if polished is not None:
        assert ("active set" in wrong.info.message) == polished, wrong.info.message


def test_a_polish_out_of_iterations_on_the_right_set_is_continued(
    request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch
) -> None:
    problem = _problem(request, STANCE_08[0], **STANCE_08[1])
    right = solve_problem(problem)
    monkeypatch.setattr(solver, "POLISH_ITERATIONS", 2)  # the polish needs ~5
    short = solve_problem(problem)
    assert short.info.success and "active set" in short.info.message
    assert abs(short.J - right.J) <= 1e-9 * right.J


def test_a_polish_whose_corrections_cycle_ends(
    request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A set tried before from the same start is the same run again: the polish ends."""
    problem = _problem(request, STANCE_08[0], **STANCE_08[1])
    x = solve_problem(problem).x
    cons = Constraints(problem, x)
    ratio = np.full(cons.n_ineq, 1.0)
    sets = [np.array([], dtype=int), np.flatnonzero(cons.inequality(x) < 1e-9)]
    corrections = []

    def cycling(active: np.ndarray, *args: object) -> tuple[np.ndarray, bool]:
        corrections.append(active)
        return sets[len(corrections) % 2], False  # never confirmed: A, B, A, B, ...

    monkeypatch.setattr(solver, "check_active", cycling)
    run, iterations = solver._polished(problem, cons, x, ratio, 1000, 8, sets[0])
    assert run is None and iterations > 0
    assert len(corrections) == 2  # A, then B; A again is not run


def test_a_polish_far_costlier_than_the_interior_point_ends(
    request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The rods at 0.8 s, stance knee locked: the first polish's corrections reach sets that
    cost 14-35 times the interior point's J (this path's premise); ending there saves their
    runs, and the solve reaches the same optimum."""
    problem = _problem(request, "rod_biped", period=0.8, lock_knee="stance")
    cut = solve_problem(problem)
    monkeypatch.setattr(solver, "POLISH_BLOWUP", np.inf)
    whole = solve_problem(problem)
    assert cut.info.success and whole.info.success
    assert abs(cut.J - whole.J) <= 1e-10 * whole.J
    assert cut.info.iterations < whole.info.iterations


def test_a_run_that_stalls_near_the_hand_over_is_polished_there(
    request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The rods at 0.6 s: the interior-point run spends 15 iterations at a barrier
    parameter of 1.28e-8, short of the hand-over; polished there, the solve reaches the
    same optimum in fewer iterations than waiting for the next barrier parameter."""
    problem = _problem(request, ROD_06[0], **ROD_06[1])
    stalls: list[float] = []
    stalled = solver._BarrierStop._stalls

    def watched(self: solver._BarrierStop, r: Any, mu: float) -> bool:
        out = stalled(self, r, mu)
        if out:
            stalls.append(mu)
        return out

    monkeypatch.setattr(solver._BarrierStop, "_stalls", watched)
    early = solve_problem(problem)
    assert any(mu > solver.POLISH_BARRIER for mu in stalls)  # polished before the hand-over
    monkeypatch.setattr(solver, "STALL_BARRIER", 0.0)
    late = solve_problem(problem)
    assert early.info.success and late.info.success
    assert abs(early.J - late.J) <= 1e-10 * late.J
    assert early.info.iterations < late.info.iterations


def test_forget_drops_the_lagged_curvature(biped: Biped) -> None:
    """After forget() the constraint Hessian is the one a new problem computes."""
    problem = GaitProblem(biped, GaitOptions())
    x = solve_problem(problem).x
    v = np.ones(len(problem.equality(x)))
    problem.equality_hessian(x + 1e-5, v)  # leaves a lagged ∂²R/∂θ² from x + 1e-5
    near = x  # θ(T) within CURVATURE_LAG of that: the lagged one is used
    fresh = GaitProblem(biped, GaitOptions()).equality_hessian(near, v)
    assert not np.array_equal(problem.equality_hessian(near, v), fresh)
    problem.forget()
    np.testing.assert_array_equal(problem.equality_hessian(near, v), fresh)


def test_guess_active_takes_small_slack_against_multiplier() -> None:
    slack = np.array([1e-9, 1e-3, 0.5, 1e-7])
    ratio = activity(slack, np.array([-1.0, -1e-3, -2.0, 0.0]))
    np.testing.assert_allclose(ratio[:3], [1e-9, 1.0, 0.25])
    assert ratio[3] > 1e300  # no multiplier: not active
    np.testing.assert_array_equal(guess_active(ratio), [0])


def test_check_active_changes_one_row_as_the_interior_point_suggests() -> None:
    slack = np.array([0.0, -1e-6, 0.3, 0.0, -1e-4, 0.0])
    ratio = np.array([1e-6, 1e-2, 1.0, 1e-3, 5e-2, 1e-5])  # at the interior point
    active = np.array([0, 3, 5])
    multipliers = np.array([-1.0, 2.0, 3.0])  # rows 3 and 5 pull inward, 5 the harder
    joined, right = check_active(active, slack, multipliers, ratio, 1e-10, 1e-6)
    np.testing.assert_array_equal(joined, [0, 1, 3, 5])  # 1 looked more active than 4
    assert not right
    slack[[1, 4]] = 1e-3  # nothing violated: the wrong row that looked least active leaves
    left, right = check_active(active, slack, multipliers, ratio, 1e-10, 1e-6)
    np.testing.assert_array_equal(left, [0, 5])
    assert not right
    kept, right = check_active(active, slack, np.array([-1.0, -1e-7, 1e-7]), ratio, 1e-10, 1e-6)
    np.testing.assert_array_equal(kept, active)
    assert right


class _Toy:
    """Two variables, one equality x0² + x1² = 1, clearance x1 >= 0, rows on x."""

    n_x = 2

    def equality(self, x: np.ndarray) -> np.ndarray:
        return np.array([x @ x - 1.0])

    def equality_jacobian(self, x: np.ndarray) -> np.ndarray:
        return 2.0 * x[None, :]

    def equality_hessian(self, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        return 2.0 * v[0] * np.eye(2)

    def __init__(self, clearance: bool = True) -> None:
        self.rows = 1 if clearance else 0

    def inequality(self, x: np.ndarray) -> np.ndarray:
        return x[1:][: self.rows]

    def inequality_jacobian(self, x: np.ndarray) -> np.ndarray:
        return np.array([[0.0, 1.0]])[: self.rows]

    def inequality_hessian(self, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        return np.zeros((2, 2))

    def linear_constraints(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        # x0 - x1 <= 0.5 and -1 <= x0 + x1 (no upper), x0 = 0.2
        a = np.array([[1.0, -1.0], [1.0, 1.0], [1.0, 0.0]])
        return [(a, np.array([-np.inf, -1.0, 0.2]), np.array([0.5, np.inf, 0.2]))]


def test_constraints_state_each_bound_as_g_ge_0_and_equal_bounds_as_h() -> None:
    x = np.array([1.0, -0.25])
    cons = Constraints(_Toy(), x)
    assert (cons.n_eq, cons.n_ineq, cons.n_clearance) == (2, 3, 1)
    np.testing.assert_allclose(cons.equality(x), [x @ x - 1.0, 0.8])
    np.testing.assert_allclose(cons.inequality(x), [-0.25, 0.5 - 1.25, 0.75 + 1.0])
    np.testing.assert_allclose(cons.inequality_jacobian(x), [[0, 1], [-1, 1], [1, 1]])
    assert cons.violation(x) == pytest.approx(0.8)
    hess = cons.hessian(x, np.array([3.0, 7.0]), np.zeros(3))
    np.testing.assert_allclose(hess, 6.0 * np.eye(2))
    off = Constraints(_Toy(clearance=False), x)
    assert (off.n_ineq, off.n_clearance) == (2, 0)


def test_a_row_scale_solves_the_same_problem_on_another_path(rod_biped: Biped) -> None:
    """trust-constr sees k g >= 0: its path changes, the problem and its KKT points do not
    (the multipliers it reports are in g's units again, so the polish's active set holds)."""
    default = solve_problem(GaitProblem(rod_biped, GaitOptions(period=0.6)))
    problem = GaitProblem(rod_biped, GaitOptions(period=0.6, row_scale=3.0))
    scaled = solve_problem(problem)
    assert scaled.info.success and "on the active set (7 of" in scaled.info.message
    assert "inequality rows scaled by 3 for trust-constr" in scaled.info.message
    assert scaled.info.iterations != default.info.iterations  # another path ...
    assert np.isclose(scaled.J, default.J, rtol=1e-9)  # ... to the same optimum here
    residual, worst_sign, violation = _kkt_residual(problem, scaled.x)
    assert residual < 1e-6 and worst_sign > -1e-6 and violation < 1e-9


def test_another_row_scale_can_end_at_a_lower_kkt_point(tmp_path) -> None:
    """Bolt downhill at 10 degrees (benchmarks/bench_restarts.py --row-scales): --restarts 1,
    the default with the rows scaled by 3, ends lower than the default, at a KKT point of the
    problem as posed, where the default's solve started from it stays."""
    from pinbiped.robots import robot_table
    from pinbiped.solver import solve_best
    from pinbiped.urdf import biped_urdf

    urdf = tmp_path / "bolt.urdf"
    urdf.write_text(biped_urdf(robot_table("bolt", "drop")))
    options = GaitOptions(period=0.4, step_length=0.156, slope=np.radians(10.0))
    problem = GaitProblem(Biped.from_urdf(urdf), options)
    best, starts = solve_best(problem, str(urdf), 1)
    (_, default, default_ok), (label, lower, ok) = starts
    assert default_ok and ok and label == "row scale 3"
    assert best.J == lower < 0.5 * default and best.problem.options.row_scale == 3.0
    again = solve_problem(problem, best.x)
    assert again.info.success and np.isclose(again.J, lower, rtol=1e-9)
    assert again.info.iterations < 20 and "scaled" not in again.info.message


def test_the_stop_tests_see_g_s_violation_bounded_whatever_the_row_scale(biped: Biped) -> None:
    """trust-constr reports the violation of k g: read over min(k, 1), a row scale below 1
    cannot loosen STOP_VIOLATION in g's units; the multipliers come back in g's units."""
    from scipy.optimize import OptimizeResult

    for k in (0.25, 1.0, 4.0):
        problem = GaitProblem(biped, GaitOptions(row_scale=k))
        x0 = problem.initial_guess()
        cons = Constraints(problem, x0)
        scaled = solver._Scaled(problem, cons, x0, 1e-8)
        v = np.ones(cons.n_eq + cons.n_ineq)
        out = scaled.unscaled(
            OptimizeResult(fun=1.0, optimality=0.0, constr_violation=1e-10, v=[v])
        )
        assert out.constr_violation == 1e-10 / min(k, 1.0)
        np.testing.assert_allclose(out.v[0][cons.n_eq :] * scaled.scale, k)
        np.testing.assert_allclose(out.v[0][: cons.n_eq] * scaled.scale, 1.0)


def test_negative_restarts_are_refused(biped: Biped) -> None:
    from pinbiped import shipped_urdf
    from pinbiped.errors import InputError

    with pytest.raises(InputError, match="restarts must be >= 0"):
        solver.solve_best(GaitProblem(biped, GaitOptions()), str(shipped_urdf()), -1)
