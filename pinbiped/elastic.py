"""How far from feasible the physical limits are: the gait problem with them relaxed.

When no gait within the limits is found (:mod:`pinbiped.physical`), the question
is whether one exists. :class:`ElasticProblem` relaxes every physical row g_i
by one variable r >= 0, g_i(x) + r >= 0, keeps the gait's own constraints
(touchdown, cyclic rates, toe clearance and ground rows, knee flexion) and minimises ½ r².
An optimum with r > 0 is a local certificate: no nearby gait meets the
limits; r is the violation in the rows' scale (a fraction of an effort or a
velocity limit, rad, m g for the friction rows). The objective has no
curvature in x, so the solver's scaling
(:meth:`~pinbiped.problem.GaitProblem.gauss_newton_hessian`, used for nothing else)
is J's Gauss-Newton Hessian, normalised.
"""

from __future__ import annotations

import numpy as np

from .appended import AppendedVariable
from .problem import GaitProblem

__all__ = ["ElasticProblem"]


class ElasticProblem(AppendedVariable):
    """y = (x, r): :class:`~pinbiped.problem.GaitProblem` with its physical rows relaxed by r."""

    def __init__(self, problem: GaitProblem, x0: np.ndarray) -> None:
        self.base, self.options, self.x0 = problem, problem.options, np.asarray(x0, dtype=float)
        self.n_x = problem.n_x + 1
        self.n_heights = problem.n_heights  # the height rows, not relaxed
        h = problem.gauss_newton_hessian(self.x0)
        self.metric = h / max(float(np.abs(h).max()), np.finfo(float).tiny)

    def initial_guess(self) -> np.ndarray:
        """x0 with r a little above its largest physical violation (strictly feasible)."""
        worst = -self.base.physical.values(self.x0).min(initial=0.0)
        return np.append(self.x0, max(worst, 0.0) + 0.1)

    def objective(self, y: np.ndarray) -> float:
        """½ r², r = y[-1] the relaxation of the limit rows [-]."""
        return float(0.5 * y[-1] ** 2)

    def gradient(self, y: np.ndarray) -> np.ndarray:
        """∇(½ r²): r in the last entry, zeros elsewhere."""
        out = np.zeros(self.n_x)
        out[-1] = y[-1]
        return out

    def hessian(self, y: np.ndarray) -> np.ndarray:
        """∇²(½ r²): one in the last diagonal entry."""
        out = np.zeros((self.n_x, self.n_x))
        out[-1, -1] = 1.0
        return out

    def gauss_newton_hessian(self, y: np.ndarray) -> np.ndarray:
        """The solver's scaling: J's Gauss-Newton Hessian at x0 over its largest entry, and
        1 for r."""
        out = self.hessian(y)
        out[:-1, :-1] = self.metric
        return out

    def inequality(self, y: np.ndarray) -> np.ndarray:
        """The height rows (toe clearance, ground rows), then the physical rows plus r."""
        g = self.base.inequality(y[:-1])
        g[self.n_heights :] += y[-1]
        return g

    def inequality_jacobian(self, y: np.ndarray) -> np.ndarray:
        """The base rows' ∂g/∂x, and ∂/∂r = 1 on the relaxed (physical) rows."""
        jac = self._pad(self.base.inequality_jacobian(y[:-1]))
        jac[self.n_heights :, -1] = 1.0
        return jac

    def inequality_hessian(self, y: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Σ v_k ∇²g_k of the base rows (r enters linearly), padded."""
        return self._pad2(self.base.inequality_hessian(y[:-1], v))

    def linear_constraints(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """The base problem's (knee flexion), and r >= 0."""
        return [*self._base_linear(), self._bound(0.0, np.inf)]
