"""The step-to-step map linearised analytically: variational equations and the saltation matrix.

The return map of a passive step is P(y0) = Δ(φ(τ(y0), y0)): the zero-torque
swing flow φ (joint state y = (q, q')) up to the touchdown time τ, where the
swing toe's height h(q) = n·p_toe(q) reaches zero, then the impact and the
foot exchange Δ. Its Jacobian (Grizzle et al. 2001; Bhounsule 2014, Eq. 9) is

    DP = DΔ(y-) (I - f(y-) ∇h(y-)ᵀ / (∇h(y-)ᵀ f(y-))) Φ(τ),

with Φ the state-transition matrix of the swing, Φ' = A(t) Φ, Φ(0) = I, and
A = ∂f/∂y from Pinocchio's analytic derivatives (``computeABADerivatives``
with free knees; with locked knees, whose rates stay zero, the free joints'
accelerations a_f = M_ff⁻¹ (τ - h)_f give ∂a_f/∂(q, q') = -M_ff⁻¹ ∂RNEA_f(q, q', a)
from ``computeRNEADerivatives``). The bracket is the saltation correction for
the state-dependent touchdown time (dτ/dy0 = -∇hᵀ Φ / ∇hᵀ f). In joint
coordinates (θ = S q + θ_off) Δ is q+ = S⁻¹ (E θ + c - θ_off), the foot
exchange of Eq. (4) with E the link relabelling, and q'+ = S⁻¹ R(θ) S q', with
R(θ) the impact's rate map (Eq. 5), whose exact derivatives ∂R/∂θ come from
:func:`pinbiped.impact.rate_map_derivatives`: ∂q+/∂q = S⁻¹ E S,
∂q'+/∂q = S⁻¹ [∂R/∂θ_j θ']_j S, ∂q'+/∂q' = S⁻¹ R S.

Switches between integration phases that have no reset (the clearance modes
of :class:`pinbiped.walker.Walker`) leave the flow smooth and add nothing.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from .control import Passive
from .errors import InputError, SolverError
from .impact import rate_map_derivatives
from .model import N_LINKS, Biped
from .walker import Walker

__all__ = [
    "StepLinearisation",
    "flow_jacobian",
    "impact_jacobian",
    "linearise_step",
    "step_jacobian",
    "touchdown_saltation",
]

_N = 2 * N_LINKS  # joint state (q, q')


def flow_jacobian(biped: Biped, locked: tuple[int, ...] = ()) -> Callable[[np.ndarray], np.ndarray]:
    """A(y) = ∂f/∂y (8 x 8) of the zero-torque swing dynamics y' = f(y), y = (q, q')."""
    model, data = biped.model, biped.data
    free = np.array([j for j in range(N_LINKS) if j not in locked])
    zero = np.zeros(N_LINKS)

    def jac(y: np.ndarray) -> np.ndarray:
        q, v = y[:N_LINKS], y[N_LINKS:]
        out = np.zeros((_N, _N))
        out[:N_LINKS, N_LINKS:] = np.eye(N_LINKS)
        if not locked:
            pin.computeABADerivatives(model, data, q, v, zero)
            out[N_LINKS:, :N_LINKS] = data.ddq_dq
            out[N_LINKS:, N_LINKS:] = data.ddq_dv
            return out
        mass = pin.crba(model, data, q)
        bias = pin.nonLinearEffects(model, data, q, v)
        acc = np.zeros(N_LINKS)
        m_ff = mass[np.ix_(free, free)]
        acc[free] = np.linalg.solve(m_ff, -bias[free])
        dtau_dq, dtau_dv, _ = pin.computeRNEADerivatives(model, data, q, v, acc)
        rows = N_LINKS + free
        out[rows, :N_LINKS] = -np.linalg.solve(m_ff, np.asarray(dtau_dq)[free])
        out[rows, N_LINKS:] = -np.linalg.solve(m_ff, np.asarray(dtau_dv)[free])
        return out

    return jac


def impact_jacobian(biped: Biped, y: np.ndarray, lock_knee: str) -> np.ndarray:
    """DΔ (8 x 8): Jacobian of impact + foot exchange at the joint state y = (q, q')- ."""
    q, v = y[:N_LINKS], y[N_LINKS:]
    s, s_inv = biped.S, biped.S_inv
    theta, dtheta = biped.to_absolute(q), biped.rates_to_absolute(v)
    r, d_r = rate_map_derivatives(biped, theta, lock_knee)
    relabel = np.eye(N_LINKS)[::-1]  # θ+ = E θ- + const
    out = np.zeros((_N, _N))
    out[:N_LINKS, :N_LINKS] = s_inv @ relabel @ s
    d_rates = np.column_stack([d_r[j] @ dtheta for j in range(N_LINKS)])  # ∂θ'+/∂θ-
    out[N_LINKS:, :N_LINKS] = s_inv @ d_rates @ s
    out[N_LINKS:, N_LINKS:] = s_inv @ r @ s
    return out


def touchdown_saltation(walker: Walker, y: np.ndarray) -> np.ndarray:
    """I - f ∇hᵀ / (∇hᵀ f) (8 x 8) at the touchdown state y-: the touchdown time's variation.

    Raises:
        SolverError: the toe meets the ground tangentially (∇hᵀ f = 0).
    """
    biped = walker.biped
    q = y[:N_LINKS]
    jac = pin.computeFrameJacobian(
        biped.model, biped.data, q, biped.toe_id, pin.LOCAL_WORLD_ALIGNED
    )
    grad = np.zeros(_N)
    grad[:N_LINKS] = walker.normal @ jac[[0, 2]]
    f = walker._acceleration(0.0, y)
    rate = float(grad @ f)
    if not abs(rate) > 1e-12:
        raise SolverError(f"the swing toe meets the ground tangentially (dh/dt = {rate:.2e} m/s)")
    return np.eye(_N) - np.outer(f, grad) / rate


@dataclass(frozen=True)
class StepLinearisation:
    """The factors of DP = DΔ(y-) Σ(y-) Φ(τ) at one initial state (all 8 x 8, joint state).

    Attributes:
        transition: Φ(τ), the swing's state-transition matrix at touchdown.
        saltation: Σ = I - f ∇hᵀ / (∇hᵀ f), the touchdown time's variation.
        impact: DΔ, impact and foot exchange.
        duration: τ, the touchdown time [s].
        after: P(y0), the joint state after the impact.
    """

    transition: np.ndarray
    saltation: np.ndarray
    impact: np.ndarray
    duration: float
    after: np.ndarray

    @property
    def jacobian(self) -> np.ndarray:
        """DP (8 x 8)."""
        return np.asarray(self.impact @ self.saltation @ self.transition)


def linearise_step(walker: Walker, y0: np.ndarray) -> StepLinearisation:
    """The passive step map's linearisation at joint state y0, by the variational equations.

    The touchdown time comes from :meth:`~pinbiped.walker.Walker.step` (events and clearance
    phases); the state and its transition matrix are then integrated together
    over [0, τ] with the walker's tolerances.

    Raises:
        InputError: the walker's torque law is not :class:`~pinbiped.control.Passive`.
        SolverError: the step ends in a fall.
    """
    if not isinstance(walker.controller, Passive):
        raise InputError("the variational step map is for zero torque (control 'passive') only")
    step = walker.step(y0)
    if step.after is None:
        raise SolverError(f"the step of the return map ended in a fall: {step.fell}")
    jac_f = flow_jacobian(walker.biped, walker.locked)

    def rhs(t: float, z: np.ndarray) -> np.ndarray:
        y, phi = z[:_N], z[_N:].reshape(_N, _N)
        return np.concatenate([walker._acceleration(t, y), (jac_f(y) @ phi).ravel()])

    z0 = np.concatenate([np.asarray(y0, dtype=float), np.eye(_N).ravel()])
    sol = solve_ivp(
        rhs, (0.0, step.duration), z0, method="DOP853", rtol=walker.rtol, atol=walker.atol
    )
    if sol.status != 0:
        raise SolverError(f"variational equations not integrated: {sol.message}")
    y_minus = walker.joint_state(step.before)  # on the touchdown surface (event root)
    return StepLinearisation(
        transition=sol.y[_N:, -1].reshape(_N, _N),
        saltation=touchdown_saltation(walker, y_minus),
        impact=impact_jacobian(walker.biped, y_minus, walker.lock_knee),
        duration=step.duration,
        after=walker.joint_state(step.after),
    )


def step_jacobian(walker: Walker, y0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """DP (8 x 8) of the passive step map at joint state y0, and P(y0) (see :func:`linearise_step`).

    Raises:
        InputError: the walker's torque law is not :class:`~pinbiped.control.Passive`.
        SolverError: the step ends in a fall.
    """
    lin = linearise_step(walker, y0)
    return lin.jacobian, lin.after
