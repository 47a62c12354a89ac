"""Physical constraints of a gait: actuator limits and the ground contact, all g(x) >= 0.

At the check times t_k = k T / checks, k = 0..checks (both ends of the step),
and at ``GaitOptions.extra_times``:

* torque limits (``GaitOptions.limits.torque``): 1 ∓ u_i / L_i >= 0 for the
  4-link torques u (RNEA, Eq. 1);
* joint speed limits: 1 ∓ c·θ' / v_max >= 0, and position ranges
  upper - (c·θ + d) >= 0, (c·θ + d) - lower >= 0 [rad], for each
  :class:`pinbiped.limits.JointLimit` (``GaitOptions.knee_range`` adds the
  knees' flexion >= -π);
* friction in the swing (``GaitOptions.friction`` μ): the ground's force on the
  stance foot, F = m (a_com - g) (``pin.computeCentroidalDynamicsDerivatives``),
  with F_n - F_min >= 0 and μ F_n ∓ F_t >= 0 (normal and tangent of the slope),
  over the weight m g.

And at the impact (with ``friction``): the impulse P on the new stance toe in
the friction cone, μ P_n ∓ P_t >= 0 (so P_n >= 0), and the old stance foot's
lift-off, its normal velocity just after the impact >= 0; both linear in the
touchdown rates θ'(T) with coefficients from the impact's KKT system
(:func:`pinbiped.impact.contact_map_derivatives`).

Exact first derivatives; second derivatives as the other constraints have them:
RNEA's by :func:`pinbiped.problem.rnea_curvature`, the reaction's and the
impact's by forward differences of their exact first derivatives.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from .impact import contact_map_derivatives
from .limits import JointLimit
from .model import N_LINKS

if TYPE_CHECKING:
    from .problem import GaitProblem

__all__ = ["MARGIN_TOL", "PhysicalRows", "friction_ratio"]

GRAVITY = 9.81  # m/s², the weight that scales the reaction rows
ANGLE_STEP = 1e-7  # rad: forward-difference step of the reaction's ∂F/∂s in q
IMPACT_STEP = 1e-6  # rad: forward-difference step of the impact's ∂E/∂θ
#: a row this close to 0 (in its scaled units) is reported as binding
MARGIN_TOL = 1e-6
RATIO_FLOOR = 1e-6  # forces below this share of their scale have no meaningful ratio


def friction_ratio(
    normal: np.ndarray | float, tangential: np.ndarray | float, scale: float
) -> np.ndarray:
    """|tangential| / normal [-]; where the normal force or impulse is below ``RATIO_FLOOR``
    times ``scale`` (a weight, a momentum), 0 if the tangential one is too, else inf."""
    normal, tangential = np.asarray(normal, dtype=float), np.abs(tangential)
    floor = RATIO_FLOOR * scale
    small = normal <= floor
    out = np.where(small, np.where(tangential <= floor, 0.0, np.inf), 0.0)
    np.divide(tangential, normal, out=out, where=~small)
    return out


class PhysicalRows:
    """The rows of :mod:`pinbiped.physical` for one :class:`~pinbiped.problem.GaitProblem`.

    Values, Jacobians and Hessians in the problem's x, at a rate scale ρ = T0 / T
    (the free period's: q' = ρ q'_0, q'' = ρ² q''_0 at the same x; 1 otherwise).
    """

    def __init__(self, problem: GaitProblem) -> None:
        opt = problem.options
        self.problem, self.biped = problem, problem.biped
        extra = np.asarray(opt.extra_times, dtype=float) * opt.period
        self.t = np.concatenate([problem.t_check, extra])
        self.maps = [problem._joint_map(self.t, d) for d in range(3)]
        limits = opt.limits
        s = self.biped.S
        self.torque = (
            np.zeros(0, dtype=int) if limits is None else np.flatnonzero(np.isfinite(limits.torque))
        )
        self.torque_scale = (
            np.zeros(0) if limits is None else np.asarray(limits.torque, dtype=float)[self.torque]
        )
        joints = () if limits is None else limits.joints
        if opt.knee_range:  # the knees' flexion θ2 - θ1 and θ3 - θ4 >= -π, where they turn
            from .problem import locked_joints

            locked = locked_joints(opt.lock_knee)
            knees = [("stance knee flexion", (-1.0, 1.0, 0.0, 0.0), 1)]
            knees.append(("swing knee flexion", (0.0, 0.0, 1.0, -1.0), 3))
            joints = joints + tuple(
                JointLimit(name, c, 0.0, lower=-np.pi) for name, c, j in knees if j not in locked
            )
        speed = [j for j in joints if np.isfinite(j.velocity)]
        self.speed_names = [j.name for j in speed]
        # θ' = S q': the rows' coefficients on q' over v_max
        self.speed = np.array([np.asarray(j.coefficients) @ s / j.velocity for j in speed])
        pos_rows, pos_offs, self.position_names = [], [], []
        for j in joints:
            c = np.asarray(j.coefficients, dtype=float)
            value = c @ self.biped.theta_offset + j.offset  # c·θ + d = (c S)·q + this
            for sign, bound, side in ((-1.0, j.upper, "upper"), (1.0, j.lower, "lower")):
                if np.isfinite(bound):
                    pos_rows.append(sign * (c @ s))
                    pos_offs.append(sign * (value - bound))
                    self.position_names.append(f"{j.name} {side}")
        self.position = np.array(pos_rows).reshape(-1, N_LINKS)
        self.position_offset = np.array(pos_offs)
        self.friction = opt.friction
        self.min_normal = opt.min_normal_force
        normal = problem.normal
        self.normal, self.tangent = normal, np.array([normal[1], -normal[0]])
        self.weight = self.biped.total_mass * GRAVITY
        mu, n, t = float(self.friction or 0.0), self.normal, self.tangent
        # (3, 2): F ↦ (F_n, μ F_n - F_t, μ F_n + F_t) over m g
        self.friction_rows = np.array([n, mu * n - t, mu * n + t]) / self.weight
        legs = [link.length for link in self.biped.links]
        self.speed_scale = np.sqrt(GRAVITY * (legs[0] + legs[1]))
        self.momentum = self.biped.total_mass * self.speed_scale
        # (3, 4) on (foot x, z, Px, Pz): μ P_n ∓ P_t over m sqrt(g l), then the lift-off
        # speed over sqrt(g l)
        self.impact_selection = np.zeros((3, 4))
        self.impact_selection[0, 2:] = (mu * n - t) / self.momentum
        self.impact_selection[1, 2:] = (mu * n + t) / self.momentum
        self.impact_selection[2, :2] = n / self.speed_scale
        self.n_state = 2 * len(self.torque) + 2 * len(self.speed) + len(self.position)
        self.n_state += 3 * (self.friction is not None)
        self.n_impact = 3 if self.friction is not None else 0
        self.n_rows = len(self.t) * self.n_state + self.n_impact
        self._curvature: tuple[np.ndarray, np.ndarray] | None = None

    def forget(self) -> None:
        """Drop the lagged impact curvature (see :meth:`~pinbiped.problem.GaitProblem.forget`)."""
        self._curvature = None

    # -- the rows at one state ----------------------------------------------------------

    def _reaction(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, ...]:
        """F (n, 2) [N] and ∂F/∂(q, q', q'') (n, 2, 12)."""
        model, data, m = self.biped.model, self.biped.data, self.biped.total_mass
        f, jac = np.empty((len(q), 2)), np.empty((len(q), 2, 3 * N_LINKS))
        for k in range(len(q)):
            _, dq, dv, da = pin.computeCentroidalDynamicsDerivatives(model, data, q[k], v[k], a[k])
            f[k] = data.dhg.linear[[0, 2]] - m * model.gravity.linear[[0, 2]]
            jac[k] = np.hstack([dq, dv, da])[[0, 2]]
        return f, jac

    def state_rows(
        self, q: np.ndarray, v: np.ndarray, a: np.ndarray, derivatives: bool = True
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Values (n, r) and, if asked, ∂/∂(q, q', q'') (n, r, 12) at n states."""
        from .problem import rnea_derivatives

        n, k = len(q), N_LINKS
        values, jacs = [], []
        if len(self.torque):
            tau, dq, dv, mass = rnea_derivatives(self.biped, q, v, a)
            sign = self.biped.axis_sign[self.torque] / self.torque_scale
            u = tau[:, self.torque] * sign  # u_i / L_i
            values += [1.0 - u, 1.0 + u]
            if derivatives:
                du = np.concatenate([dq, dv, mass], axis=2)[:, self.torque] * sign[None, :, None]
                jacs += [-du, du]
        if len(self.speed):
            w = v @ self.speed.T
            values += [1.0 - w, 1.0 + w]
            if derivatives:
                d = np.zeros((n, len(self.speed), 3 * k))
                d[:, :, k : 2 * k] = self.speed
                jacs += [-d, d]
        if len(self.position):
            values.append(q @ self.position.T + self.position_offset)
            if derivatives:
                d = np.zeros((n, len(self.position), 3 * k))
                d[:, :, :k] = self.position
                jacs.append(d)
        if self.friction is not None:
            f, df = self._reaction(q, v, a)
            rows = self.friction_rows
            values.append(f @ rows.T - np.array([self.min_normal / self.weight, 0.0, 0.0]))
            if derivatives:
                jacs.append(np.einsum("rc,ncs->nrs", rows, df))
        out = np.concatenate(values, axis=1) if values else np.zeros((n, 0))
        return out, (np.concatenate(jacs, axis=1) if derivatives and jacs else None)

    def state_curvature(
        self, q: np.ndarray, v: np.ndarray, a: np.ndarray, w: np.ndarray
    ) -> np.ndarray:
        """Σ_r w_nr ∂²row_r/∂s² (n, 12, 12) at n states s = (q, q', q'')."""
        from .problem import rnea_curvature

        n, k = len(q), N_LINKS
        out = np.zeros((n, 3 * k, 3 * k))
        col = 0
        if len(self.torque):
            m = len(self.torque)
            c = np.zeros((n, k))
            sign = self.biped.axis_sign[self.torque] / self.torque_scale
            c[:, self.torque] = (w[:, m : 2 * m] - w[:, :m]) * sign
            out += rnea_curvature(self.biped, q, v, a, c)
            col += 2 * m
        col += 2 * len(self.speed) + len(self.position)  # linear rows
        if self.friction is not None:
            weights = w[:, col : col + 3] @ self.friction_rows  # (n, 2) on F
            out += _inverse_dynamics_curvature(self._reaction, q, v, a, weights)
        return out

    # -- the impact rows ----------------------------------------------------------------

    def _impact_map(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The rows' coefficients on θ'(T) (3 x 4), their ∂/∂θ_j (4 x 3 x 4), θ'(T)."""
        theta_e, rate_e = self.problem._end_state(x)
        return (*self._impact_coefficients(theta_e), rate_e)

    def _impact_coefficients(self, theta_e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        e, d_e = contact_map_derivatives(self.biped, theta_e, self.problem.options.lock_knee)
        sel = self.impact_selection
        return sel @ e, np.einsum("ra,jab->jrb", sel, d_e)

    # -- in x -----------------------------------------------------------------------------

    def states(self, x: np.ndarray, rho: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, q', q'' (n, 4) at the check times, rates scaled by ρ."""
        (g0, o0), (g1, o1), (g2, o2) = self.maps
        return g0 @ x + o0, rho * (g1 @ x + o1), rho**2 * (g2 @ x + o2)

    def _state_map(self, rho: float) -> np.ndarray:
        """∂(q, q', q'')/∂x at the check times (n, 12, n_x)."""
        (g0, _), (g1, _), (g2, _) = self.maps
        return np.concatenate([g0, rho * g1, rho**2 * g2], axis=1)

    def values(self, x: np.ndarray, rho: float = 1.0) -> np.ndarray:
        """Every row, >= 0 where met [-, rad]: the state rows time by time, then the impact's."""
        if not self.n_rows:
            return np.zeros(0)
        rows, _ = self.state_rows(*self.states(x, rho), derivatives=False)
        out = [rows.ravel()]
        if self.n_impact:
            coef, _, rate_e = self._impact_map(x)
            out.append(coef @ rate_e)  # homogeneous in the rates: kept at ρ = 1
        return np.concatenate(out)

    def jacobian(self, x: np.ndarray, rho: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """∂rows/∂x (r, n_x) and T ∂rows/∂T at fixed x (r,): -(∂/∂q' q' + 2 ∂/∂q'' q'')."""
        n_x = self.problem.n_x
        if not self.n_rows:
            return np.zeros((0, n_x)), np.zeros(0)
        q, v, a = self.states(x, rho)
        _, jac = self.state_rows(q, v, a)
        assert jac is not None
        k = N_LINKS
        d_x = np.einsum("nrs,nsx->nrx", jac, self._state_map(rho)).reshape(-1, n_x)
        d_t = -(
            np.einsum("nrs,ns->nr", jac[:, :, k : 2 * k], v)
            + 2.0 * np.einsum("nrs,ns->nr", jac[:, :, 2 * k :], a)
        ).ravel()
        if self.n_impact:
            coef, d_coef, rate_e = self._impact_map(x)
            (ge, _), (gr, _) = self.problem._theta_end, self.problem._rate_end
            d_imp = np.einsum("jrb,b->rj", d_coef, rate_e) @ ge + coef @ gr
            d_x = np.vstack([d_x, d_imp])
            d_t = np.concatenate([d_t, np.zeros(self.n_impact)])
        return d_x, d_t

    def hessian(self, x: np.ndarray, w: np.ndarray, rho: float = 1.0) -> np.ndarray:
        """Σ_r w_r ∇²_x row_r (n_x, n_x)."""
        from .problem import sandwich

        n_x = self.problem.n_x
        out = np.zeros((n_x, n_x))
        if not self.n_rows:
            return out
        n_s = len(self.t) * self.n_state
        if self.n_state:
            q, v, a = self.states(x, rho)
            curv = self.state_curvature(q, v, a, w[:n_s].reshape(len(self.t), self.n_state))
            out += sandwich(self._state_map(rho), curv)
        if self.n_impact:
            out += self._impact_hessian(x, w[n_s:])
        return out

    def _impact_hessian(self, x: np.ndarray, w: np.ndarray) -> np.ndarray:
        """Σ w ∇² of the impact rows: rows = E(θ_e) θ'_e, so the θ-θ block is w·∂²E θ'_e
        (forward differences of the exact ∂E, recomputed when θ_e has moved by more than
        ``pinbiped.problem.CURVATURE_LAG``) and the θ-θ' block w·∂E."""
        from .problem import CURVATURE_LAG

        _, d_coef, rate_e = self._impact_map(x)
        theta_e, _ = self.problem._end_state(x)
        last = self._curvature
        if last is None or np.abs(last[0] - theta_e).max() > CURVATURE_LAG:
            d2 = np.empty((N_LINKS, *d_coef.shape))
            for k, e in enumerate(np.eye(N_LINKS)):
                shifted = self._impact_coefficients(theta_e + IMPACT_STEP * e)[1]
                d2[k] = (shifted - d_coef) / IMPACT_STEP
            last = (theta_e.copy(), 0.5 * (d2 + d2.transpose(1, 0, 2, 3)))
            self._curvature = last
        d2_coef = last[1]
        h8 = np.zeros((2 * N_LINKS, 2 * N_LINKS))
        h8[:N_LINKS, :N_LINKS] = np.einsum("r,jkrb,b->jk", w, d2_coef, rate_e)
        h8[:N_LINKS, N_LINKS:] = np.einsum("r,jrb->jb", w, d_coef)
        h8[N_LINKS:, :N_LINKS] = h8[:N_LINKS, N_LINKS:].T
        (ge, _), (gr, _) = self.problem._theta_end, self.problem._rate_end
        g8 = np.vstack([ge, gr])
        return np.asarray(g8.T @ h8 @ g8)

    # -- what binds ------------------------------------------------------------------------

    def report(self, x: np.ndarray, samples: int = 961) -> dict[str, Any]:
        """Each limit's use over the step, on ``samples`` times in [0, T], and what binds.

        ``peaks``: the largest |u_i| / effort and |joint rate| / velocity limit [-],
        the nearest approach to a position limit [rad], the largest friction ratio
        |F_t| / F_n [-] and the least F_n [N] of the stance foot's reaction, the
        impact impulse's |P_t| / P_n [-] and the old stance foot's lift-off speed
        [m/s]. ``binding``: one line for each that is at its limit (to
        ``MARGIN_TOL`` relative).
        """
        t = np.linspace(0.0, self.problem.options.period, samples)
        maps = [self.problem._joint_map(t, d) for d in range(3)]
        q, v, a = (g @ x + o for g, o in maps)
        peaks: dict[str, Any] = {}
        binding: list[str] = []

        def peak(name: str, values: np.ndarray, limit: float, unit: str, low: bool) -> None:
            k = int(np.argmin(values) if low else np.argmax(values))
            value = float(values[k]) if np.isfinite(values[k]) else None  # JSON has no inf
            peaks[name] = {"value": value, "limit": float(limit), "time": float(t[k])}
            if (values[k] <= limit + MARGIN_TOL) if low else (values[k] >= limit - MARGIN_TOL):
                binding.append(f"{name} {values[k]:.6g}{unit} at t = {t[k]:.4f} s")

        if len(self.torque):
            from .problem import rnea_derivatives

            tau = rnea_derivatives(self.biped, q, v, a)[0]
            u = np.abs(tau[:, self.torque]) / self.torque_scale
            for col, i in enumerate(self.torque):
                peak(f"|u{i + 1}| / effort", u[:, col], 1.0, "", False)
        for row, name in zip(self.speed, self.speed_names, strict=True):
            peak(f"|{name} rate| / velocity", np.abs(v @ row), 1.0, "", False)
        for row, off, name in zip(
            self.position, self.position_offset, self.position_names, strict=True
        ):
            peak(f"{name} margin", q @ row + off, 0.0, " rad", True)
        if self.friction is not None:
            f, _ = self._reaction(q, v, a)
            f_n, f_t = f @ self.normal, f @ self.tangent
            ratio = friction_ratio(f_n, f_t, self.weight)
            peak("friction ratio |F_t| / F_n", ratio, self.friction, "", False)
            peak("normal force F_n", f_n, self.min_normal, " N", True)
            theta_e, rate_e = self.problem._end_state(x)
            e, _ = contact_map_derivatives(self.biped, theta_e, self.problem.options.lock_knee)
            foot, impulse = e[:2] @ rate_e, e[2:] @ rate_e
            p_n, p_t = impulse @ self.normal, impulse @ self.tangent
            for name, value, limit, low in (
                (
                    "impact |P_t| / P_n",
                    float(friction_ratio(p_n, p_t, self.momentum)),
                    self.friction,
                    False,
                ),
                ("lift-off speed", float(foot @ self.normal), 0.0, True),
            ):
                peaks[name] = {"value": float(value) if np.isfinite(value) else None}
                peaks[name]["limit"] = float(limit)
                if (value <= limit + MARGIN_TOL) if low else (value >= limit - MARGIN_TOL):
                    binding.append(f"{name} {value:.6g}{' m/s' if low else ''} at the impact")
        return {"binding": binding, "peaks": peaks}


def _inverse_dynamics_curvature(
    fun: Any, q: np.ndarray, v: np.ndarray, a: np.ndarray, w: np.ndarray
) -> np.ndarray:
    """Σ_c w_nc ∂²f_c/∂s² (n, 12, 12) for f = ``fun``(q, q', q'') -> (values (n, m),
    ∂f/∂s (n, m, 12)), affine in q'' and quadratic in q' (as inverse dynamics is).

    Forward differences in q with step ``ANGLE_STEP`` give the q columns of every block;
    in q' with step 1 the q'-q' block, exact since ∂f/∂q' is linear in q'. τ-like
    functions have no q''-q'' and q'-q'' blocks.
    """
    n, k = len(q), N_LINKS
    _, base = fun(q, v, a)
    cols_q = np.empty((n, 3 * k, k))
    cols_v = np.empty((n, k, k))
    for j in range(k):
        step = np.zeros(k)
        step[j] = ANGLE_STEP
        _, jq = fun(q + step, v, a)
        cols_q[:, :, j] = np.einsum("nc,ncs->ns", w, jq - base) / ANGLE_STEP
        step[j] = 1.0
        _, jv = fun(q, v + step, a)
        cols_v[:, :, j] = np.einsum("nc,ncs->ns", w, jv - base)[:, k : 2 * k]
    out = np.zeros((n, 3 * k, 3 * k))
    qq = cols_q[:, :k]
    out[:, :k, :k] = (qq + np.swapaxes(qq, 1, 2)) / 2.0
    for b in (1, 2):
        block = cols_q[:, b * k : (b + 1) * k]
        out[:, b * k : (b + 1) * k, :k] = block
        out[:, :k, b * k : (b + 1) * k] = np.swapaxes(block, 1, 2)
    out[:, k : 2 * k, k : 2 * k] = (cols_v + np.swapaxes(cols_v, 1, 2)) / 2.0
    return out
