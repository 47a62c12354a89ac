"""Joint-torque laws for the forward simulation: the plan replayed, tracked, or none.

Every law maps (phase time t [s] since the last impact, q [rad], q' [rad/s])
to Pinocchio joint torques τ [N m]. The reference is the planned step: the
exact Hermite trajectory (extrapolated past T if a step runs long).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .model import Biped
from .problem import GaitProblem

__all__ = ["CONTROLS", "ComputedTorque", "Controller", "FeedForward", "Passive", "Plan"]

#: The torque laws of the forward simulation (``--control``).
CONTROLS = ("feedforward", "feedback", "passive")


@dataclass(frozen=True)
class Plan:
    """The planned step in joint coordinates, from a solved problem's x."""

    problem: GaitProblem
    x: np.ndarray

    @property
    def biped(self) -> Biped:
        """The biped the plan was solved for."""
        return self.problem.biped

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Planned q, q', q'' at phase time t [rad, rad/s, rad/s²]."""
        tt = np.array([t])
        q, v, a = (self.problem.joint_trajectory(tt, self.x, d)[0] for d in range(3))
        return q, v, a

    def torque(self, t: float) -> np.ndarray:
        """Planned torque τ(t) = RNEA(q_d, q_d', q_d'') [N m]."""
        q, v, a = self.reference(t)
        return np.asarray(pin.rnea(self.biped.model, self.biped.data, q, v, a))

    def initial_state(self) -> np.ndarray:
        """(q, q') at t = 0: just after the impact, relabelled."""
        q, v, _ = self.reference(0.0)
        return np.concatenate([q, v])


class Controller:
    """A torque law τ(t, q, q')."""

    name = "controller"

    def __call__(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def describe(self) -> dict[str, object]:
        """Its settings, for walk.json."""
        return {"control": self.name}


class Passive(Controller):
    """Zero torque: passive dynamics."""

    name = "passive"

    def __call__(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        return np.zeros_like(q)


@dataclass
class FeedForward(Controller):
    """The plan's torques replayed open loop, by phase time."""

    plan: Plan
    name = "feedforward"

    def __call__(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        return self.plan.torque(t)


@dataclass
class ComputedTorque(Controller):
    """τ = M(q) (q_d'' + K_d (q_d' - q') + K_p (q_d - q)) + h(q, q'): tracking the plan.

    Attributes:
        kp: Proportional gain [1/s²].
        kd: Derivative gain [1/s].
    """

    plan: Plan
    kp: float = 400.0
    kd: float = 40.0
    name = "feedback"

    def __call__(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        q_d, v_d, a_d = self.plan.reference(t)
        a = a_d + self.kd * (v_d - v) + self.kp * (q_d - q)
        return np.asarray(pin.rnea(self.plan.biped.model, self.plan.biped.data, q, v, a))

    def describe(self) -> dict[str, object]:
        """Its settings, for walk.json: the gains kp [1/s²] and kd [1/s]."""
        return {"control": self.name, "kp": self.kp, "kd": self.kd}
