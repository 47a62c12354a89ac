"""The gait problem's derivatives against finite differences; its structure."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from pinbiped import Biped, GaitOptions, GaitProblem
from pinbiped.model import exchange_angles


def _fd(f, x: np.ndarray, h: float = 1e-6) -> np.ndarray:
    return np.array([(f(x + h * e) - f(x - h * e)) / (2 * h) for e in np.eye(len(x))]).T


@pytest.fixture(scope="module", params=["none", "stance", "both"])
def case(request: pytest.FixtureRequest, biped: Biped) -> tuple[GaitProblem, np.ndarray]:
    problem = GaitProblem(biped, GaitOptions(lock_knee=request.param, segments=2))
    rng = np.random.default_rng(4)
    return problem, problem.initial_guess() + 0.05 * rng.normal(size=problem.n_x)


def test_gradient(case) -> None:
    problem, x = case
    g = problem.gradient(x)
    np.testing.assert_allclose(g, _fd(problem.objective, x), atol=1e-7 * np.abs(g).max())


def test_gauss_newton_hessian_is_the_jacobian_product(case) -> None:
    problem, x = case
    h = problem.gauss_newton_hessian(x)
    assert np.allclose(h, h.T) and np.linalg.eigvalsh(h).min() > -1e-9 * np.abs(h).max()


def test_hessian_is_exact(case) -> None:
    """The torque objective's Hessian against differences of the exact gradient."""
    problem, x = case
    h = problem.hessian(x)
    ref = _fd(problem.gradient, x)
    np.testing.assert_allclose(h, ref, atol=1e-6 * np.abs(ref).max())
    # The second-order term is what the Gauss-Newton model leaves out: it is not small.
    assert np.abs(problem.gauss_newton_hessian(x) - ref).max() > 1e-4 * np.abs(ref).max()


def test_rnea_curvature_against_differences_of_rnea() -> None:
    """Σ c_i ∂²τ_i/∂s² against second differences of plain ``pin.rnea`` (no derivatives)."""
    import pinocchio as pin

    from pinbiped import shipped_urdf
    from pinbiped.problem import rnea_curvature

    biped = Biped.from_urdf(shipped_urdf("biped4_rod"))
    rng = np.random.default_rng(2)
    s, c = rng.normal(size=12), rng.normal(size=4)

    def f(z: np.ndarray) -> float:
        return float(c @ pin.rnea(biped.model, biped.data, z[:4], z[4:8], z[8:]))

    h, eye = 1e-4, np.eye(12)
    ref = np.array(
        [
            [
                (f(s + h * (a + b)) - f(s + h * (a - b)) - f(s - h * (a - b)) + f(s - h * (a + b)))
                / (4 * h * h)
                for b in eye
            ]
            for a in eye
        ]
    )
    got = rnea_curvature(biped, s[None, :4], s[None, 4:8], s[None, 8:], c[None])[0]
    np.testing.assert_allclose(got, ref, atol=1e-5 * np.abs(ref).max())


def test_constraint_jacobians(case) -> None:
    problem, x = case
    np.testing.assert_allclose(problem.equality_jacobian(x), _fd(problem.equality, x), atol=1e-7)
    np.testing.assert_allclose(problem.clearance_jacobian(x), _fd(problem.clearance, x), atol=1e-7)


def test_constraint_hessians(case) -> None:
    problem, x = case
    rng = np.random.default_rng(9)
    v = rng.normal(size=len(problem.equality(x)))
    h = problem.equality_hessian(x, v)
    ref = _fd(lambda y: problem.equality_jacobian(y).T @ v, x, 1e-5)
    np.testing.assert_allclose(h, ref, atol=1e-4 * (1 + np.abs(h).max()))
    w = rng.normal(size=len(problem.clearance(x)))
    h = problem.clearance_hessian(x, w)
    ref = _fd(lambda y: problem.clearance_jacobian(y).T @ w, x)
    np.testing.assert_allclose(h, ref, atol=1e-7 * (1 + np.abs(h).max()))


def test_ground_rows_and_their_derivatives(case) -> None:
    """The stance knee, the hip and the swing knee heights from the link geometry; their
    Jacobian and Hessian against differences, alone and inside the inequality rows."""
    base, x = case
    problem = GaitProblem(base.biped, replace(base.options, ground_rows=True))
    # the points after 1, 2, 3 links from the stance foot, summed link by link here
    g, o = problem._theta_map(problem.t_clear)
    r = problem.biped.link_vectors_at(g @ x + o)
    points = [r[:, 0], r[:, 0] + r[:, 1], r[:, 0] + r[:, 1] + r[:, 2]]
    own = np.concatenate([p @ problem.normal for p in points[: len(problem.ground_points)]])
    np.testing.assert_allclose(problem.ground(x), own, atol=1e-14)
    np.testing.assert_allclose(problem.ground_jacobian(x), _fd(problem.ground, x), atol=1e-7)
    rng = np.random.default_rng(11)
    w = rng.normal(size=len(own))
    h = problem.ground_hessian(x, w)
    ref = _fd(lambda y: problem.ground_jacobian(y).T @ w, x)
    np.testing.assert_allclose(h, ref, atol=1e-7 * (1 + np.abs(h).max()))
    g_all = problem.inequality(x)
    assert len(g_all) == problem.n_heights == len(base.inequality(x)) + len(own)
    np.testing.assert_array_equal(g_all[problem.n_heights - len(own) :], problem.ground(x))
    v = rng.normal(size=len(g_all))
    h = problem.inequality_hessian(x, v)
    ref = _fd(lambda y: problem.inequality_jacobian(y).T @ v, x)
    np.testing.assert_allclose(h, ref, atol=1e-7 * (1 + np.abs(h).max()))


def test_without_clearance_the_ground_rows_leave_the_swing_knee_out(biped: Biped) -> None:
    """With the toe clearance off (a compass gait's swing leg may pass through the ground),
    the rows hold the stance knee and the hip only."""
    problem = GaitProblem(biped, GaitOptions(lock_knee="both", clearance=False, ground_rows=True))
    x = problem.initial_guess()
    assert problem.ground_points == (1, 2)
    assert len(problem.inequality(x)) == problem.n_heights == 2 * len(problem.t_clear)
    name, height = problem.lowest_ground_point(x)
    assert name == "stance knee" and 0.0 < height < 0.9


def test_objective_is_the_integral_of_squared_torques(case) -> None:
    problem, x = case
    t = np.linspace(0, problem.options.period, 20001)
    u = problem.torques(t, x) * np.sqrt(problem.weights)
    dense = np.trapezoid((u**2).sum(axis=1), t)
    assert np.isclose(problem.objective(x), dense, rtol=1e-6)


def test_parameterisation_keeps_the_linear_conditions(case) -> None:
    problem, x = case
    knots = problem.knots(x)
    np.testing.assert_allclose(knots[0, 0], exchange_angles(knots[-1, 0]), atol=1e-12)
    lock = problem.options.lock_knee
    if lock in ("stance", "both"):
        np.testing.assert_allclose(knots[:, :, 1], knots[:, :, 0], atol=1e-12)
    if lock == "both":
        np.testing.assert_allclose(knots[:, :, 3], knots[:, :, 2], atol=1e-12)
    a, _ = problem.knee_flexion()
    assert a.shape[1] == problem.n_x and np.all(np.abs(a).max(axis=1) > 0)


@pytest.fixture(scope="module")
def human() -> Biped:
    """example-robot-data's human, trunk dropped: its shank and thigh differ in length."""
    from pinbiped.robots import robot_table
    from pinbiped.urdf import biped_urdf

    return Biped(biped_urdf(robot_table("human")), "human")


@pytest.mark.parametrize("height", [1.0, 0.9, 0.7])
def test_a_crouched_guess_stands_on_both_feet_at_the_hip_height_asked(
    human: Biped, height: float
) -> None:
    """With the stance foot at the origin, the swing foot is at the step behind it after
    the exchange (t = 0) and at the target at touchdown (t = T), the hip midway at ``height``
    times the straight-legged height over the ground, the knees flexed as the knee rows
    allow (link by link, x = L sin θ, y = L cos θ; the human's shank and thigh differ in
    length), on a slope."""
    problem = GaitProblem(human, GaitOptions(step_length=0.6, slope=0.1))
    lengths = np.array([link.length for link in problem.biped.links])
    x = problem.initial_guess(height)
    knots = problem.knots(x)
    half, leg = 0.3, lengths[0] + lengths[1]
    up = height * np.sqrt(leg**2 - half**2) * problem.normal
    for theta, side in ((knots[0, 0], -1.0), (knots[-1, 0], 1.0)):
        points = np.cumsum(lengths * np.array([np.sin(theta), np.cos(theta)]), axis=1)
        np.testing.assert_allclose(points[:, 1], side * problem.target / 2 + up, atol=1e-12)
        np.testing.assert_allclose(points[:, 3], side * problem.target, atol=1e-12)
        flexion = np.array([theta[1] - theta[0], theta[2] - theta[3]])
        if height == 1.0:
            np.testing.assert_allclose(flexion, 0.0, atol=1e-12)
        else:
            assert np.all(flexion < -0.1)
    a, b = problem.knee_flexion()
    assert np.all(a @ x <= b + 1e-12)


@pytest.mark.parametrize(("height", "lock"), [(0.0, "none"), (1.2, "none"), (0.9, "stance")])
def test_a_crouched_guess_refuses_a_height_out_of_range_or_a_locked_knee(
    biped: Biped, height: float, lock: str
) -> None:
    from pinbiped.errors import InputError

    problem = GaitProblem(biped, GaitOptions(lock_knee=lock))
    with pytest.raises(InputError, match="crouched guess"):
        problem.initial_guess(height)


def test_a_crouch_lower_than_the_legs_fold_is_folded_not_nan(human: Biped) -> None:
    """The human's shank and thigh differ by 0.078 m: with the hip nearer the foot than that,
    the law of cosines has no triangle, and the leg is folded (not NaN)."""
    problem = GaitProblem(human, GaitOptions(step_length=0.1))
    theta = problem.knots(problem.initial_guess(0.05))[-1, 0]
    assert np.all(np.isfinite(theta))
    np.testing.assert_allclose(theta[0] - theta[1], np.pi, atol=1e-12)  # the stance knee shut
