"""A 4-link gait played on the whole robot it was reduced from (:mod:`pinbiped.robots`).

The reduced model's thigh is the robot's hip -> knee line and its shank the knee
-> sole line, in the sagittal plane normal to the hip pitch axis (front: the
root's +x, up: away from the sole). With the trunk upright (the root fixed at
the posture), a leg's hip pitch angle turns its thigh in that plane and its knee
turns the shank against the thigh, each by its axis' sign against the plane's
normal; so from the 4-link angles (the stance leg's thigh hip -> knee at θ2 + π,
shank knee -> sole at θ1 + π; the swing leg's at θ3 and θ4):

    q_hip = q0_hip + s_hip (φ_thigh - φ_thigh0)
    q_knee = q0_knee + s_knee ((φ_shank - φ_thigh) - (φ_shank0 - φ_thigh0))

and every other joint (the ankles included: the model's foot is rigid on the
shank) stays at the posture q0. The torques follow the 4-link torques u (on link
i from link i-1, about the plane's normal): a trunk without rotational inertia
(dropped, or a point mass at the hip) takes none, so the swing hip drives u3
and the stance hip -u3; the swing knee u4, the stance knee -u2, the stance ankle
-u1, each times its joint's sign.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from .errors import InputError, PinbipedError
from .robots import SagittalLeg, load_robot, revolute_joints, robot_urdf, sagittal_leg

__all__ = ["RobotMotion"]


def _wrap(angle: np.ndarray) -> np.ndarray:
    return np.asarray(np.angle(np.exp(1j * angle)))


class RobotMotion:
    """The whole robot of a reduction (gait.json's ``model.reduced_from``).

    Args:
        origin: The reduction record (:func:`pinbiped.robots.reduction`) with both legs.
    """

    def __init__(self, origin: dict[str, Any]) -> None:
        self.origin = origin
        self.urdf = robot_urdf(origin["urdf"])
        self.leg_names = (list(origin["leg"]), list(origin["other_leg"]))
        ends = (origin.get("end_frame"), origin.get("other_end_frame"))
        try:
            self.model = load_robot(self.urdf)
            self.legs: tuple[SagittalLeg, ...] = tuple(
                sagittal_leg(
                    self.model, names, origin.get("posture"), end, origin.get("sole_depth")
                )
                for names, end in zip(self.leg_names, ends, strict=True)
            )
        except PinbipedError as exc:
            raise InputError(f"the robot the gait's model was reduced from: {exc}") from None
        first = self.legs[0]
        axis, ahead = first.axes[0], np.array([1.0, 0.0, 0.0])
        front = ahead - (ahead @ axis) * axis
        self.front = front / np.linalg.norm(front)
        up = np.cross(axis, self.front)
        self.up = up * np.sign(up @ (first.hip - first.contact))
        self.normal = np.cross(self.up, self.front)  # the 4-link model's +y
        self.q0 = first.q0

    def _angle(self, d: np.ndarray) -> float:
        return float(np.arctan2(d @ self.front, d @ self.up))

    def joints(
        self, theta: list[np.ndarray], u: np.ndarray, stance: np.ndarray
    ) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
        """Every revolute joint by name: (q, q', q'', torque) over the samples [rad, rad/s,
        rad/s², N m]; torque NaN where the model has none.

        Args:
            theta: The 4-link angles and their first two derivatives (each n x 4).
            u: The 4-link torques (n x 4, paper sign).
            stance: Which leg stands at each sample (0: ``leg``, 1: ``other_leg``).
        """
        n = len(stance)
        out: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}
        for name in revolute_joints(self.model):
            q = np.full(n, self.q0[self.model.joints[self.model.getJointId(name)].idx_q])
            out[name] = (q, np.zeros(n), np.zeros(n), np.full(n, np.nan))
        for k, (names, leg) in enumerate(zip(self.leg_names, self.legs, strict=True)):
            signs = [float(np.sign(a @ self.normal)) for a in leg.axes]
            stands = stance == k
            roles = [self.affine(k, stand) for stand in (False, True)]
            torque = [
                signs[0] * np.where(stands, -u[:, 2], u[:, 2]),
                signs[1] * np.where(stands, -u[:, 1], u[:, 3]),
            ]
            for i, name in enumerate(names[:2]):
                (c_sw, d_sw), (c_st, d_st) = roles[0][name], roles[1][name]
                q0 = out[name][0]
                q = np.where(stands, theta[0] @ c_st + d_st, theta[0] @ c_sw + d_sw)
                dq, ddq = (np.where(stands, d @ c_st, d @ c_sw) for d in theta[1:3])
                out[name] = (q0 + _wrap(q - q0), dq, ddq, torque[i])
            if len(names) == 3:
                q, dq, ddq, _ = out[names[2]]
                out[names[2]] = (q, dq, ddq, np.where(stands, signs[2] * -u[:, 0], np.nan))
        return out

    def affine(self, leg: int, stands: bool) -> dict[str, tuple[np.ndarray, float]]:
        """The hip and knee angles of ``leg`` (0: ``leg``, 1: ``other_leg``) as c·θ + d of
        the 4-link angles [rad], in the stance or the swing role (the ankle stays at q0).

        The stance links' directions are reversed: its thigh hip -> knee is at θ2 + π and
        its shank knee -> sole at θ1 + π; the swing leg's at θ3 and θ4. The constant is
        taken within π of the posture's angle.
        """
        names, geometry = self.leg_names[leg], self.legs[leg]
        signs = [float(np.sign(a @ self.normal)) for a in geometry.axes]
        thigh0 = self._angle(geometry.knee - geometry.hip)
        shank0 = self._angle(geometry.contact - geometry.knee)
        thigh, shank, turn = (1, 0, np.pi) if stands else (2, 3, 0.0)
        e = np.eye(4)
        hip = (signs[0] * e[thigh], signs[0] * _wrap(np.array(turn - thigh0)))
        knee = (signs[1] * (e[shank] - e[thigh]), -signs[1] * (shank0 - thigh0))
        out = {}
        for name, (c, d) in zip(names[:2], (hip, knee), strict=False):
            q0 = self.q0[self.model.joints[self.model.getJointId(name)].idx_q]
            out[name] = (c, float(q0 + d))
        return out

    def configuration(self, theta: np.ndarray, stance: int) -> np.ndarray:
        """The robot's configuration q (Pinocchio's vector) at 4-link angles ``theta``."""
        zero = np.zeros((1, 4))
        moved = self.joints([theta[None, :], zero, zero], zero, np.array([stance]))
        q = self.q0.copy()
        for name, (angle, *_) in moved.items():
            q[self.model.joints[self.model.getJointId(name)].idx_q] = angle[0]
        return q

    def root_placement(self, hip: np.ndarray, stance: int) -> pin.SE3:
        """The robot's root in the walk's frame (x forward, y left, z up) with the stance
        leg's hip joint at ``hip`` (x, z) [m] and the trunk upright."""
        rotation = np.vstack([self.front, self.normal, self.up])  # root frame -> walk frame
        at = rotation @ self.legs[stance].hip
        return pin.SE3(rotation, np.array([hip[0], 0.0, hip[1]]) - np.array([at[0], 0.0, at[2]]))
