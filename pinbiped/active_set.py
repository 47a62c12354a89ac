"""A problem's constraints as one set, and the active set of a solution.

trust-constr's interior-point method carries a barrier μ Σ ln s over the
inequalities and has to drive μ down by factors of 5 to remove its bias,
each reduction costing iterations. Once the inequalities that hold with
equality (the active set) are clear, the rest is an equality-constrained
problem without slack variables: :class:`Constraints` states both forms, and
:func:`guess_active` / :func:`check_active` pick and confirm the set.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

__all__ = [
    "ACTIVE_RATIO",
    "ConstrainedProblem",
    "Constraints",
    "activity",
    "check_active",
    "guess_active",
]

# An inequality with slack s and multiplier λ is taken as active if s < ACTIVE_RATIO λ,
# λ the multiplier of the solver's scaled objective J / J(x0) (pinbiped.solver._Scaled):
# on the central path s λ = μ in those units whatever the size of J. The ranges of the
# active and the inactive rows overlap off the benchmark (rods at T = 0.65 s: active rows
# up to 5.9e-2, inactive from 0.19), and check_active corrects a guess one row per
# polish; 1e-2 took 851 iterations on the 13 cases of tests/test_solver_cases.py and the
# benchmark table against 921 for 3e-3 (rods at 0.65 s: 142 against 195), and 23138
# against 22876 on the 152 of benchmarks/bench_options.py.
#: An inequality is taken as active if its slack is below this times its multiplier [-].
ACTIVE_RATIO = 1e-2


class ConstrainedProblem(Protocol):
    """What :class:`Constraints` reads from a gait problem."""

    n_x: int

    def equality(self, x: np.ndarray) -> np.ndarray:
        """The nonlinear equalities h(x) = 0 (the impact and the touchdown)."""
        ...

    def equality_jacobian(self, x: np.ndarray) -> np.ndarray:
        """∂h/∂x, (rows, n_x)."""
        ...

    def equality_hessian(self, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Σ_k v_k ∇²h_k(x), (n_x, n_x)."""
        ...

    def inequality(self, x: np.ndarray) -> np.ndarray:
        """The nonlinear inequalities g(x) >= 0 (height rows, physical rows)."""
        ...

    def inequality_jacobian(self, x: np.ndarray) -> np.ndarray:
        """∂g/∂x, (rows, n_x)."""
        ...

    def inequality_hessian(self, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Σ_k v_k ∇²g_k(x), (n_x, n_x)."""
        ...

    def linear_constraints(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Linear rows as (A, lower, upper): lower <= A x <= upper."""
        ...


class Constraints:
    """Equalities h(x) = 0 and inequalities g(x) >= 0 of a gait problem.

    h: the problem's nonlinear equalities, then linear rows with equal
    bounds. g: the problem's nonlinear inequalities (height rows [m]: toe
    clearance if on, ground rows if on; physical limits, a work objective's power
    rows), then every finite bound of the linear rows (knee flexion [rad], period
    bounds) as a x + c >= 0.
    """

    def __init__(self, problem: ConstrainedProblem, x: np.ndarray) -> None:
        self.problem = problem
        eq_rows, eq_offs, rows, offs = [], [], [], []
        for a, lower, upper in problem.linear_constraints():
            equal = lower == upper
            eq_rows.append(a[equal])
            eq_offs.append(-upper[equal])
            for sign, bound in ((-1.0, upper), (1.0, lower)):
                keep = np.isfinite(bound) & ~equal
                rows.append(sign * a[keep])
                offs.append(-sign * bound[keep])
        self._a_eq, self._c_eq = _stacked(eq_rows, eq_offs, problem.n_x)
        self._a, self._c = _stacked(rows, offs, problem.n_x)
        self.n_clearance = len(problem.inequality(x))
        self.n_eq = len(problem.equality(x)) + len(self._c_eq)
        self.n_ineq = self.n_clearance + len(self._c)

    def equality(self, x: np.ndarray) -> np.ndarray:
        """h(x) [m, rad/s, rad]."""
        return np.concatenate([self.problem.equality(x), self._a_eq @ x + self._c_eq])

    def equality_jacobian(self, x: np.ndarray) -> np.ndarray:
        """∂c/∂x of :meth:`equality`: the problem's rows, then the active linear rows."""
        return np.vstack([self.problem.equality_jacobian(x), self._a_eq])

    def inequality(self, x: np.ndarray) -> np.ndarray:
        """g(x) [m, rad]; >= 0 where feasible."""
        linear = self._a @ x + self._c
        if not self.n_clearance:
            return np.asarray(linear)
        return np.concatenate([self.problem.inequality(x), linear])

    def inequality_jacobian(self, x: np.ndarray) -> np.ndarray:
        """∂g/∂x of :meth:`inequality`: the nonlinear rows, then the linear ones."""
        if not self.n_clearance:
            return self._a
        return np.vstack([self.problem.inequality_jacobian(x), self._a])

    def hessian(self, x: np.ndarray, v_eq: np.ndarray, v_ineq: np.ndarray) -> np.ndarray:
        """Σ v_eq ∇²h + Σ v_ineq ∇²g (the linear rows have none)."""
        n = len(v_eq) - len(self._c_eq)
        h = self.problem.equality_hessian(x, v_eq[:n])
        if self.n_clearance:
            h = h + self.problem.inequality_hessian(x, v_ineq[: self.n_clearance])
        return np.asarray(h)

    def violation(self, x: np.ndarray) -> float:
        """Largest violation of any constraint [m, rad/s, rad]."""
        worst = np.concatenate([np.abs(self.equality(x)), -self.inequality(x), [0.0]])
        return float(worst.max())


def _stacked(
    rows: list[np.ndarray], offs: list[np.ndarray], n_x: int
) -> tuple[np.ndarray, np.ndarray]:
    if not rows:
        return np.zeros((0, n_x)), np.zeros(0)
    return np.vstack(rows), np.concatenate(offs)


def activity(slack: np.ndarray, multipliers: np.ndarray) -> np.ndarray:
    """s / |λ| of each inequality at an interior point: the smaller, the more surely active."""
    with np.errstate(over="ignore"):  # a row far from active over a vanishing λ: inf
        return np.asarray(slack / np.maximum(np.abs(multipliers), np.finfo(float).tiny))


def guess_active(ratio: np.ndarray) -> np.ndarray:
    """Indices of the inequalities with :func:`activity` below ``ACTIVE_RATIO``."""
    return np.flatnonzero(ratio < ACTIVE_RATIO)


def check_active(
    active: np.ndarray,
    slack: np.ndarray,
    multipliers: np.ndarray,
    ratio: np.ndarray,
    feasibility_tol: float,
    sign_tol: float,
) -> tuple[np.ndarray, bool]:
    """The active set corrected after a solve on ``active``, and whether it was right.

    ``multipliers``: those of the rows in ``active`` (trust-constr's sign: a
    row g_i = 0 that pushes the solution outward, as an active g_i >= 0
    must, has v_i <= 0). ``ratio``: :func:`activity` at the interior point
    the guess came from. One row changes per call, as in a primal active-set
    method, and the interior point's evidence picks it: of the inactive rows
    with g_i < -``feasibility_tol``, the one with the smallest ratio joins
    (a missing clearance row leaves its neighbours violated too, the most
    violated often being a neighbour); only when none is violated, of the
    rows with v_i > ``sign_tol``, the one with the largest ratio leaves (a
    wrong row distorts the others' multipliers, so the largest v_i may be a
    right one).
    """
    inactive = np.setdiff1d(np.arange(len(slack)), active)
    violated = inactive[slack[inactive] < -feasibility_tol]
    if len(violated):
        return np.union1d(active, violated[np.argmin(ratio[violated])]), False
    wrong = np.flatnonzero(multipliers > sign_tol)
    if len(wrong):
        return np.delete(active, wrong[np.argmax(ratio[active[wrong]])]), False
    return active, True
