"""The gait problem with the step period T free: decision vector y = (x, ln(T / T0)).

The knot coefficients of :mod:`pinbiped.hermite` are scaled by the
subsection length (C = θ^(k) h^k), so for a fixed x the path in normalised
time s = t / T is fixed, and T only rescales its rates: with ρ = T0 / T,
q(s) is unchanged, q' = ρ q'_0 and q'' = ρ² q''_0, where the index 0 marks
the problem solved at the nominal period T0. Hence

* the toe, clearance and knee constraints do not depend on T (nor do the
  impact's friction and lift-off rows' signs, homogeneous in the rates);
* the physical rows of the swing (torque, speed, friction) are evaluated at T;
* the cyclic rate rows θ'(0) - R θ'(T) scale by ρ, so their zero set does not
  either (they are kept at T0);
* J(x, T) = (T / T0) Σ_n w_n Σ_i k_i u_i² with u = RNEA(q, ρ q'_0, ρ² q''_0),
  and ∂u/∂T = -(∂u/∂q' q' + 2 M q'') / T.

The last variable is σ = ln(T / T0), not T: trust-constr's interior-point
iterates may leave the bounds, and T must stay positive.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .appended import AppendedVariable
from .errors import InputError
from .model import N_LINKS
from .problem import GaitProblem, rnea_curvature, rnea_derivatives, sandwich

__all__ = ["SIGMA_STEP", "FreePeriodProblem"]

#: central-difference step in σ = ln(T / T0) of the Hessian's σ column
SIGMA_STEP = 1e-6


class FreePeriodProblem(AppendedVariable):
    """A :class:`~pinbiped.problem.GaitProblem` at its nominal period T0, σ = ln(T / T0) appended.

    Exposes the interface the solver uses (objective, gradient, Gauss-Newton
    Hessian, constraints and their derivatives, linear constraints,
    initial guess) in y = (x, σ).
    """

    def __init__(self, problem: GaitProblem) -> None:
        bounds = problem.options.period_bounds
        if bounds is None:
            raise InputError("a free period needs period_bounds (lower, upper) [s]")
        self.base, self.bounds = problem, bounds
        self.options = problem.options
        self.T0 = problem.options.period
        self.n_x = problem.n_x + 1
        self._key: bytes | None = None
        self._value: tuple[np.ndarray, np.ndarray, float] | None = None

    def period(self, y: np.ndarray) -> float:
        """T [s] at y."""
        return float(self.T0 * np.exp(y[-1]))

    def at(self, period: float) -> GaitProblem:
        """The fixed-period problem at ``period`` (same x: the coefficients are scaled),
        within the bounds: an optimum on a bound holds it to rounding (T0 e^σ at
        σ = ln(upper / T0) was 0.7000000000000001 for bounds 0.5-0.7 s, which
        :class:`~pinbiped.problem.GaitOptions` refused after the solve); a solve that
        ends outside them has not converged, and its constraint violation says by how
        much."""
        lower, upper = self.bounds
        period = min(max(float(period), lower), upper)
        return GaitProblem(self.base.biped, replace(self.options, period=period))

    def _evaluate(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """Torques (n_t, 4), their Jacobian (n_t, 4, n_x + 1) and T."""
        key = y.tobytes()
        if self._key == key and self._value is not None:
            return self._value
        base = self.base
        x, period = y[:-1], self.period(y)
        rho = self.T0 / period
        (g0, o0), (g1, o1), (g2, o2) = base._q_maps
        q, v, a = g0 @ x + o0, rho * (g1 @ x + o1), rho**2 * (g2 @ x + o2)
        tau, dq, dv, mass = rnea_derivatives(base.biped, q, v, a)
        dtau = np.empty((len(q), N_LINKS, self.n_x))
        dtau[:, :, :-1] = dq @ g0 + rho * dv @ g1 + rho**2 * mass @ g2
        # ∂u/∂σ = T ∂u/∂T
        dtau[:, :, -1] = -(np.einsum("nij,nj->ni", dv, v) + 2.0 * np.einsum("nij,nj->ni", mass, a))
        self._key, self._value = key, (tau, dtau, period)
        return self._value

    def _residual_jacobian(self, y: np.ndarray) -> np.ndarray:
        """∂r/∂y of the residuals r = sqrt(w k) u, J = Σ r² (n_t, 4, n_x + 1)."""
        tau, dtau, period = self._evaluate(y)
        jac = dtau.copy()
        jac[:, :, -1] += tau / 2.0  # the quadrature weights grow with T = T0 exp(σ)
        scale = np.sqrt(self.base.w_quad[:, None] * self.base.weights[None, :] * period / self.T0)
        return np.asarray(scale[:, :, None] * jac)

    def objective(self, y: np.ndarray, weights: np.ndarray | None = None) -> float:
        """J of Eq. (7) at period T = T0 exp(y[-1]) [N² m² s]."""
        tau, _, period = self._evaluate(y)
        w = self.base.weights if weights is None else weights
        return float(period / self.T0 * self.base.w_quad @ (tau**2 @ w))

    def gradient(self, y: np.ndarray) -> np.ndarray:
        """dJ/dy, exact."""
        tau, _, period = self._evaluate(y)
        r = tau * np.sqrt(self.base.w_quad[:, None] * self.base.weights[None, :] * period / self.T0)
        return np.asarray(2.0 * np.einsum("ni,niy->y", r, self._residual_jacobian(y)))

    def gauss_newton_hessian(self, y: np.ndarray) -> np.ndarray:
        """2 (∂r/∂y)ᵀ (∂r/∂y)."""
        jac = self._residual_jacobian(y)
        return np.asarray(2.0 * np.einsum("nix,niy->xy", jac, jac))

    def hessian(self, y: np.ndarray) -> np.ndarray:
        """d²J/dy²: the x-x block exact as :meth:`~pinbiped.problem.GaitProblem.hessian` at
        T; the σ row and column by central differences of the exact gradient (step
        ``SIGMA_STEP``)."""
        h = self.gauss_newton_hessian(y)
        base, x = self.base, y[:-1]
        tau, _, period = self._evaluate(y)
        rho = self.T0 / period
        (g0, o0), (g1, o1), (g2, o2) = base._q_maps
        q, v, a = g0 @ x + o0, rho * (g1 @ x + o1), rho**2 * (g2 @ x + o2)
        c = 2.0 * (period / self.T0) * base.w_quad[:, None] * base.weights[None, :] * tau
        g = np.concatenate([g0, rho * g1, rho**2 * g2], axis=1)
        curv = rnea_curvature(base.biped, q, v, a, c)
        h[:-1, :-1] += sandwich(g, curv)
        step = np.zeros(self.n_x)
        step[-1] = SIGMA_STEP
        col = (self.gradient(y + step) - self.gradient(y - step)) / (2.0 * SIGMA_STEP)
        h[:, -1] = h[-1, :] = col
        return np.asarray(h)

    # -- constraints: those of the base problem, independent of T; the physical rows at T

    def inequality(self, y: np.ndarray) -> np.ndarray:
        """The height rows [m] (independent of T), then the physical rows at T."""
        x, base = y[:-1], self.base
        return np.concatenate([base.heights(x), base.physical.values(x, self.T0 / self.period(y))])

    def _physical_jacobian(self, y: np.ndarray) -> np.ndarray:
        d_x, d_sigma = self.base.physical.jacobian(y[:-1], self.T0 / self.period(y))
        return np.hstack([d_x, d_sigma[:, None]])

    def inequality_jacobian(self, y: np.ndarray) -> np.ndarray:
        """∂g/∂y: the base rows' ∂g/∂x and their ∂/∂σ column, σ = ln(T / T0)."""
        return np.vstack(
            [self._pad(self.base.heights_jacobian(y[:-1])), self._physical_jacobian(y)]
        )

    def inequality_hessian(self, y: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The x-x block exact as :meth:`~pinbiped.problem.GaitProblem.inequality_hessian`
        at T; the σ row and column by central differences of the exact Jacobian (step
        ``SIGMA_STEP``)."""
        base, x = self.base, y[:-1]
        n_heights = base.n_heights
        w = v[n_heights:]
        h = self._pad2(base.physical.hessian(x, w, self.T0 / self.period(y)))
        if n_heights:
            h += self._pad2(base.heights_hessian(x, v[:n_heights]))
        if base.physical.n_rows:
            step = np.zeros(self.n_x)
            step[-1] = SIGMA_STEP
            plus, minus = self._physical_jacobian(y + step), self._physical_jacobian(y - step)
            col = w @ (plus - minus) / (2.0 * SIGMA_STEP)
            h[:, -1] = h[-1, :] = col
        return h

    def linear_constraints(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Knee flexion (as in the base problem) and lower <= T <= upper."""
        lower, upper = (float(np.log(b / self.T0)) for b in self.bounds)
        return [*self._base_linear(), self._bound(lower, upper)]

    def initial_guess(self) -> np.ndarray:
        """The base problem's guess at T0."""
        return np.append(self.base.initial_guess(), 0.0)
