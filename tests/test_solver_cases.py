"""The solver off the benchmark: iteration bounds and J on the cases that used to crawl,
KKT-only convergence, and the same run in fresh processes."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from dataclasses import replace
from functools import partial

import numpy as np
import pytest

from pinbiped import Biped, GaitOptions, GaitProblem, solve_problem, solver
from pinbiped.solver import CROUCH_BUDGET, CROUCH_HEIGHTS

# (model fixture, options, J, iteration bound): before the exact objective Hessian these
# took 1013 (weights) and 1374-1628 (rods at 0.65 s) iterations. A count is the path's, and
# BLAS's rounding changes the path (pinbiped._startup pins OpenBLAS's Haswell kernels).
# Before runs were started again where they crawl (solver.RESTARTS) the rods at 0.65 s took
# 209 and at a 0.7 L step 508 (99 interior-point iterations to the hand-over, 223 in 8
# polishes on wrong sets, the run on, then a second run whitened anew); now 84 and 104.
CASES = {
    "weights 1 1 1 0": ("biped", {"weights": (1.0, 1.0, 1.0, 0.0)}, 0.3706652572, 150),
    "weights 1 2 1 0.5": ("biped", {"weights": (1.0, 2.0, 1.0, 0.5)}, 0.5924164949, 150),
    "rods at 0.65 s": ("rod_biped", {"period": 0.65}, 0.08911394151, 150),
    "rods at 1.0 s": ("rod_biped", {"period": 1.0}, 0.1752836761, 150),
    "rods at a 0.7 L step": ("rod_biped", {"step_length": 0.63}, 2.343898353, 150),
    # 1125 iterations to J = 389.95 before; 331.9344 is the best known (IPOPT's too).
    "human": ("human_biped", {"period": 0.55, "step_length": 0.6}, 331.9344096, 150),
}


def test_a_run_that_crawls_is_started_again(
    rod_biped: Biped, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The rods at a 0.7 L step: 104 iterations with runs started again where they crawl,
    387 to the same optimum without (solver.RESTARTS = 0)."""
    problem = GaitProblem(rod_biped, GaitOptions(step_length=0.63))
    again = solve_problem(problem)
    monkeypatch.setattr(solver, "RESTARTS", 0)
    once = solve_problem(problem)
    assert again.info.success and once.info.success
    assert abs(again.J - once.J) <= 1e-9 * once.J
    assert again.info.iterations <= 150 < once.info.iterations


@pytest.fixture(scope="module")
def hip5_biped() -> Biped:
    from pinbiped.urdf import PRESETS, biped_urdf

    return Biped(biped_urdf(replace(PRESETS["table1"], name="hip5", hip_mass=5.0)), "hip5")


@pytest.fixture(scope="module")
def human_biped() -> Biped:
    from pinbiped.robots import robot_table
    from pinbiped.urdf import biped_urdf

    return Biped(biped_urdf(robot_table("human")), "human")


@pytest.mark.parametrize("case", CASES.values(), ids=CASES.keys())
def test_cases_that_crawled_converge_in_few_iterations(
    request: pytest.FixtureRequest, case: tuple
) -> None:
    """One solve from the initial guess (a zero weight's default solve is from raised
    weights and crouched guesses too: Table 1's weights 1 1 1 0 end at the same J)."""
    model, options, expected, bound = case
    problem = GaitProblem(request.getfixturevalue(model), GaitOptions(**options))
    sol = solve_problem(problem, problem.initial_guess())
    assert sol.info.success and sol.info.status == 3, sol.info.message
    assert abs(sol.J - expected) <= 1e-9 * expected
    assert sol.info.iterations <= bound
    if problem.options.free_joints.any():
        # The guess's solve, the raised weights' and the solve from its end, the two
        # crouched guesses' (CROUCH_HEIGHTS), the guess's with the rows scaled by OTHER_PATH
        # and the solve from its end, and the two crouches' so: 70, 22, 80, 159, 99, 78, ...
        # on Table 1's 1 1 1 0.
        default = solve_problem(problem)
        assert "from near the optimum of the weights 1 1 1 1" in default.info.message
        assert abs(default.J - expected) <= 1e-9 * expected
        counts = [int(c) for c in default.info.message.rsplit(": ", 1)[1].split(", ")]
        assert len(counts) == 9 and sum(counts) == default.info.iterations
        assert sum(counts[:3]) <= 2 * bound and max(counts[3:]) <= 2 * bound


def test_a_free_period_reaches_the_lowest_known_optimum(biped: Biped) -> None:
    """Started from the fixed-period optimum at 0.6 s, Table 1's free period in 0.3-1.2 s ends
    on the family of the fixed-period optimum at its upper bound (J = 0.0302431), not on the
    one at J = 0.0519753 that the initial guess's free solve reached at the same bound with
    the BLAS kernels of an Intel Xeon (with those pinbiped pins it reaches 0.0302431 too)."""
    free = solve_problem(GaitProblem(biped, GaitOptions(period_bounds=(0.3, 1.2))))
    at_bound = solve_problem(GaitProblem(biped, GaitOptions(period=1.2)))
    assert free.info.success and free.problem.options.period == pytest.approx(1.2, abs=1e-9)
    assert abs(free.J - at_bound.J) <= 1e-9 * at_bound.J
    assert "the fixed period T = 0.6 s" in free.info.message
    assert free.info.iterations <= 200  # the fixed solve's 31 included


def test_a_free_period_that_ends_above_its_start_is_solved_from_the_guess(biped: Biped) -> None:
    """With the stance knee locked, the free solve from the fixed optimum at 1.2 s (J = 0.0632)
    ends at J = 0.174: then the initial guess is solved too, and its lower optimum kept."""
    options = GaitOptions(period=1.2, lock_knee="stance")
    fixed = solve_problem(GaitProblem(biped, options))
    free = solve_problem(GaitProblem(biped, replace(options, period_bounds=(0.3, 2.0))))
    guess = GaitProblem(biped, replace(options, period_bounds=(0.3, 2.0)))
    from_guess = solve_problem(guess, guess.initial_guess())
    assert free.info.success and free.J < fixed.J
    assert "and from the initial guess (kept, the lower)" in free.info.message
    assert abs(free.J - from_guess.J) <= 1e-9 * from_guess.J
    assert free.info.iterations > fixed.info.iterations + from_guess.info.iterations


def test_a_stalled_run_is_not_converged(monkeypatch: pytest.MonkeyPatch, biped: Biped) -> None:
    """trust-constr's own xtol stop (status 2) is never reported as converged."""
    problem = GaitProblem(biped, GaitOptions(weights=(1.0, 2.0, 1.0, 0.5)))
    monkeypatch.setattr(solver, "OPTIMALITY_TOL", 0.0)  # no run reaches the KKT test
    monkeypatch.setattr(solver, "POLISH_ROUNDING", 0.0)
    sol = solve_problem(problem, maxiter=400)
    assert sol.info.status != 3 and not sol.info.success, sol.info.message


@pytest.mark.parametrize("status", [1, 2, 4])
def test_trust_constr_s_own_stops_are_judged_by_the_kkt_test(status: int) -> None:
    """SciPy reports an xtol or gtol stop as status 4 when the constraint violation exceeds
    gtol, which is 0 here: every such stop short of exact feasibility. It is accepted
    exactly when the point passes the KKT test, as status 1 and 2 are."""
    from scipy.optimize import OptimizeResult

    def stop(optimality: float, violation: float) -> OptimizeResult:
        return OptimizeResult(
            status=status, fun=1.0, optimality=optimality, constr_violation=violation,
            barrier_parameter=1e-12,
        )  # fmt: skip

    assert solver._accepted(stop(1e-9, 1e-14))
    assert not solver._accepted(stop(1e-5, 1e-14))
    assert not solver._accepted(stop(1e-9, 1e-6))
    assert not solver._accepted(OptimizeResult(**{**stop(1e-9, 1e-14), "status": 0}))


_HARD = """
import json
from pinbiped import Biped, GaitOptions, GaitProblem, shipped_urdf, solve_problem
rods = Biped.from_urdf(shipped_urdf("biped4_rod"))
sol = solve_problem(GaitProblem(rods, GaitOptions(period=0.65)))
print(json.dumps([sol.info.iterations, sol.J.hex(), sol.x.tolist()]))
"""


def test_the_same_solve_in_two_fresh_processes_is_the_same() -> None:
    """The impact QP's rounding used to vary between processes, and with it the path."""
    runs = [
        json.loads(
            subprocess.run(
                [sys.executable, "-c", _HARD], capture_output=True, text=True, check=True
            ).stdout
        )
        for _ in range(2)
    ]
    assert runs[0][0] == runs[1][0]
    assert float.fromhex(runs[0][1]) == pytest.approx(float.fromhex(runs[1][1]), rel=1e-10)
    np.testing.assert_allclose(runs[0][2], runs[1][2], rtol=0, atol=1e-10)


def test_a_solution_as_the_start_stays_put(biped: Biped) -> None:
    """A feasible start is polished on its own active set before any interior point: from a
    KKT point the solver returns it in a few iterations instead of wandering off."""
    problem = GaitProblem(biped, GaitOptions(period=0.8, lock_knee="stance"))  # one row active
    first = solve_problem(problem)
    again = solve_problem(problem, first.x)
    assert again.info.success and again.info.iterations <= 3, again.info.message
    assert abs(again.J - first.J) <= 1e-12 * first.J
    np.testing.assert_allclose(again.x, first.x, rtol=0, atol=1e-8)


def test_a_knee_turned_a_full_circle_is_no_gait(biped: Biped) -> None:
    """Knee flexion is in [-2π, 0]: the benchmark's optimum with both thighs turned back a
    full circle meets the linear flexion rows and every other constraint at the same J,
    with its knees past straight at -2π; the solve from it says so and is not converged."""
    problem = GaitProblem(biped, GaitOptions())
    first = solve_problem(problem)
    knots = problem.knots(first.x)
    knots[:, 0, 1:3] -= 2 * np.pi  # θ2, θ3: the stance and the swing thigh
    wound = problem.x_from_knots(knots)
    assert problem.objective(wound) == pytest.approx(first.J, rel=1e-12)
    assert problem.least_flexion(wound) < -2 * np.pi < problem.least_flexion(first.x)
    again = solve_problem(problem, wound)
    assert abs(again.J - first.J) <= 1e-9 * first.J
    assert not again.info.success and "flexed past a full turn" in again.info.message
    assert again.info.constraint_violation <= solver.CONSTRAINT_TOL  # the rows hold
    assert first.info.success


def test_a_polish_that_stalls_twice_on_the_right_set_is_not_repeated(
    monkeypatch: pytest.MonkeyPatch, biped: Biped
) -> None:
    """Each polish from where the last stopped on trust-constr's own test, no lower, would
    repeat it: two such runs end the polishing (the lumped human ran 8)."""
    problem = GaitProblem(biped, GaitOptions())
    sol = solve_problem(problem)
    cons = solver.Constraints(problem, sol.x)
    slack = np.maximum(cons.inequality(sol.x), 0.0)
    holds = np.flatnonzero(slack < 1e-6)
    real, runs = solver._trust_constr, []

    def stalls(*args: object, **kwargs: object) -> object:
        res = real(*args, **kwargs)  # type: ignore[arg-type]
        res.status = 2  # as if trust-constr's xtol test had stopped it, short of the KKT test
        runs.append(res.fun)
        # moved a hair off where it ended, so that each run starts somewhere new: the same
        # start and set again would end the polish by _polished's cycle test instead
        res.x = res.x + 1e-12 * len(runs)
        return res

    monkeypatch.setattr(solver, "_trust_constr", stalls)
    monkeypatch.setattr(solver, "_accepted", lambda res: False)
    polish, _ = solver._polished(problem, cons, sol.x, slack, 400, 8, holds)
    assert polish is None
    assert len(runs) == 2


def test_a_biped_with_extra_masses_is_solved_by_continuation_in_them() -> None:
    """The lumped human at a 0.7 m step: from the initial guess alone J = 2091.70; the
    default solve, by continuation in the hip mass (0.25, 0.5, 0.75, 0.9 of it), ends at the
    lowest J a multi-start finds (1914.187359, benchmarks/bench_starts.py), never above the
    guess's."""
    from pinbiped.robots import robot_table
    from pinbiped.urdf import biped_urdf

    biped = Biped(biped_urdf(robot_table("human", "lump")), "human_lump")
    problem = GaitProblem(biped, GaitOptions(period=0.6, step_length=0.7))
    default = solve_problem(problem)
    guess = solve_problem(problem, problem.initial_guess())
    assert default.info.success and guess.info.success
    assert abs(default.J - 1914.187359) <= 1e-9 * 1914.187359
    assert guess.J > 1.08 * default.J
    message = default.info.message
    assert "solved from the initial guess" in message
    steps = "times 0.25 then 0.5 then 0.75 then 0.9"
    assert f"near the optimum of the model with its extra masses {steps}" in message
    assert "from the optimum of the initial guess with the rows scaled by 10" in message
    counts = [int(c) for c in message.rsplit(": ", 1)[1].split(", ")]
    assert len(counts) == 5 and counts[0] == guess.info.iterations  # the guess's solve, counted
    assert sum(counts) == default.info.iterations


def test_a_biped_with_extra_masses_is_solved_on_another_path_too(hip5_biped: Biped) -> None:
    """The 5 kg hip mass at a 0.7 L step: from the initial guess and by continuation in the
    mass J = 25.5474 (2 rows active); from the guess with the inequality rows scaled by 10
    (``OTHER_PATH``: the same problem, another interior-point path) 25.1124 (6 active), the
    lowest --restarts 4 finds, which the default keeps: a KKT point of the problem as posed,
    polished there without the scaling, where a solve from it stays."""
    problem = GaitProblem(hip5_biped, GaitOptions(step_length=0.63))
    default = solve_problem(problem)
    guess = solve_problem(problem, problem.initial_guess())
    assert default.info.success and guess.info.success
    assert abs(default.J - 25.1124315) <= 1e-8 * default.J and guess.J > 1.015 * default.J
    message = default.info.message
    assert "with its extra masses times 0.25 then 0.5 then 0.75 then 0.9 (J = 25.5474)" in message
    lowest = "from the optimum of the initial guess with the rows scaled by 10 (J = 25.1124, kept"
    assert lowest in message and "on the active set (6 of" in message
    assert "scaled by 10 for trust-constr" not in message  # the polish was unscaled
    assert default.problem.options.row_scale == 1.0
    again = solve_problem(problem, default.x)
    assert again.info.success and np.isclose(again.J, default.J, rtol=1e-9)
    assert again.info.iterations < 20


def test_a_free_torque_is_solved_from_raised_weights_too(rod_biped: Biped) -> None:
    """The rods with a free stance ankle torque (weights 0 1 1 1): from the initial guess
    alone J = 0.0636; from near the optimum with that weight raised to 1 the default
    solve ends at 0.016360, the lowest --restarts 4 finds (benchmarks/bench_starts.py)."""
    problem = GaitProblem(rod_biped, GaitOptions(weights=(0.0, 1.0, 1.0, 1.0)))
    default = solve_problem(problem)
    guess = solve_problem(problem, problem.initial_guess())
    assert default.info.success and guess.info.success
    assert abs(default.J - 0.01635995822) <= 1e-8 and guess.J > 3.0 * default.J
    assert "from near the optimum of the weights 1 1 1 1" in default.info.message
    counts = [int(c) for c in default.info.message.rsplit(": ", 1)[1].split(", ")]
    assert len(counts) == 9 and sum(counts) == default.info.iterations  # 4 crouched guesses


def test_a_free_ankle_torque_is_solved_from_crouched_guesses_too() -> None:
    """The lumped Bolt with a free stance ankle torque: from the initial guess, continued
    in its trunk mass and from raised weights J = 2.796e-4; from the guess crouched to 0.9
    of its hip height with the ground rows 1.819e-4, and (none active there) from the same
    crouch without them 1.633e-4 (the stance shank leant ~59° forward on bent knees, 9 cm
    above the ground), the lowest that benchmarks/bench_starts.py knows, which the default
    keeps. The 0.7 crouch, with the rows alone (``ROWLESS_CROUCH``), ends at 1.819e-4."""
    from pinbiped.robots import robot_table
    from pinbiped.urdf import biped_urdf

    biped = Biped(biped_urdf(robot_table("bolt", "lump")), "bolt_lump")
    problem = GaitProblem(biped, GaitOptions(period=0.4, step_length=0.156, weights=(0, 1, 1, 1)))
    default = solve_problem(problem)
    assert default.info.success and abs(default.J - 1.632712545e-4) <= 1e-8 * default.J
    message = default.info.message
    crouched = "from the initial guess crouched to 0.9 of its hip height (J = 0.000163271, kept"
    assert crouched in message
    assert "crouched to 0.7 of its hip height (J = 0.000181922)" in message
    rowless = "without the ground rows too: J = 0.000163271 (with them 0.000181922)"
    assert rowless in message and "(counted, kept: the lower)" in message
    counts = [int(c) for c in message.rsplit(": ", 1)[1].split(", ")]
    assert len(counts) == 11 and sum(counts) == default.info.iterations
    assert problem.knots(default.x)[0, 0, 0] > 0.9  # the stance shank leant forward [rad]
    assert not default.problem.options.ground_rows
    assert default.problem.lowest_ground_point(default.x)[1] > 0.05  # [m]
    assert counts[5] <= 2 * CROUCH_BUDGET and counts[6] <= CROUCH_BUDGET  # both forms at 0.9


def test_a_crouched_optimum_on_the_ground_keeps_the_ground_rows() -> None:
    """The lumped human with a free stance ankle torque: from the guess crouched to 0.9 of
    its hip height J = 53.157, 4.8 times below the other starts' 256.15; from the 0.7 crouch
    with the rows scaled by 10 (``OTHER_PATH``) J = 19.931, the lowest known
    (benchmarks/bench_starts.py), held on the ground by a ground row: a KKT point of the
    problem as posed, where a solve from it stays."""
    from pinbiped.robots import robot_table
    from pinbiped.urdf import biped_urdf

    biped = Biped(biped_urdf(robot_table("human", "lump")), "human_lump")
    options = GaitOptions(period=0.6, step_length=0.6, weights=(0.0, 1.0, 1.0, 1.0))
    default = solve_problem(GaitProblem(biped, options))
    assert default.info.success and abs(default.J - 19.93078097) <= 1e-8 * default.J
    message = default.info.message
    assert "from the initial guess crouched to 0.9 of its hip height (J = 53.1572)" in message
    lowest = "crouched to 0.7 of its hip height with the rows scaled by 10 (J = 19.9308, kept"
    assert lowest in message
    assert default.problem.options.ground_rows and default.problem.options.row_scale == 1.0
    again = solve_problem(default.problem, default.x)
    assert again.info.success and np.isclose(again.J, default.J, rtol=1e-9)
    assert again.info.iterations < 20
    assert abs(default.problem.lowest_ground_point(default.x)[1]) <= solver.CONSTRAINT_TOL
    assert "without the ground rows too" not in message  # a row active: not solved so


def test_a_crouch_without_the_ground_rows_is_kept_only_above_the_ground(biped: Biped) -> None:
    """Table 1 with a free stance ankle torque, from the guess crouched to 0.9 of its hip
    height: with the ground rows J = 0.1423, none active; without them, from the same
    crouch, 0.4134 with the swing knee 9 cm below the ground. The grounded solve is kept,
    both counted."""
    problem = GaitProblem(biped, GaitOptions(weights=(0.0, 1.0, 1.0, 1.0)))
    crouch = partial(solver._crouched, height=solver.ROWLESS_CROUCH)
    grounded = solver._other_start(problem, crouch, 3000, solver.WARM_VIOLATION, 0)
    other = solver._other_start(problem, crouch, 3000, solver.WARM_VIOLATION, 0, True)
    assert grounded is not None and other is not None
    assert grounded.first is not None and other.first is not None
    one, both = grounded.first.info, other.first.info
    assert one.success and both.success and np.array_equal(grounded.first.x, other.first.x)
    ended = r"rows too: J = 0\.413\d*, below the ground \(with them 0\.142\d*\), in (\d+) "
    found = re.search(ended + r"iterations \(counted\)", both.message)
    assert found and both.iterations == one.iterations + int(found[1]) > one.iterations


def test_a_crouched_guess_is_cut_at_its_budget(
    biped: Biped, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Table 1 with two free torques (weights 0 1 1 0): the solves from the crouched guesses
    take 167 and 164 iterations (one to the raised weights' optimum J = 2.4193e-4, one
    above it). With CROUCH_BUDGET at 100 each is cut there, not converged, and the default
    keeps the raised weights' optimum."""
    monkeypatch.setattr(solver, "CROUCH_BUDGET", 100)
    problem = GaitProblem(biped, GaitOptions(weights=(0.0, 1.0, 1.0, 0.0)))
    default = solve_problem(problem)
    assert default.info.success and abs(default.J - 2.419342647e-4) <= 1e-8 * default.J
    message = default.info.message
    assert "from near the optimum of the weights 1 1 1 1 (J = 0.000241934, kept" in message
    for height in CROUCH_HEIGHTS:
        crouch = f"crouched to {height:g} of its hip height \\(J = [^,]*, not converged in its"
        assert re.search(crouch, message)
    assert "not converged in its 100 iterations" in message
    counts = [int(c) for c in message.rsplit(": ", 1)[1].split(", ")]
    assert counts[3:5] == [100, 100] and counts[7:] == [100, 100]  # the crouches, both paths
    assert sum(counts) == default.info.iterations


def test_no_gait_crouches_through_the_ground(hip5_biped: Biped) -> None:
    """A 5 kg hip mass with a free ankle torque: continued in the mass, the solve without
    the ground rows ends at J = 0.0041 with the stance knee 0.41 m below the ground all
    step long. That solve is repeated with the rows, and the default returns a gait above
    the ground, converged, at the lowest J --restarts 4 finds (0.118575), every solve's
    iterations counted."""
    problem = GaitProblem(hip5_biped, GaitOptions(weights=(0.0, 1.0, 1.0, 1.0)))
    sol = solve_problem(problem)
    assert sol.info.success and sol.problem.options.ground_rows
    name, height = sol.problem.lowest_ground_point(sol.x)
    assert height > 0.1, (name, height)
    assert abs(sol.J - 0.118575) < 1e-6
    message = sol.info.message
    assert "ended with the stance knee 0.414 m below the ground" in message
    counts = [int(c) for c in message.rsplit(": ", 1)[1].split(", ")]
    assert sum(counts) == sol.info.iterations
    relaxed = GaitProblem(hip5_biped, problem.options)  # no rows: the same x is a KKT point
    assert np.all(relaxed.inequality(sol.x) > -1e-10)
    assert np.all(sol.problem.inequality(sol.x) > -1e-10)


def test_a_gait_below_the_ground_with_no_budget_left_is_not_converged(
    monkeypatch: pytest.MonkeyPatch, biped: Biped
) -> None:
    """A solve without the ground rows that converges in its last iteration to a gait below
    the ground (as if: the benchmark's 31 iterations, ``above_ground`` False) has solved
    nothing: neither success nor trust-constr's status 3, and the message says why."""
    problem = GaitProblem(biped, GaitOptions())
    budget = solve_problem(problem, problem.initial_guess()).info.iterations
    monkeypatch.setattr(solver, "above_ground", lambda problem, x: False)
    sol = solver._solve_from(problem, None, budget, solver.WARM_VIOLATION)
    assert not sol.info.success and sol.info.status != 3
    assert "no budget was left to solve with them" in sol.info.message


def test_a_finer_solve_keeps_the_ground_rows_its_start_needed(hip5_biped: Biped) -> None:
    """Two subsections start from the one-subsection optimum, which needed the ground rows:
    the finer solve has them from the start (without them it took 1562 iterations to crouch
    0.41 m through the ground before its solve with them, 2764 in all)."""
    options = GaitOptions(weights=(0.0, 1.0, 1.0, 1.0), segments=2)
    sol = solve_problem(GaitProblem(hip5_biped, options))
    assert sol.info.success and sol.problem.options.ground_rows
    assert "started from the optimum of one subsection, with the ground rows" in sol.info.message
    assert "solved with the ground rows, as" not in sol.info.message  # no solve without them
    # 1314 here: 1135 of them the one-subsection solve's from its five starts (the guess,
    # the continuation in the mass, the raised weights and two crouched guesses, the one
    # at 0.9 with and without the rows)
    assert sol.info.iterations <= 1700 and abs(sol.J - 0.002698555) < 1e-8
    assert sol.problem.lowest_ground_point(sol.x)[1] > 0.2


def test_four_subsections_start_from_two() -> None:
    """The lumped human on 4 subsections starts from its optimum on 2 (which starts from
    1): from one subsection it ended at J = 1078.16, above the 2 subsections' 1037.63;
    from 2 it ends at 1013.77, the lowest that 4 random restarts find
    (benchmarks/bench_starts.py). The 2 subsections' solve is counted."""
    from pinbiped.robots import robot_table
    from pinbiped.urdf import biped_urdf

    biped = Biped(biped_urdf(robot_table("human", "lump")), "human_lump")
    options = GaitOptions(period=0.6, step_length=0.6, segments=2)
    two = solve_problem(GaitProblem(biped, options))
    four = solve_problem(GaitProblem(biped, replace(options, segments=4)))
    assert two.info.success and four.info.success
    assert "started from the optimum of one subsection" in two.info.message
    assert "started from the optimum of 2 subsections" in four.info.message
    assert abs(two.J - 1037.634561) < 1e-5 and abs(four.J - 1013.772130) < 1e-5
    counts = [int(c) for c in four.info.message.rsplit(": ", 1)[1].split(", ")]
    assert counts[0] == two.info.iterations and sum(counts) == four.info.iterations


def test_a_locked_knee_is_no_free_torque(biped: Biped) -> None:
    """A locked knee's weight leaves J (its torque is the lock's reaction), so it is not
    raised: the solve is from the initial guess alone."""
    problem = GaitProblem(biped, GaitOptions(lock_knee="stance", weights=(1.0, 0.0, 1.0, 1.0)))
    assert not problem.options.free_joints.any()
    sol = solve_problem(problem)
    assert sol.info.success and "solved from the initial guess (J" not in sol.info.message


def test_a_lighter_model_of_the_continuation_is_solved_only_near_its_optimum(
    hip5_biped: Biped,
) -> None:
    """Each lighter model is a start: its interior point stops once the barrier parameter
    is below CONTINUATION_BARRIER, unpolished, in fewer iterations than its solve from the
    same start, near that solve's optimum, and is not reported as converged."""
    problem = GaitProblem(hip5_biped.with_extra_masses(0.5), GaitOptions())
    near = solver._approached(problem, problem.initial_guess(), solver.MAX_ITERATIONS)
    full = solve_problem(problem, problem.initial_guess())
    assert not near.info.success and "fell below 1e-07" in near.info.message
    assert near.info.iterations < full.info.iterations
    assert full.info.success and abs(near.J - full.J) < 1e-2 * full.J
    assert near.info.constraint_violation < 1e-4


def test_a_small_budget_ends_where_the_guess_alone_would(hip5_biped: Biped) -> None:
    """The solve from the initial guess comes first: a budget the continuation does not fit
    in still returns the guess's optimum, converged, not a lighter model's point."""
    problem = GaitProblem(hip5_biped, GaitOptions())
    guess = solve_problem(problem, problem.initial_guess())
    small = solve_problem(problem, maxiter=guess.info.iterations + 10)
    assert small.info.success and small.info.iterations == guess.info.iterations + 10
    assert small.J == guess.J and "the budget ran out in the solve of" in small.info.message
    assert small.info.constraint_violation <= solver.CONSTRAINT_TOL


@pytest.mark.parametrize("spare", [None, 150, 200])
def test_starts_on_forked_workers_give_the_solve_in_turn(
    hip5_biped: Biped, monkeypatch: pytest.MonkeyPatch, spare: int | None
) -> None:
    """The other starts solved at once on two forked workers, each with the whole budget,
    give the same x, J, count and message as solved in turn; with a budget beyond the
    guess's that the continuation's lighter models take whole (150 of their 152), or that
    its 188 iterations come within ``POLISH_ITERATIONS`` of (200), it is solved again in
    turn."""
    problem = GaitProblem(hip5_biped, GaitOptions(period=0.8, lock_knee="stance"))
    maxiter = solver.MAX_ITERATIONS
    if spare is not None:
        maxiter = solve_problem(problem, problem.initial_guess()).info.iterations + spare
    # the guess, the continuation and the guess with the rows scaled (OTHER_PATH)
    _apart_as_in_turn(problem, maxiter, monkeypatch, 3)


def _apart_as_in_turn(
    problem: GaitProblem, maxiter: int, monkeypatch: pytest.MonkeyPatch, tasks: int
) -> solver.Solution:
    """The solve on two forked workers (forked once, ``tasks`` tasks), asserted the same as
    in turn: x, objective, count, message, success."""
    forked: list[int] = []

    def spy(tasks: list, workers: int) -> list:
        forked.append(len(tasks))
        return real(tasks, workers)

    real = solver.forked_map
    monkeypatch.setattr(solver, "free_cores", lambda: 2)
    monkeypatch.setattr(solver, "forked_map", spy)
    apart = solve_problem(problem, maxiter=maxiter, workers=2)
    in_turn = solve_problem(problem, maxiter=maxiter, workers=1)
    assert forked == [tasks]
    assert apart.info.iterations == in_turn.info.iterations <= maxiter
    assert apart.objective == in_turn.objective and np.array_equal(apart.x, in_turn.x)
    assert apart.info.message == in_turn.info.message
    assert apart.info.success == in_turn.info.success
    return apart


@pytest.mark.parametrize("short", [None, 10, -10])
def test_a_work_objective_s_two_solves_on_forked_workers_give_the_solve_in_turn(
    biped: Biped, monkeypatch: pytest.MonkeyPatch, short: int | None
) -> None:
    """The torque optimum's chain and the guess's solve of a work objective at once on two
    forked workers give the same x, objective, count and message as in turn; with a budget
    that cuts the guess's solve in turn (10 short of its iterations), or leaves it within
    ``POLISH_ITERATIONS`` of them (10 beyond), the guess is solved again in turn."""
    problem = GaitProblem(biped, GaitOptions(objective="work", lock_knee="stance"))
    maxiter = solver.MAX_ITERATIONS
    if short is not None:
        maxiter = solve_problem(problem, workers=1).info.iterations - short
    apart = _apart_as_in_turn(problem, maxiter, monkeypatch, 2)  # the chain and the guess
    assert "and from the initial guess" in apart.info.message


def test_the_continuation_of_a_clearance_over_the_whole_swing_stays_in_budget() -> None:
    """The lighter models are solved at the check times alone: held over the whole swing,
    each was solved in rounds with budgets of their own, and the lumped human's solve
    ended "not converged" at 13098 iterations against a budget of 3000."""
    from pinbiped.robots import robot_table
    from pinbiped.urdf import biped_urdf

    biped = Biped(biped_urdf(robot_table("human", "lump")), "human_lump")
    options = GaitOptions(period=0.55, step_length=0.6, continuous_clearance=True)
    sol = solve_problem(GaitProblem(biped, options))
    assert sol.info.success, sol.info.message
    assert sol.info.iterations <= solver.MAX_ITERATIONS
