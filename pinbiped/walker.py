"""The hybrid walker: swing dynamics (``pin.aba``), touchdown events, impact, foot exchange.

A step runs from just after one impact to the next touchdown, found by an
event on the swing toe's height above the ground; the impact map and the
foot exchange of the core path give the next step's initial state. Falls end
a step: the stance foot lifting (normal ground force < 0), the hip sinking
below a threshold, the toe scuffing the ground, no touchdown in time, or an
impact the old stance foot cannot leave.

Toe clearance (``clearance``):

* ``"on"``: the first downward crossing of the ground by the swing toe ends
  the step, as a touchdown if the toe is ahead of the stance foot, else as a
  fall ("toe scuffs the ground behind the stance foot").
* ``"off"``: the swing toe may pass through the ground; only a downward
  crossing ahead of the stance foot (along the slope) is a touchdown. This is
  the compass-gait literature's convention (Garcia et al. 1998, Goswami et
  al. 1998): a rigid leg cannot clear the ground as it swings past the
  stance leg, and the scuffing of early swing is ignored.
* ``"ahead"``: as ``"off"`` while the toe is behind the stance foot; once it
  is ahead, the toe must be clear (a toe below the ground as it passes the
  stance foot is a fall) and its first downward crossing is the touchdown.

"Ahead" means ahead by more than ``AHEAD_MARGIN`` (1 %) of the leg length:
a rigid swing leg passes the stance foot exactly at the ground (both legs
then coincide), where the toe height has a double root when that happens at
mid-stance; 1 % further on its sign is clear. With ``"off"`` and ``"ahead"``
a step integrates in phases: until the toe is that far ahead (an event on its
distance along the slope); with ``"off"``, if the toe is then below the
ground, until it comes out; then until touchdown. The flow is the same smooth
one across the switches.

The impact is the QP of :func:`pinbiped.impact.impact`; where proxsuite does
not solve it (mass matrices conditioned worse than about 1e9, as with the
near-massless legs of the simplest walking model), the same equality-
constrained problem is solved directly (:func:`pinbiped.impact.impact_kkt`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from .control import Controller
from .errors import InputError, SolverError
from .impact import ImpactResult, impact, impact_kkt
from .model import N_LINKS, Biped, exchange_angles
from .problem import locked_joints

__all__ = ["CLEARANCE_MODES", "Step", "Walker", "return_map", "state_at", "swing_dynamics"]

#: What a swing toe below the ground means for the walker (``--clearance``).
CLEARANCE_MODES = ("on", "off", "ahead")
SCUFF_TOLERANCE = 1e-9  # m: toe heights within this of the ground count as on it
AHEAD_MARGIN = 0.01  # of the leg length: how far ahead the toe must be to arm the touchdown


def swing_dynamics(
    biped: Biped,
    torque: Callable[[float, np.ndarray, np.ndarray], np.ndarray],
    locked: tuple[int, ...] = (),
) -> Callable[[float, np.ndarray], np.ndarray]:
    """Right-hand side d/dt (q, q') for joint torques ``torque(t, q, q')`` [N m] (Pinocchio's sign).

    Joints in ``locked`` are rigid: their rates and accelerations stay zero.
    """
    model, data = biped.model, biped.data
    free = np.array([j for j in range(N_LINKS) if j not in locked])

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        q, v = y[:N_LINKS], y[N_LINKS:]
        tau = torque(t, q, v)
        if not locked:
            acc = pin.aba(model, data, q, v, tau)
        else:
            mass = pin.crba(model, data, q)
            bias = pin.nonLinearEffects(model, data, q, v)
            acc = np.zeros(N_LINKS)
            acc[free] = np.linalg.solve(mass[np.ix_(free, free)], (tau - bias)[free])
        return np.concatenate([v, acc])

    return rhs


@dataclass(frozen=True)
class Step:
    """One simulated step, from just after an impact to the next one (or a fall).

    Attributes:
        duration: Touchdown time found by the event, or time of the fall [s].
        fell: Why the biped fell in this step, or None.
        before: Absolute angles and rates (θ, θ') just before the impact [rad, rad/s].
        after: (θ+, θ'+) just after the impact, relabelled for the next step.
        impulse: Ground impulse on the new stance toe (Px, Pz) [N s].
        landing: Landing toe position relative to the stance foot (x, z) [m].
        t: Sample times of the step [s]; theta: absolute angles there [rad].
    """

    duration: float
    fell: str | None
    before: np.ndarray
    after: np.ndarray | None
    impulse: np.ndarray | None
    landing: np.ndarray
    t: np.ndarray
    theta: np.ndarray


class Walker:
    """Hybrid simulation of the biped: swing by ``pin.aba``, impact QP, foot exchange.

    Args:
        biped: The model.
        controller: The torque law (see :mod:`pinbiped.control`).
        lock_knee: Knee locks ("none", "stance", "both"), rigid in swing and impact.
        slope: Ground slope, positive downhill [rad].
        max_duration: A step longer than this is a fall ("no touchdown") [s].
        hip_min: A hip lower than this above the ground is a fall [m].
        rtol, atol: Tolerances of the DOP853 integration.
        clearance: "on", "off" or "ahead": when the swing toe may be below the
            ground (see the module docstring).

    Raises:
        InputError: for an unknown ``clearance``.
    """

    def __init__(
        self,
        biped: Biped,
        controller: Controller,
        lock_knee: str = "none",
        slope: float = 0.0,
        max_duration: float = 2.0,
        hip_min: float | None = None,
        rtol: float = 1e-10,
        atol: float = 1e-11,
        clearance: str = "on",
    ) -> None:
        if clearance not in CLEARANCE_MODES:
            raise InputError(
                f"clearance must be one of {', '.join(CLEARANCE_MODES)}, got {clearance!r}"
            )
        self.biped, self.controller, self.lock_knee = biped, controller, lock_knee
        self.clearance = clearance
        self.locked = locked_joints(lock_knee)
        self.slope = slope
        self.normal = np.array([np.sin(slope), np.cos(slope)])
        self.tangent = np.array([np.cos(slope), -np.sin(slope)])
        self.max_duration = max_duration
        leg = sum(link.length for link in biped.links[:2])
        self.hip_min = 0.5 * leg if hip_min is None else hip_min
        self.ahead_margin = AHEAD_MARGIN * leg
        self.rtol, self.atol = rtol, atol
        self._rhs = swing_dynamics(biped, controller, self.locked)

    def _acceleration(self, t: float, y: np.ndarray) -> np.ndarray:
        return self._rhs(t, y)

    def toe_position(self, q: np.ndarray) -> np.ndarray:
        """Swing toe (x, z) relative to the stance ankle at joint angles q [m]."""
        model, data = self.biped.model, self.biped.data
        pin.framesForwardKinematics(model, data, q)
        return np.asarray(data.oMf[self.biped.toe_id].translation[[0, 2]]).copy()

    def _events(self) -> list[Callable[[float, np.ndarray], float]]:
        """Terminal events: toe height (down), hip height (down), normal force (down),
        toe distance ahead of the stance foot along the slope past the margin (up), toe
        height (up)."""
        model, data, biped = self.biped.model, self.biped.data, self.biped

        def toe(t: float, y: np.ndarray) -> float:
            return float(self.normal @ self.toe_position(y[:N_LINKS]))

        def hip(t: float, y: np.ndarray) -> float:
            pin.forwardKinematics(model, data, y[:N_LINKS])
            return float(self.normal @ data.oMi[3].translation[[0, 2]] - self.hip_min)

        def lift(t: float, y: np.ndarray) -> float:
            acc = self._acceleration(t, y)[N_LINKS:]
            return float(self.normal @ biped.ground_reaction(y[:N_LINKS], y[N_LINKS:], acc))

        def ahead(t: float, y: np.ndarray) -> float:
            return float(self.tangent @ self.toe_position(y[:N_LINKS]) - self.ahead_margin)

        def rise(t: float, y: np.ndarray) -> float:
            return toe(t, y)

        for event in (toe, hip, lift, ahead, rise):
            event.terminal = True  # type: ignore[attr-defined]
            event.direction = -1.0  # type: ignore[attr-defined]
        ahead.direction = rise.direction = 1.0  # type: ignore[attr-defined]
        return [toe, hip, lift, ahead, rise]

    def _toe_entering(self, y: np.ndarray) -> bool:
        """Whether the swing toe is below the ground, or at it and moving into it."""
        q, v = y[:N_LINKS], y[N_LINKS:]
        height = float(self.normal @ self.toe_position(q))
        if abs(height) > SCUFF_TOLERANCE:
            return height < 0.0
        model, data = self.biped.model, self.biped.data
        jac = pin.computeFrameJacobian(model, data, q, self.biped.toe_id, pin.LOCAL_WORLD_ALIGNED)
        return float(self.normal @ (jac[[0, 2]] @ v)) < 0.0

    def _integrate(
        self, y0: np.ndarray, t0: float, first: Callable[[float, np.ndarray], float], dense: bool
    ) -> Any:
        """DOP853 from (t0, y0) until ``first`` or a fall event (hip, lift) or max_duration."""
        _, hip, lift, _, _ = self._events()
        return solve_ivp(
            self._acceleration,
            (t0, self.max_duration),
            y0,
            method="DOP853",
            rtol=self.rtol,
            atol=self.atol,
            events=[first, hip, lift],
            dense_output=dense,
        )

    def swing(self, y0: np.ndarray, dense: bool = False) -> tuple[list[Any], str | None]:
        """Integrate the swing from joint state y0 to touchdown (or a fall).

        Returns the solve_ivp solutions of the phases and why the biped fell,
        or None; the last point of the last solution is the touchdown. With
        clearance "on" there is one phase. With "off" and "ahead": until the
        toe is ahead of the stance foot (by the margin); with "off", if the
        toe is then below the ground or entering it, until it comes out (with
        "ahead" that is a fall); then until the toe comes down to the ground.
        """
        toe, _, _, ahead, rise = self._events()
        sols: list[Any] = []
        t0, y = 0.0, np.asarray(y0, dtype=float)
        phases = []
        if self.clearance != "on" and ahead(0.0, y) <= 0.0:
            phases.append(ahead)
        phases.append(toe)
        while phases:
            first = phases.pop(0)
            if first is toe and self.clearance != "on" and self._toe_entering(y):
                if self.clearance == "ahead":
                    return sols, "toe scuffs the ground ahead of the stance foot"
                phases[:0] = [rise, toe]
                continue
            sols.append(self._integrate(y, t0, first, dense))
            fell = _fall(sols[-1])
            if fell is not None:
                return sols, fell
            t0, y = float(sols[-1].t[-1]), sols[-1].y[:, -1]
        return sols, None

    def step(self, y0: np.ndarray, samples: int = 0) -> Step:
        """Simulate one step from joint state y0 = (q, q') just after an impact."""
        biped = self.biped
        sols, fell = self.swing(y0, dense=samples > 0)
        if sols:
            t_end, y_end = float(sols[-1].t[-1]), sols[-1].y[:, -1]
        else:  # fell before any integration (clearance "ahead", the toe starts in the ground)
            t_end, y_end = 0.0, np.asarray(y0, dtype=float)
        theta = biped.to_absolute(y_end[:N_LINKS])
        before = np.concatenate([theta, biped.rates_to_absolute(y_end[N_LINKS:])])
        landing = biped.toe(theta)
        t = np.linspace(0.0, t_end, samples) if samples else np.array([t_end])
        angles = (
            np.array([biped.to_absolute(state_at(sols, ti)[:N_LINKS]) for ti in t])
            if samples and sols
            else np.repeat(theta[None], len(t), axis=0)
        )
        if fell is None and self.tangent @ landing <= 0.0:
            fell = "toe scuffs the ground behind the stance foot"
        if fell is not None:
            return Step(t_end, fell, before, None, None, landing, t, angles)
        hit = self.impact(theta, before[N_LINKS:])
        if self.normal @ hit.foot_velocity < 0.0 or self.normal @ hit.impulse < 0.0:
            fell = "the old stance foot does not leave the ground at impact"
        after = np.concatenate([exchange_angles(theta), hit.velocity_after])
        return Step(t_end, fell, before, after, hit.impulse, landing, t, angles)

    def impact(self, theta: np.ndarray, dtheta: np.ndarray) -> ImpactResult:
        """The impact at touchdown posture θ [rad] with rates θ' [rad/s], knees as locked.

        The QP (proxsuite); where it is not solved (a badly conditioned mass
        matrix), the same problem by a direct KKT solve.
        """
        try:
            return impact(self.biped, theta, dtheta, self.lock_knee)
        except SolverError:
            return impact_kkt(self.biped, theta, dtheta, self.lock_knee)

    def joint_state(self, state: np.ndarray) -> np.ndarray:
        """Joint state (q, q') from absolute (θ, θ')."""
        b = self.biped
        return np.concatenate([b.to_joint(state[:N_LINKS]), b.rates_to_joint(state[N_LINKS:])])

    def step_map(self, y0: np.ndarray) -> np.ndarray:
        """The return map P: joint state just after one impact -> just after the next."""
        step = self.step(y0)
        if step.after is None:
            raise SolverError(f"the step of the return map ended in a fall: {step.fell}")
        return self.joint_state(step.after)


def _fall(sol: Any) -> str | None:
    """Why a phase's integration ended in a fall (events 1 hip, 2 lift), or None."""
    if sol.status != 1:
        return "no touchdown"
    if len(sol.t_events[1]):
        return "hip below threshold"
    if len(sol.t_events[2]):
        return "stance foot lifts"
    return None


def state_at(sols: list[Any], t: float) -> np.ndarray:
    """The joint state at time t [s] from the dense outputs of a step's phases (Walker.swing)."""
    for sol in sols[:-1]:
        if t <= sol.t[-1]:
            return np.asarray(sol.sol(t))
    return np.asarray(sols[-1].sol(t))


def return_map(
    step_map: Callable[[np.ndarray], np.ndarray],
    y_star: np.ndarray,
    coordinates: np.ndarray | None = None,
    eps: float = 1e-6,
) -> tuple[np.ndarray, np.ndarray]:
    """Jacobian of a step-to-step map at y* by central differences, and its eigenvalues.

    Args:
        step_map: State just after one impact -> just after the next.
        y_star: The (near) fixed point.
        coordinates: Indices of y perturbed and read (default: all).
        eps: Difference step.
    """
    idx = np.arange(len(y_star)) if coordinates is None else np.asarray(coordinates)
    cols = []
    for i in idx:
        plus, minus = y_star.copy(), y_star.copy()
        plus[i] += eps
        minus[i] -= eps
        cols.append((step_map(plus)[idx] - step_map(minus)[idx]) / (2 * eps))
    jac = np.column_stack(cols)
    return jac, np.linalg.eigvals(jac)
