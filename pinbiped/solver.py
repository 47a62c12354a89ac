"""The minimum-input gait by scipy's ``trust-constr``: :func:`solve_problem`.

Exact derivatives throughout: the objective's gradient by the chain rule
through ``pin.computeRNEADerivatives`` and the Hermite basis, with a
Gauss-Newton Hessian; exact Jacobians and Hessians of the toe constraints;
the impact constraint θ'(0) = R(θ(T)) θ'(T) with R and ∂R/∂θ exact from the
differentiated KKT system (∂²R/∂θ² by differences of the exact ∂R). The
foot exchange of the angles and knee locks are eliminated from x; every
constraint left, the linear knee-flexion rows included, is one
``NonlinearConstraint`` (:mod:`pinbiped.active_set`). An interior-point run
hands over to an equality-constrained polish on its active set once that is
clear. The command line is :mod:`pinbiped.optimize`.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from concurrent.futures import BrokenExecutor
from dataclasses import dataclass, fields, replace
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from scipy.linalg import block_diag, eigh
from scipy.optimize import NonlinearConstraint, OptimizeResult, minimize
from scipy.sparse import csr_matrix

from .active_set import Constraints, activity, check_active, guess_active
from .adjustments import Tolerances
from .continuous import MAX_ROUNDS, ROW_TOL, lowest, needed, with_minima
from .elastic import ElasticProblem
from .errors import ExecutorError, InputError, ModelError
from .free_period import FreePeriodProblem
from .gait import Gait, SolverInfo
from .model import Biped
from .paths import shipped_urdf
from .problem import OBJECTIVE_NAMES, GaitOptions, GaitProblem
from .processes import forked_map, free_cores, process_pool
from .simulate import confirm_plan
from .work_problem import WorkProblem

__all__ = [
    "CONSTRAINT_TOL",
    "MAX_ITERATIONS",
    "Solution",
    "improves",
    "solve",
    "solve_best",
    "solve_problem",
]

#: max constraint violation of a converged solution [m, rad/s]
CONSTRAINT_TOL = 1e-8
STOP_VIOLATION = 1e-2 * CONSTRAINT_TOL  # the violation a run stops at, with margin
OPTIMALITY_TOL = 1e-8  # Lagrangian gradient norm at convergence, times max(1, J)
ACCEPT_OPTIMALITY = 1e-6  # times max(1, J): a polish's wrong-signed multiplier
BARRIER_TOL = 1e-10  # interior-point barrier parameter at convergence
_CONVERGED = 3  # trust-constr's status when the callback ends the run
# trust-constr's own stops: gtol (1), xtol (2), and either with the constraint violation
# above gtol (4), which with gtol = 0 is every stop short of exact feasibility.
_OWN_STOPS = (1, 2, 4)
POLISH_BARRIER = 1e-8  # an interior-point run hands over to a polish below this barrier
POLISH_ROUNDS = 8  # polish runs (each changes one row, or goes on) before finishing unpolished
# If they confirm no set, the interior-point run goes on and polishes again, in at most
# RETRY_ROUNDS runs, at each of its next POLISH_RETRIES barrier parameters. On the 152
# cases of benchmarks/bench_options.py the same J on all (one lower by 1.5e-8), 45989 ->
# 45666 iterations (the lumped human's free period 763 -> 542, the rods at a 0.7 L step
# 577 -> 508, one case 12 more); a polish run that stops once rows would join above the
# interior point's J (rods 577 -> 430) made Bolt at a 0.2 L step take 359 instead of 145.
POLISH_RETRIES, RETRY_ROUNDS = 3, 2
# An interior-point run that crawls (RESTART_CRAWL iterations at one barrier parameter below
# RESTART_BARRIER, its J below RESTART_DROP of its start's) is ended and started again from there,
# whitened and scaled anew, with its stage's start (at most RESTARTS times, in the stage's
# budget). trust-constr's barrier tolerance falls with its barrier parameter in the units of J at
# the run's start, so where J falls far the barrier parameter falls ahead of the iterate
# (benchmarks/bench_steps.py: at the first parameter below 1e-5 J was a median 1.24 and up to 28
# times its run's last) and the rest of the path is walked at a small barrier parameter, in steps
# that its trust region over the slacks scaled by themselves keeps short; a run started again has
# every slack at 1 or more, and J's units anew. On the 51 solves from one start of
# benchmarks/bench_options.py 4989 -> 3838 iterations, over 150 on 6 -> 0 (the rods at a 0.7 L
# step 508 -> 104), J the same but on one (Bolt at a 0.7 L step, 0.7 % lower); on all 152 45666 ->
# 39511, J higher on 3 (the lumped Bolt at 1.3 s by 0.8 %: its guess's solve no longer reaches the
# lower optimum; its work and cost of transport by 4e-5) and lower on 1 (Bolt at a 0.7 L step by
# 0.7 %). On benchmarks/bench_starts.py the default still reaches the lowest J known before on all
# 25 cases, in 9268 iterations instead of 10230, the initial guess alone on 18 instead of 14; one
# of its crouched starts now finds a lower J than the default's on the lumped Bolt with weights 0
# 1 1 1 (1.633e-4 against 1.819e-4). Ending a run below 1e-4 with J below half its start's without
# waiting for a crawl: 37059 iterations, but J higher on 3 by up to 7.6 % and the benchmark's
# solves longer (Table 1 with the stance knee locked 42 -> 62); waiting 10 or 25 iterations, or a
# restart at the barrier parameter equivalent to the run's (times J there over J at the start), J
# higher on 2-3 cases as well.
RESTART_BARRIER, RESTART_CRAWL, RESTART_DROP, RESTARTS = 1e-4, 15, 0.5, 3
# A run that stalls (RESTART_CRAWL iterations at one barrier parameter below STALL_BARRIER,
# counted from the polish there if any, no crawl a restart is for) while a polish is still to
# come (the hand-over at POLISH_BARRIER or a retry) is polished there, once per barrier
# parameter, in at most RETRY_ROUNDS runs, and goes on if they confirm no set. trust-constr
# ends a barrier subproblem at a tolerance in J's units at the run's start; near the optimum,
# with J little below that, steps cut short at the slacks' bounds can take a hundred iterations
# to meet it (the lumped Bolt with weights 0 1 1 1, solve_problem from the guess crouched to
# 0.9, no ground rows: 100 at 6.4e-8, J falling by 4e-5 of itself; 429 iterations in all, 222
# so). On the 152 cases of benchmarks/bench_options.py the same J on all (rtol 1e-7; the work
# objectives, whose torque start moved by 1e-12, to 5e-8), 39374 -> 39030 iterations (the human
# on two subsections 451 -> 287); the solves from one start 3838 -> 3847, their max 146 as
# before (Bolt at a slope of -10 degrees 126 -> 142: its stall's 2 runs, on a set 2 rows off,
# confirmed none); benchmarks/bench_starts.py 9131 -> 8968, the default's J the same on all 25;
# benchmarks/bench_physical.py the same J, the human with every limit 1236 -> 1700 and Bolt with
# friction 168 -> 160; without restarts (benchmarks/bench_steps.py --restarts 0) 4989 -> 5072.
# As first tried, with the hand-over's 8 runs and counted as its first try:
# 39120 at 1e-6, 43000 at 1e-5, 40359 at 1e-7 after 10 iterations, 41614 at 1e-6 after 10 and
# 39376 after 25.
STALL_BARRIER = 1e-7
# Iterations of one polish: 2-23 on the right set over a variety of problems, up to
# hundreds on a wrong one (it wanders off to where a missing row is violated). On the 152
# cases of benchmarks/bench_options.py a polish that ends on the right set took at most 15
# from one start; a cap of 15 instead of 40 gave the same J on all (rtol 1e-7) in 39799
# iterations instead of 40688, fewer on 24 cases and more on none (the failed polishes of
# warm starts: Table 1's free period 146 -> 96, the lumped human with weights 0 1 1 1
# 862 -> 702). 25: 40247; 20: 40118 (one more); 10: 39436, but hip5 with weights 0 1 1 1
# 1135 -> 1172.
POLISH_ITERATIONS = 15
POLISH_ROUNDING = 8.0  # a polish may stop at this many sqrt(eps J) of optimality
# A polish ends, unconfirmed, once a run on a set it has not confirmed ends at this many
# times J at its start if that is feasible (an interior point, a warm start): the optimum near
# a feasible point (the right set's) is no costlier, and a set forced that far above it is no
# one-row correction from the right one. Of the 342 polishes of
# benchmarks/bench_options.py's 152 cases and benchmarks/bench_peer.py's 30, no confirmed one
# passed through a run above 1.03 times it; the one cut is the rods' at 0.8 s with the stance
# knee locked, whose last 3 of 8 runs (57 iterations) ended 14-35 times above it.
POLISH_BLOWUP = 2.0
#: The default iteration budget of one solve, all its runs together.
MAX_ITERATIONS = 3000
WARM_VIOLATION = 1e-6  # a start this feasible is polished on its own active set first
# An exchange round's start (the last optimum, violating only the rows at the added times)
# is polished on its active set and the added rows when it violates them by less than this.
EXCHANGE_VIOLATION = 1e-2
# Polish runs from a feasible start before the interior point. A third never confirmed a
# set: on the 21 free-period and more-subsection cases of
# benchmarks/bench_options.py (whose start is the simpler problem's optimum) 2 instead of 3
# ended at the same J, 231 iterations fewer (4631 instead of 4862).
WARM_ROUNDS = 2
# The same from an exchange round's start: Bolt with every physical limit took 663
# iterations in 7 rounds instead of 3203 with 3.
EXCHANGE_ROUNDS = 10
FULL_TURN = 2 * np.pi  # [rad]: knee flexion is in [-FULL_TURN, 0] (_unwound)
IMPROVEMENT = 1e-9  # relative drop of J that makes another start's optimum the better one
# The first restarts of one gait (solve_best, --restarts): the default solve with the
# inequality rows scaled by these (GaitOptions.row_scale; trust-constr starts each slack at
# max(1.5 k g, 1), so the unit shapes its path). On the 152 cases of
# benchmarks/bench_options.py the two ended lower than the default on 11 (Bolt downhill 3.7
# times, the lumped human with weights 0 1 1 1 2.7 times, the human at 0.4 s by 8.6 %), 4 seeded
# random restarts on 5, 4 of them among those 11 (benchmarks/bench_restarts.py).
PATH_SCALES = (3.0, 10.0)
# A biped with extra masses or a free joint torque (the default's other starts,
# _solve_from_starts) is also solved from the initial guess and the crouched guesses with the
# inequality rows scaled by this (the same problem on another path). On the 152 cases of
# benchmarks/bench_options.py: J lower on 3 (the lumped human with weights 0 1 1 1 from the
# 0.7 crouch 53.157 -> 19.931, the lumped human at a 0.5 L step by 2.2 %, the 5 kg hip mass at
# a 0.7 L step by 1.7 %, from the guess), higher on none, in 49812 iterations instead of
# 39799 (those solves' seconds summed 346 against 305, on two forked workers); the 51 solves
# from one start unchanged. Of PATH_SCALES, 10 is the one that ended lower on all three.
OTHER_PATH = 10.0
# The work objectives' interior point: barrier subproblems solved to this many times their
# barrier parameter (trust-constr's default tolerance 0.1 is 100 mu at mu = 1e-3, so the
# central path is followed only loosely). On the 28 work and cost-of-transport cases of
# benchmarks/bench_options.py, with the objective scaled: 8035 iterations instead of 10023,
# and a lower optimum on 15 of them, a higher one on 1 (the problems are multi-modal).
WORK_BARRIER_TOLERANCE = 10.0
# The runs of one solve, until one is accepted: (start again from x0, eigenvalue floor of
# the whitening, iteration budget, (initial barrier parameter, initial trust radius)).
# The first starts near the central path: 35 instead of ~95 iterations on the benchmark.
# A problem it does not finish goes on from where it stopped, whitened anew there (the
# Gauss-Newton Hessian at x0 scales badly far from x0), then with a milder scaling. On the
# hard cases of benchmarks/bench_options.py a second run after the first, from x0 with
# trust-constr's default start, keeping the lower J, cost 26 % more iterations and found
# no lower J in 20 (the human model with the stance knee locked, which needed it before
# the objective was scaled, reaches J = 272.20 without it).
RUNS: tuple[tuple[bool, float, int, tuple[float, float]], ...] = (
    (True, 1e-8, 300, (1e-3, 10.0)),
    (False, 1e-8, 400, (1e-3, 1.0)),
    (False, 1e-2, 10**9, (0.1, 1.0)),
)

# The work objectives' runs: the first from a smaller barrier parameter (the path from the
# torque optimum they start from is long). On the 28 work and cost-of-transport cases of
# benchmarks/bench_options.py, with the power rows over p_ref (WorkProblem): 3097 iterations
# instead of 3360 with RUNS (8022 before the rows were scaled, max 264 instead of 1280), the
# same optimum on 16, a lower one on 4, a higher one on 8 (at most 1.1 %); RUNS' 1e-3 ended
# 14-21 % higher on the human models with the stance knee locked.
WORK_RUNS = ((True, 1e-8, 300, (1e-4, 10.0)), *RUNS[1:])

# A biped with extra masses (a hip mass, a lumped trunk: Biped.extra_links) is solved with
# them at these fractions of their own in turn, each to CONTINUATION_BARRIER, then itself
# from there, and from the initial guess too, the lowest kept. On benchmarks/bench_starts.py's
# first 18 cases (the lumped human at 0.45-0.8 s and steps 0.5-0.7 m, a 5 kg hip mass, the
# lumped Bolt, the rods and Table 1 at long periods) it reaches the lowest J of itself, the
# guess alone and --restarts 4 on all 18, the guess alone on 13, in 5340 iterations; it
# also reaches the lowest known of the lumped Bolt at 0.8 s (3.7 times below the guess's)
# and of hip5 with weights 0 1 1 1 (2.2 times below; with the ground rows, as without them
# its optimum crouched through the ground: _solve_from). Of the schedules tried on the 44
# torque cases of hip5, the lumped human and Bolt in benchmarks/bench_options.py and those 18
# (each to CONTINUATION_BARRIER), against (0.5, 0.75) in 16375 iterations: this one was
# lower on 2, higher on none, in 18930; (0.2, 0.4, 0.6, 0.8) lower on 2, higher on none;
# (0.25, 0.5, 0.75) lower on 2, higher on 1; (0.1, 0.4, 0.7) lower on 2, higher on 5; (0.5)
# higher on 4. Before the lighter models were solved only to CONTINUATION_BARRIER, an
# earlier study (not in the repo) found 0, 1/3, 2/3 missing 4 of 17 cases and 0.9 then 1
# one; and without the guess's solve, J was up to 12 times higher on 3 of bench_options'
# cases.
EXTRA_MASS_STEPS = (0.25, 0.5, 0.75, 0.9)
# Each lighter model of that continuation is solved only to this barrier parameter (the
# first interior-point run, unpolished): its point is a start, and the model itself is
# solved from it by an interior point run anew. With the steps (0.5, 0.75), on those 44
# and 18 cases: the same J on every one, in 17140 iterations instead of 22878 with each
# lighter model solved to its KKT point; 1e-6 and 3e-6 reached higher J on 2-4 cases.
CONTINUATION_BARRIER = 1e-7
# A free joint torque is solved from crouched guesses too (GaitProblem.initial_guess with
# the hip at these fractions of its straight-legged height): with the stance ankle's torque
# free the optimum can lean the stance shank far forward on bent knees. Of 18 free-torque
# cases (weights 0 1 1 1, 1 1 1 0 and 0 1 1 0 on the human, Bolt, both lumped, hip5 and
# Table 1, knees free), solved from the guess at 0.9, 0.8 and 0.7: lower than the default then (from
# the guess, continued and raised) on 5, the lumped human's 0 1 1 1 4.8 times (J = 53.157
# against 256.15; --restarts 4 had not found it either), its 0 1 1 0 174 times, the human's
# 0 1 1 0 86 times (at 0.7 only), the lumped Bolt's 0 1 1 1 1.5 times, Bolt's 0 1 1 0 by
# 8 % (0.8 and 0.7); no height reached every one of those lowest, 0.9 and 0.7 together all
# but Bolt's 0 1 1 0 (1.6 % above 0.8's). Two free torques (0 1 1 0) on the lumped Bolt,
# hip5 and Table 1 ran from the crouches to 3000 iterations unconverged, at J ~ 1e-7 (a
# nearly passive gait). On the 21 cases of benchmarks/bench_starts.py with no free torque,
# neither 0.95 nor 0.85 reached a lower J than the default.
CROUCH_HEIGHTS = (0.9, 0.7)
# A crouched guess is solved with the ground rows (GaitOptions.ground_rows) from the start,
# in at most CROUCH_BUDGET iterations: its knees start near the ground, and its solve
# without the rows often went below it (then _solve_from solves it again, from the crouch,
# with them). On the 14 free-torque cases of benchmarks/bench_options.py the same J on all
# 14, in 11316 iterations instead of 12632 (the lumped human's 0 1 1 1 2067 -> 1305); the
# crouched solves then took at most 281 iterations where not cut at 300 (the rods' and
# hip5's 1 1 1 0 at 0.9 and 0.7, which ended no lower). Two free torques (0 1 1 0, not in
# the benchmarks) crawled from the crouches: Table 1's solve 2658 -> 1349 iterations, the
# same J; the lumped Bolt's had spent the whole budget of 3000 in the 0.9 crouch, and now
# keeps the raised weights' J = 1.5005e-4 in 1433 (the 0.9 crouch ends at J = 1.344e-6, not
# confirmed at its 300 iterations, nor at 400).
CROUCH_BUDGET = 300
# The crouch at this hip height is solved without the ground rows too, from the same
# guess (in at most CROUCH_BUDGET iterations of its own), where its solve with them
# converged with none active; the lower that converges above the ground is kept. The rows'
# barrier bends the path even where no row binds at the end: the lumped Bolt with weights
# 0 1 1 1 (bench_starts) reaches J = 1.8192e-4 from both crouches with them, 1.6327e-4
# without (its knees 9 cm above the ground), the lowest known. Of the 30 crouches of 15
# free-torque cases (bench_options' 14 and the lumped Bolt's 0 1 1 1 at the CLI's default
# step), 23 converged with no row active; solved again without the rows, lower on 3 (the
# lumped Bolt's 0 1 1 1 at both heights, the human's 1 1 1 0 at 0.9: 304.11 against
# 304.61), higher on 5, below the ground on 3, the same on 12: 0.9 alone finds both lower
# optima. Solved without the rows alone, the lumped Bolt at the CLI's default step ended
# 8.5 times higher (git log --grep "ground rows again"). On bench_options: J lower on those
# 2, higher on none, in 40250 iterations instead of 39030 (both heights so: 41520);
# bench_starts 25 of 25 cases at the lowest known (24 before) in 9410 instead of 8968.
ROWLESS_CROUCH = 0.9
METHOD = "scipy.optimize.minimize(method='trust-constr')"  # SolverInfo.method of a solve
MANY_ROWS = 150  # inequalities: above, trust-constr factorises sparse (3x faster at ~350)
_Problem = GaitProblem | FreePeriodProblem | WorkProblem
# Another start of a solve: what it is, the solve that found it (None: none) and its x.
_Start = tuple[str, "Solution | None", np.ndarray]


@dataclass(frozen=True)
class Solution:
    """A solved problem: the decision vector and how the solver got there.

    Attributes:
        problem: The problem solved (a :class:`~pinbiped.problem.GaitProblem`, or its
            free-period or work form).
        x: The decision vector: the free Hermite knot coefficients [rad, rad/s, ...]
            (and ln(T / T0) or the slack powers where the problem appends them).
        info: How the solver got there (:class:`~pinbiped.gait.SolverInfo`):
            ``success``, ``status``, ``message``, ``iterations``, ``seconds``,
            ``constraint_violation`` [m, rad/s] and ``optimality``.

    Example:
        >>> import pinbiped
        >>> sol = pinbiped.solve(period=0.6)
        >>> knots = sol.problem.knots(sol.x)  # (m + 1 knots, 4 derivatives, 4 links)
        >>> knots.shape
        (2, 4, 4)
    """

    problem: GaitProblem
    x: np.ndarray
    info: SolverInfo

    @property
    def J(self) -> float:
        """J of Eq. (7) [N² m² s], whichever objective was minimised."""
        return self.problem.torque_cost(self.x)

    @property
    def objective(self) -> float:
        """The minimised objective, J [N² m² s], mechanical work [J] or cost of transport [-]."""
        return self.problem.objective(self.x)

    def gait(self, urdf: str | None = None, verify: bool = True) -> Gait:
        """The full result, as written to ``gait.json``.

        Args:
            urdf: The URDF's path as the file records it (default: where the biped was
                loaded from, ``problem.biped.source``).
            verify: Run the forward-dynamics check of the plan (``verification``).
        """
        urdf = self.problem.biped.source if urdf is None else urdf
        gait = Gait.from_solution(self.problem, self.x, self.info, urdf)
        if verify:  # the paper's Fig. 10 check, gait.json's "verification"
            gait.verification = confirm_plan(self.problem, self.x)
        return gait


def _whiten(h: np.ndarray, floor: float) -> np.ndarray:
    """P with Pᵀ h P = I on h's range, eigenvalues floored at ``floor`` times the largest."""
    w, v = eigh(h)  # scipy: numpy's threaded LAPACK took 16 ms for 28 x 28 here, this 0.3 ms
    return np.asarray(v / np.sqrt(np.maximum(w, floor * w.max())))


class _Scaled:
    """The problem in scaled variables y, x = x0 + P y, for trust-constr.

    P whitens the Gauss-Newton Hessian at the start (eigenvalues floored at
    ``floor`` times the largest): the Hessian is nearly singular along
    torque-free (passive) motions, and trust-constr's projected CG converges
    slowly on such a problem unless it is preconditioned this way.
    """

    def __init__(self, problem: _Problem, cons: Constraints, x0: np.ndarray, floor: float) -> None:
        self.problem, self.cons, self.x0 = problem, cons, x0
        # J over its value at the start: the whitened problem then looks the same for a
        # 0.4 kg robot (J ~ 1e-3) as for a human (J ~ 1e3), its constraints as curved.
        # The work objectives too (their Jacobian is sparse, their whitening already
        # relative, see WorkProblem.gauss_newton_hessian): trust-constr's barrier parameter
        # and subproblem tolerances are absolute, and against a cost of transport of ~0.1
        # the barrier of ~300 inequalities at mu = 1e-3 outweighed the objective (2718
        # iterations on the lumped human with the stance knee locked, 395 scaled; the
        # work and cot forms of one gait also reached different optima unscaled).
        self.sparse = isinstance(problem, WorkProblem)
        self.many = cons.n_ineq > MANY_ROWS
        self.k = float(problem.options.row_scale)  # trust-constr sees k g >= 0
        self.scale = 1.0 / max(abs(problem.objective(x0)), 1e-300)
        h = (1.0 if self.sparse else self.scale) * problem.gauss_newton_hessian(x0)
        self.n_base = problem.n_base if isinstance(problem, WorkProblem) else problem.n_x
        if self.sparse:  # x and the slack powers whitened apart: J keeps its identity block
            n = self.n_base
            self.P = block_diag(_whiten(h[:n, :n], floor), _whiten(h[n:, n:], floor))
        else:
            self.P = _whiten(h, floor)

    def congruent(self, h: np.ndarray) -> np.ndarray:
        """Pᵀ h P: of the x block alone for the work objectives (s enters linearly)."""
        if not self.sparse:
            return np.asarray(self.P.T @ h @ self.P)
        n, out = self.n_base, np.zeros_like(h)
        p_x = self.P[:n, :n]
        out[:n, :n] = p_x.T @ h[:n, :n] @ p_x
        return out

    def x(self, y: np.ndarray) -> np.ndarray:
        return np.asarray(self.x0 + self.P @ y)

    def constraint(self, active: np.ndarray | None = None) -> NonlinearConstraint:
        """All constraints as one object: h = 0, then g >= 0 (or g_active = 0).

        One object rather than one per kind (and a ``LinearConstraint`` for
        the knee rows, which trust-constr treats as a constant Jacobian just
        the same): fewer Python layers in every Hessian product, 10-15 %
        less time per iteration on the benchmark.
        """
        c, P = self.cons, self.P
        rows = slice(None) if active is None else active
        n_g = c.n_ineq if active is None else len(active)

        def fun(y: np.ndarray) -> np.ndarray:
            x = self.x(y)
            return np.concatenate([c.equality(x), self.k * c.inequality(x)[rows]])

        def jac(y: np.ndarray) -> Any:
            x = self.x(y)
            out = np.vstack([c.equality_jacobian(x), self.k * c.inequality_jacobian(x)[rows]]) @ P
            return csr_matrix(out) if self.sparse or self.many else out

        def hess(y: np.ndarray, v: np.ndarray) -> np.ndarray:
            w = np.zeros(c.n_ineq)
            w[rows] = self.k * v[c.n_eq :]
            return self.congruent(c.hessian(self.x(y), v[: c.n_eq], w))

        upper = np.full(n_g, np.inf if active is None else 0.0)
        return NonlinearConstraint(
            fun, 0.0, np.concatenate([np.zeros(c.n_eq), upper]), jac=jac, hess=hess
        )

    def objective(self, y: np.ndarray) -> float:
        return self.scale * self.problem.objective(self.x(y))

    def gradient(self, y: np.ndarray) -> np.ndarray:
        return np.asarray(self.scale * (self.P.T @ self.problem.gradient(self.x(y))))

    def hessian(self, y: np.ndarray) -> np.ndarray:
        return self.congruent(self.scale * self.problem.hessian(self.x(y)))

    def unscaled(self, result: OptimizeResult) -> OptimizeResult:
        """trust-constr's report in the problem's units: J, optimality and multipliers."""
        out = OptimizeResult(result)
        out["fun"] = result.fun / self.scale
        out["optimality"] = result.optimality / self.scale
        if self.sparse and "barrier_parameter" in result:
            # The work objectives' barrier test stays absolute (as it was before they were
            # scaled), and is relative as well.
            mu = result.barrier_parameter
            out["barrier_parameter"] = max(mu, mu / self.scale)
        # trust-constr's violation is of k g: over min(k, 1) it bounds g's (the stop tests)
        out["constr_violation"] = result.constr_violation / min(self.k, 1.0)
        if "v" in result:  # the inequalities' in g's units: k times those of k g
            v = np.asarray(result.v[0]) / self.scale
            out["v"] = [np.concatenate([v[: self.cons.n_eq], self.k * v[self.cons.n_eq :]])]
        return out


def _optimality_tol(fun: float) -> float:
    """The optimality a run must reach: relative for large J."""
    return OPTIMALITY_TOL * max(1.0, abs(fun))


def _accept_tol(fun: float) -> float:
    """The largest optimality (and wrong-signed multiplier) an accepted run may have."""
    return ACCEPT_OPTIMALITY * max(1.0, abs(fun))


def _converged(intermediate_result: OptimizeResult) -> bool:
    """trust-constr callback: stop at a KKT point of the problem itself.

    trust-constr's own gtol test ignores the barrier parameter, so with
    inequalities it can stop on a barrier subproblem, biased by ~μ per active
    constraint.
    """
    r = intermediate_result
    return bool(
        r.optimality < _optimality_tol(r.fun)
        and r.constr_violation < STOP_VIOLATION
        and r.get("barrier_parameter", 0.0) < BARRIER_TOL  # absent without inequalities
    )


def _polish_converged(intermediate_result: OptimizeResult) -> bool:
    """trust-constr callback of a polish: as :func:`_converged`, within J's rounding.

    In the whitened variables J is ~ J* + |y - y*|² / 2, so an optimality
    below sqrt(eps J) is beyond what J's rounding can resolve.
    """
    r = intermediate_result
    return bool(r.optimality < _kkt_tol(r.fun) and r.constr_violation < STOP_VIOLATION)


def _kkt_tol(fun: float) -> float:
    """The optimality of a KKT point: 1e-8 max(1, J), or J's rounding if larger."""
    return max(_optimality_tol(fun), POLISH_ROUNDING * np.sqrt(np.finfo(float).eps * abs(fun)))


class _BarrierStop:
    """trust-constr callback of an interior-point run: it stops at a KKT point, once it
    crawls (see ``RESTARTS``; ``crawled``, if ``j0``, J at its start, is given), or once
    the barrier parameter is below ``barrier`` (None: never; ``ready``). With ``polish``,
    that is called there instead, with the run's state (x in the run's whitened variables,
    J and multipliers in the problem's units), ``POLISH_ROUNDS`` and the iterations left,
    and the run stops only if it returns a KKT point (``polished``; with its iterations);
    otherwise it goes on, polishes again (``RETRY_ROUNDS``) at each of its next
    ``POLISH_RETRIES`` barrier parameters, then to the end, in at most ``limit`` iterations
    with the polishes' (``cut``: stopped there unconverged). While a polish is still to come
    it also polishes (``RETRY_ROUNDS``) where the run stalls (see ``STALL_BARRIER``)."""

    def __init__(
        self,
        barrier: float | None,
        polish: Callable[[OptimizeResult, int, int], tuple[Any, int]] | None,
        limit: int,
        j0: float | None = None,
    ) -> None:
        self.barrier, self.polish, self.limit, self.j0 = barrier, polish, limit, j0
        self.ready = self.cut = self.crawled = False
        self.mu, self.since = 0.0, 0  # the barrier parameter, and the iteration it began
        self.stalled = 0.0  # the barrier parameter of the last stall polished
        self.polished: Any = None
        self.spent = self.tries = 0  # iterations of the polishes, and their attempts

    def __call__(self, intermediate_result: OptimizeResult) -> bool:
        r = intermediate_result
        mu = r.get("barrier_parameter")  # absent without inequalities
        if mu is not None and mu != self.mu:
            self.mu, self.since = mu, r.nit
        stalls = mu is not None and self._stalls(r, mu)
        if self.barrier is not None and mu is not None and (mu < self.barrier or stalls):
            early = not mu < self.barrier  # a stall, short of the next hand-over or retry
            if early:
                self.stalled = mu  # once per barrier parameter
            else:
                self.barrier = None  # trust-constr left the last subproblem with μ >= barrier
            if self.polish is None:
                self.ready = True
                return True
            rounds = POLISH_ROUNDS if not (self.tries or early) else RETRY_ROUNDS
            self.polished, spent = self.polish(r, rounds, self.limit - r.nit - self.spent)
            self.spent, self.tries = self.spent + spent, self.tries + (not early)
            if self.polished is not None:
                self.ready = True
                return True
            if not early and self.tries <= POLISH_RETRIES:
                self.barrier = 0.5 * mu  # trust-constr's next barrier parameter is 0.2 mu
        if _converged(r):
            return True
        if self.j0 is not None and mu is not None and self._crawls(r, mu):
            self.crawled = True
            return True
        self.cut = bool(self.spent) and r.nit + self.spent >= self.limit
        return self.cut

    def _stalls(self, r: OptimizeResult, mu: float) -> bool:
        """``RESTART_CRAWL`` iterations at one barrier parameter below ``STALL_BARRIER``, not
        polished for a stall before, with a polish to hand over to, and no crawl that a restart
        is for."""
        return bool(
            self.polish is not None
            and mu < STALL_BARRIER
            and mu != self.stalled
            and r.nit - self.since >= RESTART_CRAWL
            and not (self.j0 is not None and self._crawls(r, mu))
        )

    def _crawls(self, r: OptimizeResult, mu: float) -> bool:
        """``RESTART_CRAWL`` iterations at a barrier parameter below ``RESTART_BARRIER``,
        with J below ``RESTART_DROP`` of the run's start's ``j0``."""
        assert self.j0 is not None
        return bool(
            mu < RESTART_BARRIER
            and r.nit - self.since >= RESTART_CRAWL
            and r.fun < RESTART_DROP * self.j0
        )


def _trust_constr(
    scaled: _Scaled,
    maxiter: int,
    start: tuple[float, float],
    active: np.ndarray | None = None,
    handover: float | None = None,
    polish: Callable[[OptimizeResult, int, int], tuple[Any, int]] | None = None,
    limit: int | None = None,
    restartable: bool = False,
) -> Any:
    """One trust-constr run in variables whitened at x0 (see :class:`_Scaled`).

    ``start``: the initial barrier parameter and trust radius. ``active``:
    solve with these inequalities as equalities and the others left out (a
    polish). ``handover``: stop once the barrier parameter is below it (``res.ready``;
    ``POLISH_BARRIER``: where the active set is clear for a polish), or with ``polish``
    (:class:`_BarrierStop`) polish there: ``res.polished`` is its KKT point (None if none
    confirmed a set, and the run went on), ``res.polish_iterations`` their iterations;
    ``limit`` (default ``maxiter``) bounds them and the run's together, and a run it cut
    has status 0 (an iteration limit, not converged). ``restartable``: the run ends where
    it crawls (``res.crawled``, status 0; see ``RESTARTS``).
    """
    bound = maxiter if limit is None else limit
    j0 = 1.0 / scaled.scale if restartable else None
    barrier = None if active is not None else _BarrierStop(handover, polish, bound, j0)
    test = barrier or _polish_converged

    def stop(intermediate_result: OptimizeResult) -> bool:
        return test(scaled.unscaled(intermediate_result))

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # "delta_grad == 0.0" chatter
        res = minimize(
            scaled.objective,
            np.zeros(scaled.problem.n_x),
            jac=scaled.gradient,
            hess=scaled.hessian,
            method="trust-constr",
            constraints=[scaled.constraint(active)],
            callback=stop,
            options={
                "gtol": 0.0,  # never: a barrier subproblem can reach any gtol (the callbacks stop)
                "xtol": 1e-12,
                "barrier_tol": BARRIER_TOL,
                "maxiter": maxiter,
                "initial_barrier_parameter": start[0],
                "initial_tr_radius": start[1],
                "initial_barrier_tolerance": (
                    WORK_BARRIER_TOLERANCE * start[0] if scaled.sparse and active is None else 0.1
                ),
                "sparse_jacobian": scaled.sparse or scaled.many,
            },
        )
    res = scaled.unscaled(res)
    res.x = scaled.x(np.asarray(res.x))
    res.ready = barrier is not None and barrier.ready
    res.polished = barrier.polished if barrier else None
    res.polish_iterations = barrier.spent if barrier else 0
    res.crawled = barrier is not None and barrier.crawled
    if barrier is not None and (barrier.cut or barrier.crawled):
        res.status = 0  # the budget, polish included, or a crawl: not a KKT point
    res.constr_violation = scaled.cons.violation(res.x)
    return res


def _accepted(res: Any) -> bool:
    """A KKT point of the problem as posed.

    Either a convergence callback ended the run (status 3), or trust-constr
    stopped on its own ``xtol``/``gtol`` test (status 2/1, or 4: SciPy's
    name for either when the constraint violation exceeds ``gtol``, which is
    0 here) at a point that passes the same test: optimality within
    max(1e-8 max(1, J), J's rounding), violation < ``STOP_VIOLATION`` and
    barrier parameter < ``BARRIER_TOL`` (a barrier subproblem's optimum is
    no KKT point).
    """
    if res.status == _CONVERGED:
        return bool(res.constr_violation <= CONSTRAINT_TOL)
    return bool(
        res.status in _OWN_STOPS
        and _polish_converged(res)
        and res.get("barrier_parameter", 0.0) < BARRIER_TOL
    )


def _polished(
    nlp: _Problem,
    cons: Constraints,
    x: np.ndarray,
    ratio: np.ndarray,
    maxiter: int,
    rounds: int,
    active: np.ndarray | None = None,
) -> tuple[Any, int]:
    """The KKT point on ``active`` (default: the set ``ratio`` suggests, :func:`guess_active`).

    ``ratio``: the activity of each inequality at ``x`` (slack over multiplier
    at an interior point), which also picks the corrections. Each polish
    starts from ``x``, except after one on the right set that ran out of
    iterations, which the next continues.
    A run on the right set that trust-constr stopped on its own test is continued by the
    next, until one stops so again no lower.
    Returns the polish run (None if no run on a confirmed set was accepted in
    ``rounds`` runs) and the iterations they took.
    """
    if active is None:
        active = guess_active(ratio)
    scaled, iterations = _Scaled(nlp, cons, x, 1e-8), 0
    # J at x if x is feasible (an interior point, a warm start): a bound on the right set's J;
    # none from an exchange round's start, which violates the rows at its added times
    ceiling = 1.0 / scaled.scale if cons.violation(x) < WARM_VIOLATION else np.inf
    stalled: float | None = None  # J where a polish on the right set stopped on its own test
    tried: set[tuple[bytes, bytes]] = set()  # (start, set) of each run
    for _ in range(rounds):
        if iterations >= maxiter or cons.n_eq + len(active) > nlp.n_x:
            break  # out of budget, or more equalities than unknowns: not a KKT point's set
        key = (scaled.x0.tobytes(), np.asarray(active).tobytes())
        if key in tried:
            # the same run again, the same correction: the corrections cycle (the lumped
            # human with weights 0 1 1 1 repeated 4 runs, 116 iterations, to its 8)
            break
        tried.add(key)
        budget = min(POLISH_ITERATIONS, maxiter - iterations)
        run = _trust_constr(scaled, budget, (1.0, 1.0), active)
        iterations += int(run.nit)
        multipliers = run.v[0][cons.n_eq :]
        active, right = check_active(
            active, cons.inequality(run.x), multipliers, ratio, STOP_VIOLATION, _accept_tol(run.fun)
        )
        if right and _accepted(run):
            run.active = active
            return run, iterations
        if not right and run.fun > POLISH_BLOWUP * ceiling:
            break  # a set far costlier than the feasible start: see POLISH_BLOWUP
        if (
            right
            and run.status in _OWN_STOPS
            and stalled is not None
            and not improves(True, run.fun, True, stalled)
        ):
            # trust-constr's own stop (xtol, gtol) twice, the second no lower: from here each run
            # repeats the last (the lumped human stopped 7 times at one point, 14 iterations
            # each, its optimality 1.7e-5 against a tolerance of 1.1e-5).
            break
        if right:
            stalled = run.fun if run.status in _OWN_STOPS else None
            scaled = _Scaled(nlp, cons, run.x, 1e-8)  # the right set, not finished: go on
    return None, iterations


def _attempt(
    nlp: _Problem,
    cons: Constraints,
    scaled: _Scaled,
    budget: int,
    begin: tuple[float, float],
    left: int,
    restartable: bool = False,
) -> tuple[Any, np.ndarray | None, int]:
    """One interior-point run and its polish at the hand-over; if that fails, the run on
    from there, polished again at its next barrier parameters (:class:`_BarrierStop`), to
    the end (no iteration is repeated; the path is a run's without the hand-over but for
    the lagged ∂²R/∂θ², which the polishes' evaluations may leave); with ``restartable``,
    or to where it crawls (``RESTARTS``; not the work objectives', which have no polish).

    Returns the final run, the confirmed active set (None if unpolished) and
    the iterations spent (at most ``left``).
    """
    # No polish for the work objectives: on a linear objective a polish on a set that
    # misses one row is unbounded, and the power rows are degenerate where p = 0.
    polish_ok = not isinstance(nlp, WorkProblem)

    def polish(state: OptimizeResult, rounds: int, budget: int) -> tuple[Any, int]:
        # The activity s / |v| in the run's scaled objective, where s v ~ mu on the central
        # path (in J's units it grew with J at the start: a human's inactive rows, J ~ 1e3,
        # were taken as active, and every polish on the wrong set ran its 40 iterations). A
        # row whose multiplier has the wrong sign for an active one (v > 0) is not guessed
        # active.
        x = scaled.x(np.asarray(state.x))
        multipliers = scaled.scale * np.minimum(state.v[0][cons.n_eq :], 0.0)
        ratio = activity(cons.inequality(x), multipliers)
        return _polished(nlp, cons, x, ratio, budget, rounds)

    res = _trust_constr(
        scaled,
        min(left, budget),
        begin,
        handover=POLISH_BARRIER if polish_ok else None,
        polish=polish if polish_ok else None,
        limit=left,
        restartable=restartable and polish_ok,
    )
    iterations = int(res.nit) + res.polish_iterations
    if res.polished is not None:
        return res.polished, res.polished.active, iterations
    return res, None, iterations


def solve_problem(
    problem: GaitProblem,
    x0: np.ndarray | None = None,
    maxiter: int = MAX_ITERATIONS,
    workers: int | None = None,
) -> Solution:
    """Solve one gait problem from ``x0`` (default: as below).

    A feasible ``x0`` is first polished on the rows it holds with equality.
    Then interior-point trust-constr runs in stages (``RUNS``) until one is
    accepted (each with its polishes): all in
    variables that whiten the Gauss-Newton Hessian at the run's start
    (eigenvalue floor 1e-8 of the largest, then 1e-2): the first from x0 with
    a small initial barrier and a large trust radius; if it does not finish,
    on from where it stopped, whitened anew; then a milder scaling. A run that crawls
    late on its barrier path is started again from there, whitened and scaled anew
    (``RESTARTS``). The objective's Hessian is exact
    (:meth:`~pinbiped.problem.GaitProblem.hessian`). Each interior-point run, once its
    barrier is below ``POLISH_BARRIER``, hands over to an equality-
    constrained run on the active set (:mod:`pinbiped.active_set`), which
    converges in a few iterations to the KKT point without the barrier's
    bias; if that set is not confirmed the run goes on from there, is polished again at
    its next ``POLISH_RETRIES`` barrier parameters, and runs to the end or its budget (the
    polishes run in trust-constr's callback, so no iteration is repeated).
    Unless ``x0`` is given, the work objectives start from the torque optimum (and from
    the initial guess, the lower kept), a free period from the optimum at its start
    period, M subsections from the optimum on M / p (p the least prime factor of M:
    the finest coarser space, which M's contains; down to one), a biped with extra
    masses (``Biped.extra_links``: a hip mass, a lumped trunk) from a continuation in
    them (``EXTRA_MASS_STEPS``, at the check times alone, each lighter model to a barrier
    parameter of ``CONTINUATION_BARRIER``) and from the initial guess, the lower kept
    (not with physical limits), and a free joint torque (a zero weight, its knee not
    locked) from near the optimum with that weight raised, from the initial guess, and
    with both knees free from the guess crouched (``CROUCH_HEIGHTS``; with the ground rows,
    at most ``CROUCH_BUDGET`` iterations each, and at ``ROWLESS_CROUCH`` without them too
    where none ends active), the lowest kept; those with extra masses or a free torque also
    from the guess and the crouched guesses with the inequality rows scaled by
    ``OTHER_PATH`` (``GaitOptions.row_scale``: the same problem on another interior-point
    path, which ends lower on some).
    Iterations are the totals of all runs, that solve's included; seconds too, but for
    the other starts, which count their wall time.

    Args:
        problem: The problem; its options choose the fixed-period, free-period or work
            form.
        x0: The start, in ``problem``'s decision vector (a fixed-period x for a free
            period is taken at σ = 0).
        maxiter: The iteration budget of the solve: every run and polish, the solve of
            its default start, its other starts and a fallback from the initial guess
            together (each round of a clearance held over the whole swing, and the search
            for a gait within physical limits after a failed solve, has a budget of its
            own).
        workers: Processes that solve the other starts (of extra masses, a free torque;
            a work objective's from the initial guess) at once, forked from this one
            (Linux); None: one per free core
            (:func:`~pinbiped.processes.free_cores`: 1 in a pool worker or beside other
            threads). The result is the same with any number.

    Returns:
        The :class:`Solution`, converged or not (``info.success``; a solve that stops at
        the budget is returned with the reason in ``info.message``).

    Example:
        >>> from pinbiped import Biped, GaitOptions, GaitProblem, shipped_urdf, solve_problem
        >>> problem = GaitProblem(Biped.from_urdf(shipped_urdf()), GaitOptions(period=0.8))
        >>> sol = solve_problem(problem)
        >>> sol.info.success, round(sol.J, 6)
        (True, 0.178413)
    """
    if needed(problem):
        solution = _solve_continuous(problem, x0, maxiter, workers)
    else:
        solution = _solve_fixed(problem, x0, maxiter, workers=workers)
    info = solution.info
    if problem.physical.n_rows and not info.success and info.constraint_violation > CONSTRAINT_TOL:
        return _infeasible(solution, maxiter)
    return solution


def _infeasible(failed: Solution, maxiter: int) -> Solution:
    """A solve with physical rows that ended infeasible: whether any gait nearby meets them.

    Minimises their uniform violation r (:func:`least_violation`) from where the solve
    stopped. If r > 0 there, the limits are reported infeasible and the least-violating
    gait returned (not converged); if r = 0 (a gait within the limits, found from where
    the solve had failed), the solve starts again from it.
    """
    problem, start = failed.problem, time.perf_counter()
    if problem.options.period_bounds is not None:
        return failed
    res = least_violation(problem, failed.x, maxiter)
    r, x = float(res.x[-1]), np.asarray(res.x[:-1])
    spent = failed.info.iterations + int(res.nit)
    if not _accepted(res):
        return failed
    if r <= ROW_TOL:
        again = solve_problem(GaitProblem(problem.biped, problem.options), x, maxiter)
        seconds = failed.info.seconds + time.perf_counter() - start
        note = (
            f"; from a gait within the limits (found by minimising their violation after "
            f"{failed.info.iterations} iterations had not)"
        )
        info = replace(
            again.info,
            message=again.info.message + note,
            iterations=spent + again.info.iterations,
            seconds=seconds,
        )
        return Solution(again.problem, again.x, info)
    info = replace(
        failed.info,
        message=(
            f"infeasible: no gait within the physical limits found in "
            f"{failed.info.iterations} iterations (constraint violation "
            f"{failed.info.constraint_violation:.1e}); relaxing every limit row by one amount "
            f"r, the least r found is {r:.3g} (in the rows' scale: a fraction of each effort "
            "and velocity limit, rad, m g) at a gait "
            "that meets the other constraints, which is the one returned; try wider limits, "
            "another --period or a shorter --step-length"
        ),
        iterations=spent,
        seconds=failed.info.seconds + time.perf_counter() - start,
        constraint_violation=float(problem.physical.values(x).min(initial=0.0) * -1.0),
        optimality=float(res.optimality),
    )
    return Solution(problem, x, info)


def _solve_fixed(
    problem: GaitProblem,
    x0: np.ndarray | None,
    maxiter: int,
    warm_violation: float = WARM_VIOLATION,
    workers: int | None = None,
) -> Solution:
    """:func:`solve_problem` on the problem's check times alone: from ``x0``, or from the
    optimum of a simpler problem (:func:`_default_start`). A torque solve that ends above
    that start's J (or fails) is solved from the initial guess too, and the lower kept:
    Table 1's free period in 0.3-2 s with the stance knee locked, from the fixed optimum at
    1.2 s (J = 0.0632), ended at 0.174; from the guess at 0.0383. So is every solve of the
    work objectives, the two at once on ``workers`` forked processes (as
    :func:`_solve_from_starts`'s starts: the result is that of the solves in turn, its
    seconds the wall time). One budget for them all."""
    if x0 is None and _has_other_starts(problem):
        return _solve_from_starts(problem, maxiter, warm_violation, workers)
    if x0 is not None:
        return _solve_from(problem, x0, maxiter, warm_violation)
    begin = time.perf_counter()
    torque = problem.options.objective == "torque"
    cores = free_cores() if workers is None else min(workers, free_cores())
    ahead: list[Any] = [None, None]
    # not where the torque optimum has other starts, which fork on their own (in a worker,
    # in turn: hip5's work with weights 0 1 1 1 took 12.1 s so, 9.3-9.6 s with them forked)
    if not torque and cores > 1 and not _has_other_starts(problem, "torque"):
        # The work objectives' solve from the guess does not wait for the torque optimum's
        # and the solve from it: of the 16 work cases of benchmarks/bench_options.py on
        # Table 1, the human, the lumped human and Bolt it took 12-82 % of the iterations
        # (Table 1's work 358 of 438, the human's 73 of 339)
        ahead = forked_map(
            [
                partial(_from_default_start, problem, maxiter, warm_violation),
                partial(_solve_guess, problem, maxiter, warm_violation),
            ],
            2,
        )
    chain = (
        ahead[0] if ahead[0] is not None else _from_default_start(problem, maxiter, warm_violation)
    )
    if chain is None:
        return _solve_from(problem, None, maxiter, warm_violation)
    what, simpler_options, simpler_solved, x0, first_solved = chain
    simpler = simpler_solved.on(GaitProblem(problem.biped, simpler_options))
    spent = simpler.info.iterations
    if first_solved is None:
        return _unsolved(problem, x0, simpler, what)
    carried = simpler.problem.options.ground_rows and not problem.options.ground_rows
    if carried:
        problem = _grounded(problem)  # see _from_default_start
    first = first_solved.on(problem)
    spent += first.info.iterations
    note = f"; started from where the solve of {what} ended"
    if simpler.info.success:
        note = f"; started from the optimum of {what}"
    if carried:
        note += ", with the ground rows that solve needed"
    solved, best = [simpler, first], first
    # The work objectives always: on the 28 work and cost-of-transport cases of
    # benchmarks/bench_options.py, from the torque optimum alone 8479 iterations, from the
    # guess alone 3572, the guess lower on 7 (Table 1's and the lumped human's work by 1.1 %
    # and 8.1 %, hip5's with the stance knee locked by 0.9 %) and higher on 9 (by up to 15 %:
    # the human model's work); both, 12051, the lower of the two on all 28.
    if spent < maxiter and (not torque or improves(*_kept(simpler), *_kept(first))):
        left = maxiter - spent
        guessed = ahead[1]  # solved on the problem without the rows a carried start adds
        if guessed is None or carried or not _same_path(guessed.info.iterations, maxiter, left):
            guessed = _solve_guess(problem, left, warm_violation, spent)
        fallback = guessed.on(problem)
        solved.append(fallback)
        name = OBJECTIVE_NAMES[problem.options.objective]
        note += f", which ended at {name} = {first.objective:.6g}, and from the initial guess"
        if improves(*_kept(fallback), *_kept(first)):
            best = fallback
            note += " (kept, the lower)"
    infos = [s.info for s in solved]
    combined = _combined(best, infos, f"{note}; iterations of the start's solve, then")
    if ahead[0] is None:
        return combined
    return replace(combined, info=replace(combined.info, seconds=time.perf_counter() - begin))


def _from_default_start(
    problem: GaitProblem, maxiter: int, warm_violation: float
) -> tuple[str, GaitOptions, _Solved, np.ndarray, _Solved | None] | None:
    """The solve of :func:`_default_start`'s simpler problem and the solve from its optimum
    (None if that took the whole budget), as a worker returns them: what the start is, the
    simpler problem's options, its solve, the start in the problem's x and the solve from
    it; None if the problem has no such start."""
    start = _default_start(problem, maxiter)
    if start is None:
        return None
    what, simpler, x0 = start
    options, spent = simpler.problem.options, simpler.info.iterations
    simpler_options = replace(options, ground_rows=False)
    if spent >= maxiter:
        return what, simpler_options, _Solved.of(simpler), x0, None
    target = problem
    if options.ground_rows and not problem.options.ground_rows:
        # the simpler problem's gait went below the ground without them: so would this one
        # (hip5 with a free ankle torque on two subsections: 1562 iterations to a crouch 0.41 m
        # through the ground, then 266 with the rows, against 266 with the rows alone)
        target = _grounded(problem)
    first = _solve_from(target, x0, maxiter - spent, warm_violation, spent)
    return what, simpler_options, _Solved.of(simpler), x0, _Solved.of(first)


def _solve_guess(
    problem: GaitProblem, maxiter: int, warm_violation: float, spent: int = 0
) -> _Solved:
    """:func:`_solve_from` the initial guess, as a worker returns it."""
    return _Solved.of(_solve_from(problem, None, maxiter, warm_violation, spent))


def _same_path(iterations: int, budget: int, left: int) -> bool:
    """Whether a solve that took ``iterations`` with a budget of ``budget`` takes the same
    path with ``left``: the same budget, or both more than ``POLISH_ITERATIONS`` beyond the
    iterations it took (below that, a budget only caps a polish or ends a run)."""
    return left == budget or min(left, budget) - iterations > POLISH_ITERATIONS


@dataclass(frozen=True)
class _Solved:
    """A solve as a worker returns it: whether it has the ground rows, its period [s] (a
    free period's optimum), its x and info (a :class:`Solution` without its problem)."""

    ground_rows: bool
    period: float
    x: np.ndarray
    info: SolverInfo

    @classmethod
    def of(cls, solution: Solution) -> _Solved:
        opt = solution.problem.options
        return cls(opt.ground_rows, opt.period, solution.x, solution.info)

    def on(self, problem: GaitProblem) -> Solution:
        """The solution on ``problem`` at its period, with the rows if it had them."""
        if self.period != problem.options.period:
            problem = GaitProblem(problem.biped, replace(problem.options, period=self.period))
        return Solution(_grounded(problem) if self.ground_rows else problem, self.x, self.info)


@dataclass(frozen=True)
class _Other:
    """An other start of :func:`_solve_from_starts`, solved with ``left`` iterations: what
    it is, the solve of its simpler problem (or of the guess on another path; None for a
    crouched guess), the solve from it (None if the simpler one took the whole budget) and
    that solve's budget."""

    what: str
    simpler: SolverInfo | None
    first: _Solved | None
    budget: int
    left: int

    @property
    def iterations(self) -> int:
        first = 0 if self.first is None else self.first.info.iterations
        return first + (0 if self.simpler is None else self.simpler.iterations)

    def same_path(self, left: int) -> bool:
        """Whether this start, solved with ``self.left`` iterations, takes the path it takes
        with ``left`` (:func:`_same_path`)."""
        return _same_path(self.iterations, self.left, left)


def _other_start(
    problem: GaitProblem,
    approach: Callable[[GaitProblem, int], _Start | None],
    left: int,
    warm_violation: float,
    spent: int,
    rowless: bool = False,
    scale: float = 1.0,
) -> _Other | None:
    """The solve from one other start of :func:`_solve_from_starts` with ``left`` iterations
    (``spent`` before it: the advice of one that does not converge is about the whole
    budget); a crouched guess's with the ground rows, and (``rowless``) without them too
    where none ends active (:func:`_rowless`); with ``scale``, a crouched guess's with the
    inequality rows scaled by it more (:func:`_path`). None if the approach gives no
    start."""
    start = approach(problem, left)
    if start is None:
        return None
    what, simpler, x = start
    used = 0 if simpler is None else simpler.info.iterations
    info = None if simpler is None else simpler.info
    if used >= left:
        return _Other(what, info, None, 0, left)
    target, budget = problem, left - used
    if simpler is None:  # a crouched guess
        target, budget = _grounded(_path(problem, scale)), min(budget, CROUCH_BUDGET)
        if scale != 1.0:
            what = f"{what} with the rows scaled by {scale:g}"
    first = _solve_from(target, x, budget, warm_violation, spent + used)
    if simpler is None and problem.lowest_ground_point(first.x)[1] > CONSTRAINT_TOL:
        # no ground row active: a KKT point without them too, and a gait that needs
        # none (a solve from it, more subsections or a free period, has none either)
        first = Solution(problem, first.x, first.info)
        if rowless and first.info.success:
            first = _rowless(problem, x, first, left - used, warm_violation, spent + used)
    return _Other(what, info, _Solved.of(first), budget, left)


def _rowless(
    problem: GaitProblem,
    x: np.ndarray,
    grounded: Solution,
    left: int,
    warm_violation: float,
    spent: int,
) -> Solution:
    """A crouched guess ``x`` solved without the ground rows too (``ROWLESS_CROUCH``), in at
    most ``CROUCH_BUDGET`` of the ``left`` iterations, its ``grounded`` solve having
    converged with none active: the lower of the two that converged above the ground, both
    solves' iterations counted."""
    used = grounded.info.iterations
    budget = min(CROUCH_BUDGET, left - used)
    if budget < 1:
        return grounded
    free = _solve_once(problem, x, budget, warm_violation, spent + used)
    above = above_ground(problem, free.x)
    lower = above and improves(*_kept(free), *_kept(grounded))
    kept = free if lower else grounded
    how = ("" if free.info.success else ", not converged") + ("" if above else ", below the ground")
    info = replace(
        kept.info,
        message=f"{kept.info.message}; the crouch solved without the ground rows too: "
        f"J = {free.J:.6g}{how} (with them {grounded.J:.6g}), in {free.info.iterations} "
        f"iterations (counted{', kept: the lower' if lower else ''})",
        iterations=used + free.info.iterations,
        seconds=grounded.info.seconds + free.info.seconds,
    )
    return Solution(problem, kept.x, info)


def _solve_from_starts(
    problem: GaitProblem, maxiter: int, warm_violation: float, workers: int | None
) -> Solution:
    """:func:`_solve_fixed` of a biped with extra masses or a free joint torque: from the
    initial guess, then with the budget left from each other start (near the optimum of
    :func:`_continued` in the extra masses and of :func:`_raised` weights; crouched guesses,
    :func:`_crouched`, with the ground rows and at most ``CROUCH_BUDGET`` iterations each,
    one also without them, :func:`_rowless`; then the optimum from the guess with the
    inequality rows scaled by ``OTHER_PATH``, :func:`_rescaled`, and the crouched guesses
    with them so: the same problem on another interior-point path), the lowest kept. The
    guess first: a small budget ends where the guess alone would.

    The starts are solved at once on ``workers`` forked processes (None: as many as
    there are free cores, :func:`~pinbiped.processes.free_cores`), each with the whole
    budget; a start whose
    budget in turn would have changed its path (:meth:`_Other.same_path`) is solved again
    with it, here. So the result, iterations and message are those of the solves in turn;
    its seconds are the wall time.
    """
    begin = time.perf_counter()
    free = bool(problem.options.free_joints.any())
    crouch = free and problem.options.lock_knee == "none"  # a crouch bends both knees
    crouches = CROUCH_HEIGHTS if crouch else ()
    approaches: list[tuple[Callable[[GaitProblem, int], _Start | None], bool, float]] = [
        *([(_continued, False, 1.0)] if problem.biped.extra_links else []),
        *([(_raised, False, 1.0)] if free else []),
        *((partial(_crouched, height=h), h == ROWLESS_CROUCH, 1.0) for h in crouches),
        (_rescaled, False, 1.0),
        *((partial(_crouched, height=h), False, OTHER_PATH) for h in crouches),
    ]

    def solve_guess() -> _Solved:
        return _Solved.of(_solve_from(problem, None, maxiter, warm_violation))

    tasks: list[Callable[[], _Solved | _Other | None]] = [
        solve_guess,
        *(
            partial(_other_start, problem, a, maxiter, warm_violation, 0, r, k)
            for a, r, k in approaches
        ),
    ]
    workers = free_cores() if workers is None else min(workers, free_cores())
    ahead = forked_map(tasks, workers) if workers > 1 else [None] * len(tasks)
    guessed = ahead[0] if isinstance(ahead[0], _Solved) else solve_guess()
    guess = guessed.on(problem)
    spent, solved, best = guess.info.iterations, [guess.info], guess
    ends: list[tuple[str, Solution, int]] = []  # the start, the solve from it, its budget
    out_of_budget = ""
    for (approach, rowless, scale), other in zip(approaches, ahead[1:], strict=True):
        if spent >= maxiter:
            out_of_budget = "; no budget was left for the other starts"
            break
        left = maxiter - spent
        if not (isinstance(other, _Other) and other.same_path(left)):
            other = _other_start(problem, approach, left, warm_violation, spent, rowless, scale)
        if other is None:
            continue
        if other.simpler is not None:
            spent += other.simpler.iterations
            solved.append(other.simpler)
        if other.first is None:
            out_of_budget = f"; the budget ran out in the solve of {other.what}"
            break
        first = other.first.on(problem)
        spent += first.info.iterations
        solved.append(first.info)
        near = other.what
        if other.simpler is not None:
            near = f"{'' if other.simpler.success else 'near '}the optimum of {other.what}"
        ends.append((near, first, other.budget))
        if improves(*_kept(first), *_kept(best)):
            best = first
    note = f"; solved from the initial guess (J = {guess.J:.6g})"
    for what, first, budget in ends:
        note += f" and from {what} (J = {first.J:.6g}"
        if not first.info.success:
            cut = first.info.iterations >= budget
            note += f", not converged in its {budget} iterations" if cut else ", not converged"
        note += ", kept, the lowest)" if first is best else ")"
    counts = (
        "iterations from the guess, then of each other start in turn: the solve of its simpler "
        "problem (or of the guess on another path; none for a crouched guess), then the solve "
        "from it"
    )
    combined = _combined(best, solved, f"{note}{out_of_budget}; {counts}")
    return replace(combined, info=replace(combined.info, seconds=time.perf_counter() - begin))


def _combined(best: Solution, solved: list[SolverInfo], note: str) -> Solution:
    """``best`` of several solves (``solved``: their infos), with their iterations and seconds
    summed, and ``note`` then each solve's iteration count appended to its message."""
    counts = ", ".join(str(s.iterations) for s in solved)
    info = replace(
        best.info,
        message=f"{best.info.message}{note}: {counts}",
        iterations=sum(s.iterations for s in solved),
        seconds=sum(s.seconds for s in solved),
    )
    return Solution(best.problem, best.x, info)


def _has_other_starts(problem: GaitProblem, objective: str | None = None) -> bool:
    """Whether the problem (with ``objective``, default its own) is solved from other starts
    than the initial guess too (by continuation in the biped's extra masses, from raised
    weights and crouched guesses, :func:`_solve_from_starts`):
    a torque objective at a fixed period on one subsection (the other default starts lead
    there), without physical limits."""
    opt = problem.options
    return bool(
        (problem.biped.extra_links or opt.free_joints.any())
        and (objective or opt.objective) == "torque"
        and opt.period_bounds is None
        and opt.segments == 1
        and not problem.physical.n_rows
    )


def _unsolved(problem: GaitProblem, x: np.ndarray, simpler: Solution, what: str) -> Solution:
    """The start of a solve whose whole budget its own solve (of ``what``) took."""
    info = replace(
        simpler.info,
        success=False,
        status=0,
        message=(
            f"the iteration limit was reached in the solve of its start ({what}), "
            f"which is returned; try --max-iterations {2 * simpler.info.iterations}"
        ),
    )
    return Solution(problem, x, info)


def _grounded(problem: GaitProblem) -> GaitProblem:
    """The problem with the stance knee, the hip and the swing knee held above the ground
    (``GaitOptions.ground_rows``)."""
    return GaitProblem(problem.biped, replace(problem.options, ground_rows=True))


def above_ground(problem: GaitProblem, x: np.ndarray) -> bool:
    """Whether x's gait has the stance knee, the hip and the swing knee above the ground at
    the check times, to ``CONSTRAINT_TOL`` (whether or not ``problem`` has the ground rows)."""
    return problem.lowest_ground_point(x)[1] >= -CONSTRAINT_TOL


def _kept(solution: Solution) -> tuple[bool, float]:
    """A solution as :func:`improves` compares it: converged, and its minimised objective."""
    return solution.info.success, solution.objective


def _solve_from(
    problem: GaitProblem,
    x0: np.ndarray | None,
    maxiter: int,
    warm_violation: float,
    spent: int = 0,
) -> Solution:
    """One solve from ``x0`` (default: the initial guess), :func:`_solve_once`; if its gait
    has the stance knee, the hip or the swing knee below the ground at a check time, the
    solve from ``x0`` again with them held above it (``GaitOptions.ground_rows``) with the
    budget left, both counted.

    Of the default solves only a zero weight has let an optimum do so (a 5 kg hip mass with
    a free ankle torque, continued in the mass, crouched with its knee 0.41 m below the
    ground at J = 0.0041); from a far start, as a random restart's, any model can (Table 1
    from the guess with its stance shank turned by 3.1 rad: J = 0.199, the knee 0.45 m
    below).
    The rows are left out of the other solves (but a crouched guess's, :func:`_solve_from_starts`),
    so their path is the same as without them.
    In every solve, on the 152 cases of benchmarks/bench_options.py, they changed the path:
    the same J on 144, higher on 7 (the lumped Bolt at 1 s 4 times, the lumped human's
    0.7 m step by 8 %), lower on 1, in as many iterations; in every solve of the 14 with a
    free joint torque, 22 % fewer iterations, J higher on 1 (Bolt, weights 1 1 1 0).
    """
    solution = _solve_once(problem, x0, maxiter, warm_violation, spent)
    if problem.options.ground_rows or above_ground(solution.problem, solution.x):
        return solution
    what, low = solution.problem.lowest_ground_point(solution.x)
    found = f"the solve without the ground rows ended with the {what} {-low:.3g} m below the ground"
    used = solution.info.iterations
    if used >= maxiter:
        message = f"{found}, and no budget was left to solve with them; try --max-iterations"
        info = replace(  # not trust-constr's status 3 either: the problem is not solved
            solution.info, success=False, status=0, message=f"{message} {2 * (spent + maxiter)}"
        )
        return Solution(solution.problem, solution.x, info)
    again = _solve_once(_grounded(problem), x0, maxiter - used, warm_violation, spent + used)
    info = replace(
        again.info,
        message=f"{again.info.message}; a solve with the ground rows, as {found} "
        f"(in {used} iterations, counted)",
        iterations=used + again.info.iterations,
        seconds=solution.info.seconds + again.info.seconds,
    )
    return Solution(again.problem, again.x, info)


def _solve_once(
    problem: GaitProblem,
    x0: np.ndarray | None,
    maxiter: int,
    warm_violation: float,
    spent: int = 0,
) -> Solution:
    """One solve from ``x0`` (default: the initial guess). A start that meets the
    equalities and violates no inequality by more than ``warm_violation`` is polished on
    the rows it holds with equality (or violates) first. ``spent``: iterations of the
    whole solve before this one (its advice is about the whole budget)."""
    opt = problem.options
    nlp: _Problem = problem
    if opt.period_bounds is not None:
        nlp = FreePeriodProblem(problem)
    elif opt.objective != "torque":
        nlp = WorkProblem(problem, x0)  # |p| as an epigraph: a smooth program
    if x0 is None:
        x0 = nlp.initial_guess()
    x0 = np.asarray(x0, dtype=float)
    if len(x0) == problem.n_x and isinstance(nlp, FreePeriodProblem):
        x0 = np.append(x0, 0.0)  # a fixed-period start for a free period: σ = ln(T / T0) = 0
    if len(x0) == problem.n_x and isinstance(nlp, WorkProblem):
        x0 = nlp.lift(x0)
    start = time.perf_counter()
    problem.forget()  # the same solve, the same path
    cons = Constraints(nlp, x0)
    iterations, active, warm = 0, None, None
    feasible = np.abs(cons.equality(x0)).max(initial=0.0) < WARM_VIOLATION
    if not isinstance(nlp, WorkProblem) and feasible and cons.violation(x0) < warm_violation:
        # A feasible start (a neighbour's optimum, a solution): first the polish on the rows
        # it holds with equality. trust-constr's interior point starts every slack at >= 1,
        # which pushes such a start off its active set (a human optimum of J = 331.93 ended
        # at 337.82 that way).
        slack = np.maximum(cons.inequality(x0), 0.0)
        holds = np.flatnonzero(slack < WARM_VIOLATION)
        rounds = WARM_ROUNDS if warm_violation <= WARM_VIOLATION else EXCHANGE_ROUNDS
        warm, iterations = _polished(nlp, cons, x0, slack, maxiter - 1, rounds, holds)
    if warm is not None:
        res, active = warm, warm.active
    else:
        runs = WORK_RUNS if isinstance(nlp, WorkProblem) else RUNS
        res, active, iterations = _stages(nlp, cons, x0, maxiter, runs, iterations)
    x = np.asarray(res.x)[: problem.n_x + isinstance(nlp, FreePeriodProblem)]
    if isinstance(nlp, FreePeriodProblem):
        problem, x = nlp.at(nlp.period(x)), x[:-1]
    seconds = time.perf_counter() - start
    message = str(res.message)
    if res.status == 0:  # scipy says "function evaluations" for its iteration limit
        message = "the iteration limit of the run was reached"
    if res.status == 4:  # scipy: "Constraint violation exceeds 'gtol'", which is 0 here
        message = "trust-constr stopped on its own xtol or gtol test"
    if res.status == _CONVERGED:
        message = (
            f"optimality < {OPTIMALITY_TOL:g} max(1, J), constraint violation < "
            f"{STOP_VIOLATION:g} and barrier parameter < {BARRIER_TOL:g}"
        )
        if active is not None:
            message = (
                f"optimality < max({OPTIMALITY_TOL:g} max(1, J), "
                f"{POLISH_ROUNDING:g} sqrt(eps J)) and constraint violation < "
                f"{STOP_VIOLATION:g} on the active set ({len(active)} of "
                f"{cons.n_ineq} inequalities, confirmed: multipliers' signs, the rest feasible)"
            )
    if _accepted(res) and res.status != _CONVERGED:
        message = (
            f"{message} at a KKT point: optimality < max({OPTIMALITY_TOL:g} max(1, J), "
            f"{POLISH_ROUNDING:g} sqrt(eps J)), constraint violation < {STOP_VIOLATION:g}, "
            f"barrier parameter < {BARRIER_TOL:g}"
        )
    if not _accepted(res):
        advice = _advice(problem.options, res, spent + iterations, spent + maxiter)
        message = f"{message}; {advice}"
    if opt.row_scale != 1.0:
        message += f"; inequality rows scaled by {opt.row_scale:g} for trust-constr (row_scale)"
    info = SolverInfo(
        method=METHOD,
        success=_accepted(res),
        status=int(res.status),
        message=message,
        iterations=iterations,
        seconds=seconds,
        constraint_violation=float(res.constr_violation),
        optimality=float(res.optimality),
    )
    return Solution(problem, x, _unwound(problem, x, info))


def _unwound(problem: GaitProblem, x: np.ndarray, info: SolverInfo) -> SolverInfo:
    """``info``, not converged if a knee at a check time is flexed past a full turn.

    The flexion rows θ2 - θ1 <= 0, θ3 - θ4 <= 0
    (:meth:`~pinbiped.problem.GaitProblem.knee_flexion`) keep a knee from passing straight
    at 0; being linear, they do not at -2π, where a knee folded through its thigh is
    straight again. So knee flexion is in [-2π, 0], checked here rather than held by a row
    (only a solve that has turned a knee a full circle meets the bound: none of the 152
    default solves of benchmarks/bench_options.py does). From the
    4th random start of benchmarks/bench_restarts.py the rods' cost of transport ended
    with both knees at -2π - 0.04 to -2π + 0.07 at the check times (the same
    configurations as -0.04 to 0.07: hyperextended), 5.5 % below the default's optimum.
    """
    least = problem.least_flexion(x)
    if least >= -FULL_TURN - CONSTRAINT_TOL:
        return info
    return replace(
        info,
        success=False,
        message=(
            f"{info.message}; but a knee is flexed past a full turn (flexion {least:.4g} rad "
            "< -2π at a check time): folded through its thigh and on past straight, which "
            "the linear flexion rows do not see; not a gait of the problem: try another "
            "start, or --knee-range pi"
        ),
    )  # constraint_violation stays the rows' (not one of physical rows for _infeasible)


def _stages(
    nlp: Any, cons: Constraints, x0: np.ndarray, maxiter: int, runs: tuple, iterations: int = 0
) -> tuple[Any, np.ndarray | None, int]:
    """The interior-point runs of ``runs`` from x0 until one is accepted (see
    :func:`solve_problem`), each started again where it crawls (``RESTARTS``), ``iterations``
    spent before: the last run, its confirmed active set, the iterations in all."""
    here, active, res = x0, None, None
    for restart, floor, budget, begin in runs:
        start, used = x0 if restart else here, 0
        for again in range(RESTARTS + 1):
            if iterations >= maxiter or used >= budget:
                break
            scaled = _Scaled(nlp, cons, start, floor)
            left = maxiter - iterations
            res, active, spent = _attempt(
                nlp, cons, scaled, budget - used, begin, left, again < RESTARTS
            )
            iterations, used = iterations + spent, used + spent
            here = start = np.asarray(res.x)
            if not res.crawled:
                break
        if res is not None and _accepted(res):
            break
    return res, active, iterations


def least_violation(problem: GaitProblem, x0: np.ndarray, maxiter: int = MAX_ITERATIONS) -> Any:
    """The smallest uniform violation r of the physical rows found from x0
    (:class:`pinbiped.elastic.ElasticProblem`), with its last trust-constr run (``.x`` =
    (x, r); ``.nit``: the iterations of all its runs and polishes)."""
    nlp = ElasticProblem(problem, x0)
    y0 = nlp.initial_guess()
    cons = Constraints(nlp, y0)
    res, _, iterations = _stages(nlp, cons, y0, maxiter, RUNS)
    res.nit = iterations
    return res


def _solve_continuous(
    problem: GaitProblem, x0: np.ndarray | None, maxiter: int, workers: int | None
) -> Solution:
    """:func:`solve_problem` with the constraints held over the whole swing
    (:mod:`pinbiped.continuous`): solves with the rows' low interior minima added as
    check times, each from the last optimum, until none is below the tolerances."""
    inner, iterations, seconds, rounds = problem, 0, 0.0, 0
    while True:
        warm = WARM_VIOLATION if x0 is None or not rounds else EXCHANGE_VIOLATION
        solution = _solve_fixed(inner, x0, maxiter, warm, workers)  # each round a solve
        iterations += solution.info.iterations
        seconds += solution.info.seconds
        nxt, added = with_minima(solution.problem, solution.x)
        if not added or not solution.info.success or rounds == MAX_ROUNDS:
            break
        inner, x0, rounds = nxt, solution.x, rounds + 1
    low = lowest(solution.problem, solution.x)
    what = ", ".join(
        f"{'toe height' if k == 'toe' else 'physical row'} {v:.1e}{' m' if k == 'toe' else ''}"
        for k, v in low.items()
        if k == "physical" or problem.options.continuous_clearance
    )
    note = (
        f"held over the whole swing: {len(solution.problem.options.extra_times)} interior "
        f"minima added as check times in {rounds} re-solve(s); lowest interior {what}"
    )
    if added:
        note += f" (after {rounds} re-solves still below the tolerances); try " + (
            "--clearance off (straight legs cannot clear the ground early in the swing)"
            if problem.options.lock_knee == "both"
            else "--clearance on (the check times only), another --period or --segments 2"
        )
    info = replace(
        solution.info,
        success=solution.info.success and not added,
        message=f"{solution.info.message}; {note}",
        iterations=iterations,
        seconds=seconds,
    )
    return Solution(solution.problem, solution.x, info)


def _default_start(problem: GaitProblem, maxiter: int) -> tuple[str, Solution, np.ndarray] | None:
    """The start of a solve given none: the optimum of a simpler problem that leads to the
    problem's own (what it is, its solve, the start in the problem's x), or None for the
    problem's ``initial_guess()``."""
    opt = problem.options
    if opt.objective != "torque":
        # The work objectives are flat along torque-free motions and non-smooth where a
        # joint's power changes sign: start them from the torque optimum.
        what, simpler = "the torque objective", replace(opt, objective="torque")
    elif opt.period_bounds is not None and not problem.physical.n_rows:
        # A free period from the optimum at its start period: on the 7 free-period cases of
        # benchmarks/bench_options.py the lowest J any start found (from the initial guess
        # Table 1's in 0.3-1.2 s ended 72 % higher, where only two random restarts found
        # the lower), in 1978 iterations instead of 2134 from the guess, both solves counted.
        # Not with physical limits, which can bind hard at the start period and not at the
        # free optimum: Table 1 with --torque-limit 0.8 took 1537 iterations so, 104 from
        # the guess, to the same J.
        what, simpler = f"the fixed period T = {opt.period:g} s", replace(opt, period_bounds=None)
    elif opt.segments > 1 and opt.period_bounds is None:
        # From the optimum on M / p subsections, p the least prime factor of M (4 from 2,
        # 2 and 3 from 1): the finest coarser space that the finer one contains (its knots
        # are among M's, and a septic is C∞), so the start has its J and J never rises
        # along 1, 2, 4. From one subsection the lumped human's 4 ended at J = 1078.16,
        # above its 2's 1037.63; from 2, at 1013.77, the lowest 4 random restarts found.
        # The 4 subsections of benchmarks/bench_options.py's other 6 models: the same J,
        # in 1374 iterations instead of 1024.
        m = opt.segments
        coarser = m // next(p for p in range(2, m + 1) if m % p == 0)
        what = "one subsection" if coarser == 1 else f"{coarser} subsections"
        simpler = replace(opt, segments=coarser)
    else:
        return None
    solution = solve_problem(GaitProblem(problem.biped, simpler), None, maxiter)
    x = _refined(solution, problem) if simpler.segments != opt.segments else solution.x
    return what, solution, x


def _continued(problem: GaitProblem, maxiter: int) -> _Start | None:
    """Near the optimum with the biped's extra masses (a hip mass, a lumped trunk) at each
    of ``EXTRA_MASS_STEPS`` of their own in turn (:func:`_approached`), the first from the
    initial guess, in at most ``maxiter`` iterations: what it is, its runs (summed), its x.
    None without extra masses or a budget, or if a lighter model is not the same biped
    lighter (extra links that are parts of one leg: scaled, the legs are no mirror images,
    refused or made so)."""
    if maxiter < 1 or not problem.biped.extra_links:
        return None
    biped = problem.biped
    try:
        bipeds = [biped.with_extra_masses(f) for f in EXTRA_MASS_STEPS]
    except ModelError:
        return None
    if any(len(b.adjustments) != len(biped.adjustments) for b in bipeds):
        return None
    x: np.ndarray | None = None
    iterations, seconds, solution = 0, 0.0, None
    done: list[float] = []
    # At the check times alone (a clearance held over the whole swing would solve every
    # lighter model in rounds, each round with a budget of its own).
    options = replace(problem.options, continuous_clearance=False)
    for fraction, lighter_biped in zip(EXTRA_MASS_STEPS, bipeds, strict=True):
        lighter = GaitProblem(lighter_biped, options)
        start = lighter.initial_guess() if x is None else x
        solution = _approached(lighter, start, maxiter - iterations)
        iterations += solution.info.iterations
        seconds += solution.info.seconds
        x, done = solution.x, [*done, fraction]
        if iterations >= maxiter:
            break
    assert solution is not None and x is not None  # EXTRA_MASS_STEPS is not empty
    steps = " then ".join(f"{f:g}" for f in done)
    info = replace(solution.info, iterations=iterations, seconds=seconds)
    what = f"the model with its extra masses times {steps}"
    return what, replace(solution, info=info), x


def _raised(problem: GaitProblem, maxiter: int) -> _Start | None:
    """Near the optimum with each weight of zero (a free torque, ``GaitOptions.free_joints``)
    raised to the mean of the others, from the initial guess (:func:`_approached`), in at
    most ``maxiter`` iterations: what it is, its run, its x. None if no weight is zero or
    without a budget.

    On the 21 weights cases of benchmarks/bench_options.py (14 with a zero weight): J lower
    on 4, by 23-74 % (the rods and Bolt with weights 1 1 1 0 and 0 1 1 1; none of
    --restarts 4 found Bolt's), higher on none, in 7884 iterations instead of 4857."""
    free = problem.options.free_joints
    if not free.any() or maxiter < 1:
        return None
    opt = problem.options
    positive = opt.effective_weights[opt.effective_weights > 0.0]
    a, b, c, d = np.where(free, positive.mean(), opt.weights).tolist()
    raised = (a, b, c, d)
    options = replace(opt, weights=raised, continuous_clearance=False)
    weighted = GaitProblem(problem.biped, options)
    solution = _approached(weighted, weighted.initial_guess(), maxiter)
    what = f"the weights {' '.join(f'{v:g}' for v in raised)}"
    return what, solution, solution.x


def _rows_scaled(options: GaitOptions, scale: float) -> GaitOptions:
    """The options with the inequality rows scaled by ``scale`` more for trust-constr
    (``GaitOptions.row_scale``): the same problem, another interior-point path."""
    return replace(options, row_scale=scale * options.row_scale)


def _path(problem: GaitProblem, scale: float) -> GaitProblem:
    """The problem on the path of :func:`_rows_scaled` (itself for a ``scale`` of 1)."""
    if scale == 1.0:
        return problem
    return GaitProblem(problem.biped, _rows_scaled(problem.options, scale))


def _rescaled(problem: GaitProblem, maxiter: int) -> _Start | None:
    """The optimum from the initial guess with the inequality rows scaled by ``OTHER_PATH``
    (:func:`_path`): what it is, its solve, its x."""
    if maxiter < 1:
        return None
    solution = _solve_from(_path(problem, OTHER_PATH), None, maxiter, WARM_VIOLATION)
    what = f"the initial guess with the rows scaled by {OTHER_PATH:g}"
    return what, solution, solution.x


def _crouched(problem: GaitProblem, maxiter: int, height: float) -> _Start:
    """The initial guess crouched to a hip ``height`` [-] of its straight-legged height
    (:meth:`~pinbiped.problem.GaitProblem.initial_guess`): what it is, no solve, its x."""
    del maxiter  # a start without a solve of its own
    what = f"the initial guess crouched to {height:g} of its hip height"
    return what, None, problem.initial_guess(height)


def _approached(problem: GaitProblem, x0: np.ndarray, maxiter: int) -> Solution:
    """A start near the problem's optimum: the first interior-point run of ``RUNS`` from
    x0, ended once its barrier parameter is below ``CONTINUATION_BARRIER`` (or at its
    budget), unpolished. Not a KKT point: ``info.success`` is False."""
    _, floor, budget, begin = RUNS[0]
    start = time.perf_counter()
    problem.forget()  # the same solve, the same path
    cons = Constraints(problem, x0)
    scaled = _Scaled(problem, cons, x0, floor)
    run = _trust_constr(scaled, min(budget, maxiter), begin, handover=CONTINUATION_BARRIER)
    reached = "fell below" if run.ready else "did not fall below"
    info = SolverInfo(
        method=METHOD,
        success=False,
        status=int(run.status),
        message=f"a start: the barrier parameter {reached} {CONTINUATION_BARRIER:g}",
        iterations=int(run.nit),
        seconds=time.perf_counter() - start,
        constraint_violation=float(run.constr_violation),
        optimality=float(run.optimality),
    )
    return Solution(problem, np.asarray(run.x), info)


def _refined(coarse: Solution, fine: GaitProblem) -> np.ndarray:
    """The coarse solution's trajectory as a decision vector of the finer problem."""
    c, t = coarse.problem, fine.basis.knot_times
    coef = c.coefficients(coarse.x)
    knots = np.stack([c.basis.evaluate(coef, t, d) for d in range(4)], axis=1)
    return fine.x_from_knots(knots)


def _advice(options: GaitOptions, res: Any, iterations: int, maxiter: int) -> str:
    """Why a run is not accepted, and what to change."""
    why = []
    if iterations >= maxiter:
        why.append(f"stopped at the iteration limit ({maxiter})")
    if res.constr_violation > CONSTRAINT_TOL:
        why.append(f"constraint violation {res.constr_violation:.1e} > {CONSTRAINT_TOL:g}")
    accept = _kkt_tol(res.fun)
    if res.optimality > accept:
        why.append(f"optimality {res.optimality:.1e} > {accept:.1e}")
    barrier = res.get("barrier_parameter")
    if barrier is not None and barrier >= BARRIER_TOL:
        why.append(f"barrier parameter {barrier:.1e} >= {BARRIER_TOL:g}")
    if res.status in _OWN_STOPS and not why:
        why.append(f"trust-constr's own stopping test (status {res.status}) short of a KKT point")
    tips = []
    if options.lock_knee == "both" and options.clearance:
        tips.append("--clearance off (straight legs cannot clear the ground early in the swing)")
    if iterations >= maxiter:
        tips.append(f"--max-iterations {2 * maxiter}")
    tips += [
        "a sweep over nearby periods (--period A:B:STEP starts each from its neighbours)",
        "--segments 2",
    ]
    if res.constr_violation > CONSTRAINT_TOL:
        tips.append("a shorter --step-length or another --period (the step may be infeasible)")
    return f"{', '.join(why) or 'not accepted'}; try {'; or '.join(tips)}"


def improves(new_ok: bool, new_j: float, old_ok: bool, old_j: float) -> bool:
    """Whether a converged optimum replaces the one kept: the first to converge, or a lower
    minimised objective (J, work or cost of transport)."""
    return new_ok and (not old_ok or new_j < old_j * (1 - IMPROVEMENT))


def _solve_start(
    urdf: str, options: GaitOptions, x0: np.ndarray | None, maxiter: int, tolerances: Tolerances
) -> Solution:
    """One solve in a worker process (the URDF loaded there)."""
    return solve_problem(GaitProblem(Biped.from_urdf(urdf, tolerances), options), x0, maxiter)


def solve_best(
    problem: GaitProblem,
    urdf: str,
    restarts: int,
    workers: int = 1,
    maxiter: int = MAX_ITERATIONS,
) -> tuple[Solution, list[tuple[str, float, bool]]]:
    """The lowest objective that converged from the default start and ``restarts`` more
    (a later start replaces the one kept only if lower by ``IMPROVEMENT`` relative).

    The first ``len(PATH_SCALES)`` of them are the default solve with the inequality rows
    scaled by each of ``PATH_SCALES`` (times the problem's ``row_scale``: the same problem on
    another interior-point path), the rest
    :meth:`~pinbiped.problem.GaitProblem.random_starts` (seeded: the same in every run).
    With ``workers`` > 1 they are solved on local processes, each loading ``problem``'s model
    from ``urdf``. Returns the best solution (or, if none converged, the default start's)
    and (start, minimised objective, converged) of every start.
    """
    if restarts < 0:
        raise InputError(f"restarts must be >= 0, got {restarts}")
    paths = [_rows_scaled(problem.options, k) for k in PATH_SCALES[:restarts]]
    randoms = problem.random_starts(restarts - len(paths))
    starts: list[tuple[str, GaitOptions, np.ndarray | None]] = [
        ("default", problem.options, None),
        *((f"row scale {o.row_scale:g}", o, None) for o in paths),
        *((f"restart {k + 1}", problem.options, x) for k, x in enumerate(randoms)),
    ]
    if workers > 1 and len(starts) > 1:
        tolerances = problem.biped.tolerances
        jobs = [(urdf, options, x0, maxiter, tolerances) for _, options, x0 in starts]
        with process_pool(min(workers, len(jobs))) as pool:
            try:
                solutions = list(pool.map(_solve_start, *zip(*jobs, strict=True)))
            except BrokenExecutor:
                raise ExecutorError(
                    "a worker process died (killed, or out of memory) during the restarts"
                ) from None
    else:
        solutions = [
            solve_problem(
                problem if o is problem.options else GaitProblem(problem.biped, o), x0, maxiter
            )
            for _, o, x0 in starts
        ]
    labels = [label for label, _, _ in starts]
    report = [(lb, s.objective, s.info.success) for lb, s in zip(labels, solutions, strict=True)]
    best = solutions[0]
    for s in solutions[1:]:
        if improves(s.info.success, s.objective, best.info.success, best.objective):
            best = s
    return best, report


def solve(
    biped: Biped | str | Path | None = None, options: GaitOptions | None = None, **kwargs: object
) -> Solution:
    """Solve the gait problem for a biped (object or URDF path; default Table 1).

    Keyword arguments are :class:`~pinbiped.problem.GaitOptions` fields, e.g. ``period=0.5``;
    with ``options`` too, they replace those fields of ``options``.

    Args:
        biped: A :class:`~pinbiped.model.Biped`, or the path of its URDF (default: the
            shipped Table 1 model, ``shipped_urdf()``).
        options: The problem (default: the benchmark, ``GaitOptions()``).

    Returns:
        The :class:`Solution`. A solve that does not converge is returned too, with
        ``info.success`` False and ``info.message`` saying why and what to try: only
        bad input raises.

    Raises:
        InputError: a keyword that is not a field of GaitOptions, or a value out of range.

    Example:
        The paper's benchmark (T = 0.6 s, step 0.35 m), knees free and with the stance
        knee locked (the paper's "without knee flexion"):

        >>> import pinbiped
        >>> sol = pinbiped.solve(period=0.6)
        >>> sol.info.success, round(sol.J, 6)  # J [N² m² s]
        (True, 0.602883)
        >>> round(pinbiped.solve(period=0.6, lock_knee="stance").J, 6)
        0.909648
    """
    if biped is None:
        biped = shipped_urdf()
    if not isinstance(biped, Biped):
        biped = Biped.from_urdf(biped)
    unknown = sorted(set(kwargs) - {f.name for f in fields(GaitOptions)})
    if unknown:
        raise InputError(
            f"solve() has no option {', '.join(unknown)}: the options are GaitOptions' fields"
        )
    base = GaitOptions() if options is None else options
    options = replace(base, **kwargs)  # type: ignore[arg-type]
    return solve_problem(GaitProblem(biped, options))
