"""The hybrid walker: swing dynamics (``pin.aba``), touchdown events, impact, foot exchange.

A step runs from just after one impact to the next touchdown, found by an
event on the swing toe's height above the ground; the impact map and the
foot exchange of the core path give the next step's initial state. Falls end
a step: the stance foot lifting (normal ground force < 0), the hip sinking
below a threshold, the toe scuffing the ground behind the stance foot, no
touchdown in time, or an impact the old stance foot cannot leave.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from .control import Controller
from .errors import SolverError
from .impact import impact
from .model import N_LINKS, Biped, exchange_angles
from .problem import locked_joints

__all__ = ["Step", "Walker", "return_map", "swing_dynamics"]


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
    ) -> None:
        self.biped, self.controller, self.lock_knee = biped, controller, lock_knee
        self.locked = locked_joints(lock_knee)
        self.normal = np.array([np.sin(slope), np.cos(slope)])
        self.tangent = np.array([np.cos(slope), -np.sin(slope)])
        self.max_duration = max_duration
        leg = sum(link.length for link in biped.links[:2])
        self.hip_min = 0.5 * leg if hip_min is None else hip_min
        self.rtol, self.atol = rtol, atol
        self._rhs = swing_dynamics(biped, controller, self.locked)

    def _acceleration(self, t: float, y: np.ndarray) -> np.ndarray:
        return self._rhs(t, y)

    def _events(self) -> list[Callable[[float, np.ndarray], float]]:
        model, data, biped = self.biped.model, self.biped.data, self.biped

        def toe(t: float, y: np.ndarray) -> float:
            pin.framesForwardKinematics(model, data, y[:N_LINKS])
            return float(self.normal @ data.oMf[biped.toe_id].translation[[0, 2]])

        def hip(t: float, y: np.ndarray) -> float:
            pin.forwardKinematics(model, data, y[:N_LINKS])
            return float(self.normal @ data.oMi[3].translation[[0, 2]] - self.hip_min)

        def lift(t: float, y: np.ndarray) -> float:
            acc = self._acceleration(t, y)[N_LINKS:]
            return float(self.normal @ biped.ground_reaction(y[:N_LINKS], y[N_LINKS:], acc))

        for event in (toe, hip, lift):
            event.terminal = True  # type: ignore[attr-defined]
            event.direction = -1.0  # type: ignore[attr-defined]
        return [toe, hip, lift]

    def step(self, y0: np.ndarray, samples: int = 0) -> Step:
        """Simulate one step from joint state y0 = (q, q') just after an impact."""
        biped = self.biped
        sol = solve_ivp(
            self._acceleration,
            (0.0, self.max_duration),
            y0,
            method="DOP853",
            rtol=self.rtol,
            atol=self.atol,
            events=self._events(),
            dense_output=samples > 0,
        )
        t_end, y_end = float(sol.t[-1]), sol.y[:, -1]
        theta = biped.to_absolute(y_end[:N_LINKS])
        before = np.concatenate([theta, biped.rates_to_absolute(y_end[N_LINKS:])])
        landing = biped.toe(theta)
        t = np.linspace(0.0, t_end, samples) if samples else np.array([t_end])
        angles = (
            np.array([biped.to_absolute(sol.sol(ti)[:N_LINKS]) for ti in t])
            if samples
            else theta[None]
        )
        fell = None
        if sol.status != 1:
            fell = "no touchdown"
        elif len(sol.t_events[1]) or len(sol.t_events[2]):
            fell = "hip below threshold" if len(sol.t_events[1]) else "stance foot lifts"
        elif self.tangent @ landing <= 0.0:
            fell = "toe scuffs the ground behind the stance foot"
        if fell is not None:
            return Step(t_end, fell, before, None, None, landing, t, angles)
        hit = impact(biped, theta, before[N_LINKS:], self.lock_knee)
        if self.normal @ hit.foot_velocity < 0.0 or self.normal @ hit.impulse < 0.0:
            fell = "the old stance foot does not leave the ground at impact"
        after = np.concatenate([exchange_angles(theta), hit.velocity_after])
        return Step(t_end, fell, before, after, hit.impulse, landing, t, angles)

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
