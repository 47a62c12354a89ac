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

__all__ = ["ACTIVE_RATIO", "Constraints", "check_active", "guess_active"]

# An inequality with slack s and multiplier λ is taken as active if s < ACTIVE_RATIO λ.
# On the central path s λ = μ; at μ ~ 1e-8 the benchmark cases give s/λ <= 1.2e-4 for
# the active rows and >= 5.9e-2 for the others.
ACTIVE_RATIO = 3e-3


class ConstrainedProblem(Protocol):
    """What :class:`Constraints` reads from a gait problem."""

    n_x: int

    def equality(self, x: np.ndarray) -> np.ndarray: ...
    def equality_jacobian(self, x: np.ndarray) -> np.ndarray: ...
    def equality_hessian(self, x: np.ndarray, v: np.ndarray) -> np.ndarray: ...
    def clearance(self, x: np.ndarray) -> np.ndarray: ...
    def clearance_jacobian(self, x: np.ndarray) -> np.ndarray: ...
    def clearance_hessian(self, x: np.ndarray, v: np.ndarray) -> np.ndarray: ...
    def linear_constraints(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]: ...


class Constraints:
    """Equalities h(x) = 0 and inequalities g(x) >= 0 of a gait problem.

    h: the problem's nonlinear equalities, then linear rows with equal
    bounds. g: the toe clearance [m] (if enabled), then every finite bound
    of the linear rows (knee flexion [rad], period bounds) as a x + c >= 0.
    """

    def __init__(self, problem: ConstrainedProblem, x: np.ndarray, clearance: bool) -> None:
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
        self.n_clearance = len(problem.clearance(x)) if clearance else 0
        self.n_eq = len(problem.equality(x)) + len(self._c_eq)
        self.n_ineq = self.n_clearance + len(self._c)

    def equality(self, x: np.ndarray) -> np.ndarray:
        """h(x) [m, rad/s, rad]."""
        return np.concatenate([self.problem.equality(x), self._a_eq @ x + self._c_eq])

    def equality_jacobian(self, x: np.ndarray) -> np.ndarray:
        return np.vstack([self.problem.equality_jacobian(x), self._a_eq])

    def inequality(self, x: np.ndarray) -> np.ndarray:
        """g(x) [m, rad]; >= 0 where feasible."""
        linear = self._a @ x + self._c
        if not self.n_clearance:
            return np.asarray(linear)
        return np.concatenate([self.problem.clearance(x), linear])

    def inequality_jacobian(self, x: np.ndarray) -> np.ndarray:
        if not self.n_clearance:
            return self._a
        return np.vstack([self.problem.clearance_jacobian(x), self._a])

    def hessian(self, x: np.ndarray, v_eq: np.ndarray, v_ineq: np.ndarray) -> np.ndarray:
        """Σ v_eq ∇²h + Σ v_ineq ∇²g (the linear rows have none)."""
        n = len(v_eq) - len(self._c_eq)
        h = self.problem.equality_hessian(x, v_eq[:n])
        if self.n_clearance:
            h = h + self.problem.clearance_hessian(x, v_ineq[: self.n_clearance])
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


def guess_active(slack: np.ndarray, multipliers: np.ndarray) -> np.ndarray:
    """Indices of the inequalities whose slack is small against their multiplier."""
    return np.flatnonzero(slack < ACTIVE_RATIO * np.abs(multipliers))


def check_active(
    active: np.ndarray,
    slack: np.ndarray,
    multipliers: np.ndarray,
    feasibility_tol: float,
    sign_tol: float,
) -> tuple[np.ndarray, bool]:
    """The active set corrected after a solve on ``active``, and whether it was right.

    ``multipliers``: those of the rows in ``active`` (trust-constr's sign: a
    row g_i = 0 that pushes the solution outward, as an active g_i >= 0
    must, has v_i <= 0). One row changes per call, as in a primal active-set
    method: the most violated inactive row joins if g_i < -``feasibility_tol``
    (the neighbours of a missing clearance row are violated too, and are not
    once it is active); only when none is violated, the row with the largest
    v_i > ``sign_tol`` leaves (a missing row distorts the others' multipliers,
    and so does a wrong one).
    """
    inactive = np.setdiff1d(np.arange(len(slack)), active)
    if len(inactive) and slack[inactive].min() < -feasibility_tol:
        return np.union1d(active, inactive[np.argmin(slack[inactive])]), False
    if len(active) and multipliers.max() > sign_tol:
        return np.delete(active, np.argmax(multipliers)), False
    return active, True
