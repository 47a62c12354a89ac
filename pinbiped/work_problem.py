"""Minimum mechanical work as a smooth program: the epigraph of |p|.

The work objective Σ_i k_wi ∫ |u_i q_i'| dt is not differentiable where a
joint's power p = u_i q_i' changes sign, and any smoothing of |p| is either
inexact or badly conditioned (trust-constr did not converge in 3000
iterations with the knees free). Here every quadrature point n and weighted
joint i gets a variable s_ni >= |p_ni(x)|, stated as the two smooth
inequalities s - p >= 0 and s + p >= 0, and the objective becomes linear:

    W(x, s) = c Σ_n w_n Σ_i k_i s_ni,

with c = 1 (work [J]) or 1 / (m g d) (cost of transport [-]). At a minimum
s = |p| wherever k_i > 0, so W is the Gauss-Legendre quadrature of the work
itself, without smoothing. Decision vector y = (x, s).

Both rows are divided by p_ref, the largest |p| at the start [W], so that
they are O(1) as the objective is (the solver scales it to 1 at the start).
In watts (p_ref 30-580 W on the human models) the violation their curvature
adds along a step outweighed the objective's decrease in trust-constr's
merit function: the reduction ratio stayed below 0.3, the trust radius at
0.35-0.85 (median; 0.09 for 150 iterations on end), and the human models'
work objectives with the knees free took 387-1280 iterations (scaled, see
``WORK_RUNS`` in :mod:`pinbiped.solver`).
"""

from __future__ import annotations

import numpy as np

from .model import N_LINKS
from .problem import GaitProblem, rnea_curvature, sandwich

__all__ = ["WorkProblem"]

START_MARGIN = 0.1  # s starts at |p| + this fraction of max |p| (strictly inside)


class WorkProblem:
    """A work or cost-of-transport :class:`~pinbiped.problem.GaitProblem`, slack powers s appended.

    Exposes what the solver uses (objective, gradient, Hessian, the
    constraints and their derivatives, the linear constraints) in y = (x, s).
    The nonlinear inequalities (``inequality``) are the base problem's (height
    rows: toe clearance, ground rows; physical rows), then (s - p) / p_ref >= 0 and
    (s + p) / p_ref >= 0.
    """

    def __init__(self, problem: GaitProblem, x0: np.ndarray | None = None) -> None:
        """``x0``: the gait whose largest |p| scales the power rows (default: the initial guess)."""
        if problem.options.objective == "torque":
            raise ValueError("WorkProblem is for the work objectives")
        self.base, self.options = problem, problem.options
        self.joints = np.flatnonzero(problem.weights > 0)
        self.n_base = problem.n_x
        self.n_s = len(problem.t_quad) * len(self.joints)
        self.n_x = self.n_base + self.n_s
        cost = problem.w_quad[:, None] * problem.weights[None, self.joints]
        self.cost = (problem._work_scale * cost).ravel()  # ∂W/∂s [-, or 1/(m g d)]
        x0 = problem.initial_guess() if x0 is None else np.asarray(x0)[: self.n_base]
        self.p_ref = max(float(np.abs(self._power(x0)[0]).max(initial=0.0)), 1e-12)  # [W]

    def split(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(x, s) of y."""
        return y[: self.n_base], y[self.n_base :]

    def lift(self, x: np.ndarray) -> np.ndarray:
        """y for a gait x: s a margin above |p(x)|, so that the start is strictly feasible."""
        p = np.abs(self._power(x)[0])
        return np.concatenate([x, p + START_MARGIN * max(p.max(initial=0.0), 1e-12)])

    def _power(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The weighted joints' powers p (n_s,) [W] and ∂p/∂x (n_s, n_base)."""
        ev = self.base._evaluate(x)
        p = ev.power[:, self.joints].reshape(-1)
        return p, ev.dpower[:, self.joints].reshape(self.n_s, self.n_base)

    # -- objective -------------------------------------------------------------------

    def objective(self, y: np.ndarray) -> float:
        """W(x, s) [J or -]: linear in s."""
        return float(self.cost @ self.split(y)[1])

    def gradient(self, y: np.ndarray) -> np.ndarray:
        """∇ of the linear objective Σ cost·s: zeros for x, ``cost`` for s."""
        return np.concatenate([np.zeros(self.n_base), self.cost])

    def hessian(self, y: np.ndarray) -> np.ndarray:
        """The objective is linear in y: zeros."""
        return np.zeros((self.n_x, self.n_x))

    def gauss_newton_hessian(self, y: np.ndarray) -> np.ndarray:
        """A scaling for the whitening only (the objective is linear).

        x: the torque objective's Gauss-Newton Hessian over J, so a unit step
        changes J by a fraction of itself; s: 1 / (max |p|)² per slack.
        """
        x, _ = self.split(y)
        h_x, j = self.base.gauss_newton_hessian(x), self.base.torque_cost(x)
        p_scale = max(float(np.abs(self._power(x)[0]).max(initial=0.0)), 1e-12)
        h = np.zeros((self.n_x, self.n_x))
        h[: self.n_base, : self.n_base] = h_x / max(j, 1e-300)
        h[self.n_base :, self.n_base :] = np.eye(self.n_s) / p_scale**2
        return h

    # -- constraints -----------------------------------------------------------------

    def _pad(self, jac: np.ndarray) -> np.ndarray:
        return np.hstack([jac, np.zeros((jac.shape[0], self.n_s))])

    def _pad2(self, hess: np.ndarray) -> np.ndarray:
        out = np.zeros((self.n_x, self.n_x))
        out[: self.n_base, : self.n_base] = hess
        return out

    def equality(self, y: np.ndarray) -> np.ndarray:
        """Touchdown and cyclic rates of the base problem [m, rad/s]."""
        return self.base.equality(self.split(y)[0])

    def equality_jacobian(self, y: np.ndarray) -> np.ndarray:
        """The base problem's ∂c/∂x with zero columns for s."""
        return self._pad(self.base.equality_jacobian(self.split(y)[0]))

    def equality_hessian(self, y: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Σ v_k ∇²c_k of the base problem, padded with zeros for s."""
        return self._pad2(self.base.equality_hessian(self.split(y)[0], v))

    @property
    def _n_toe(self) -> int:
        """The base problem's nonlinear inequalities (height rows, physical rows)."""
        return self.base.n_heights + self.base.physical.n_rows

    def inequality(self, y: np.ndarray) -> np.ndarray:
        """The base problem's inequalities, then (s - p) / p_ref and (s + p) / p_ref [-]:
        all >= 0."""
        x, s = self.split(y)
        p, _ = self._power(x)
        return np.concatenate([self.base.inequality(x), (s - p) / self.p_ref, (s + p) / self.p_ref])

    def inequality_jacobian(self, y: np.ndarray) -> np.ndarray:
        """∂g/∂y: the power rows (s ± p) / p_ref, then the base problem's rows."""
        x, _ = self.split(y)
        _, dp = self._power(x)
        dp, eye = dp / self.p_ref, np.eye(self.n_s) / self.p_ref
        rows = [self._pad(self.base.inequality_jacobian(x)), np.hstack([-dp, eye])]
        return np.vstack([*rows, np.hstack([dp, eye])])

    def inequality_hessian(self, y: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Σ v ∇² of :meth:`inequality`; ∇²p = q' ∇²u + ∇u ∇q'ᵀ + ∇q' ∇uᵀ (u by RNEA)."""
        x, _ = self.split(y)
        base, n_toe = self.base, self._n_toe
        h = base.inequality_hessian(x, v[:n_toe])
        lam = np.zeros((len(base.t_quad), len(base.weights)))  # Σ of the rows' weights on p
        lam[:, self.joints] = (v[n_toe + self.n_s :] - v[n_toe : n_toe + self.n_s]).reshape(
            len(base.t_quad), -1
        ) / self.p_ref
        ev, jac = base._evaluate(x), base.state_jacobian
        curv = rnea_curvature(base.biped, ev.q, ev.v, ev.a, lam * ev.v)
        h = h + sandwich(jac, curv)
        cross = np.einsum("ni,nix,niy->xy", lam, ev.dtau, jac[:, N_LINKS : 2 * N_LINKS])
        return self._pad2(h + cross + cross.T)

    def linear_constraints(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Knee flexion of the base problem, in y."""
        return [(self._pad(a), lb, ub) for a, lb, ub in self.base.linear_constraints()]

    def initial_guess(self) -> np.ndarray:
        """The base problem's start, lifted: s = |p| at the start (:meth:`lift`)."""
        return self.lift(self.base.initial_guess())
