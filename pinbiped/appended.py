"""A gait problem with one decision variable appended, y = (x, s), that its own
constraints do not depend on: the free period's σ, the elastic problem's r."""

from __future__ import annotations

import numpy as np

from .problem import GaitProblem

__all__ = ["AppendedVariable"]


class AppendedVariable:
    """The base problem's equalities and linear rows in y = (x, s), padded for s."""

    base: GaitProblem
    n_x: int

    def _pad(self, jac: np.ndarray) -> np.ndarray:
        return np.hstack([jac, np.zeros((jac.shape[0], 1))])

    def _pad2(self, hess: np.ndarray) -> np.ndarray:
        out = np.zeros((self.n_x, self.n_x))
        out[:-1, :-1] = hess
        return out

    def equality(self, y: np.ndarray) -> np.ndarray:
        """Touchdown and cyclic rate rows of the base problem [m, rad/s] (for the free
        period at T0: the rate rows scale with 1 / T, their zero set does not)."""
        return self.base.equality(y[:-1])

    def equality_jacobian(self, y: np.ndarray) -> np.ndarray:
        """The base problem's ∂c/∂x with a zero column for the appended variable."""
        return self._pad(self.base.equality_jacobian(y[:-1]))

    def equality_hessian(self, y: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Σ v_k ∇²c_k of the base problem, padded with a zero row and column."""
        return self._pad2(self.base.equality_hessian(y[:-1], v))

    def _base_linear(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """The base problem's linear rows (knee flexion) in y."""
        return [(self._pad(a), lb, ub) for a, lb, ub in self.base.linear_constraints()]

    def _bound(self, lower: float, upper: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """lower <= s <= upper as a linear row."""
        row = np.zeros((1, self.n_x))
        row[0, -1] = 1.0
        return row, np.array([lower]), np.array([upper])
