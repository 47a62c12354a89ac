"""Actuator limits of a biped's joints: effort, velocity and position range.

The 4-link model's joints are roles (stance ankle, stance knee, hip, swing
knee) that the two legs exchange every step, so a limit of a leg URDF's chain
joint is a limit of its role, and a whole robot's joint (``--urdf ROBOT --leg``)
limits every role its leg plays: each robot joint's angle is an affine function
c·θ + d of the 4-link angles θ in each role (:meth:`~pinbiped.robot_motion.RobotMotion.affine`, the
trunk upright), its rate c·θ', and its torque one of the 4-link torques u
(hips ±u3, knees u2 when standing and u4 when swinging, the ankle u1).

:class:`ActuatorLimits` holds the limits in that form; :func:`urdf_limits`
reads them from the model's URDF (Pinocchio's ``effortLimit``,
``velocityLimit``, ``lower/upperPositionLimit``) or the robot it was reduced
from. A limit of 0 or below is a URDF's "not declared" and left out.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from .errors import InputError
from .model import N_LINKS, Biped

__all__ = [
    "ROLES",
    "ActuatorLimits",
    "JointLimit",
    "actuator_limits",
    "torque_limits",
    "urdf_limits",
]

#: The four actuated joints, u1..u4, in the paper's order.
ROLES = ("stance ankle", "stance knee", "hip", "swing knee")


@dataclass(frozen=True)
class JointLimit:
    """The position range and speed of one joint coordinate c·θ + d of the 4-link angles.

    Attributes:
        name: The joint (and its role, for a robot's joint).
        coefficients: c, over the absolute angles θ1..θ4 [-].
        offset: d [rad].
        lower, upper: The coordinate's range [rad]; infinite where not limited.
        velocity: The largest |c·θ'| [rad/s]; infinite where not limited.
    """

    name: str
    coefficients: tuple[float, float, float, float]
    offset: float
    lower: float = -np.inf
    upper: float = np.inf
    velocity: float = np.inf

    def as_dict(self) -> dict[str, Any]:
        """The limit as gait.json's ``problem.limits.joints`` entry (SI units)."""
        return {
            "name": self.name,
            "coefficients": list(self.coefficients),
            "offset": self.offset,
            "lower": _finite_or_none(self.lower),
            "upper": _finite_or_none(self.upper),
            "velocity": _finite_or_none(self.velocity),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> JointLimit:
        """The limit of an :meth:`as_dict` entry; InputError if it is malformed."""
        try:
            c = tuple(float(v) for v in d["coefficients"])
            out = cls(
                str(d["name"]),
                (c[0], c[1], c[2], c[3]),
                float(d["offset"]),
                _none_to(d.get("lower"), -np.inf),
                _none_to(d.get("upper"), np.inf),
                _none_to(d.get("velocity"), np.inf),
            )
        except (KeyError, TypeError, ValueError, IndexError):
            raise InputError(f"a joint limit record is malformed: {d!r}") from None
        if len(c) != N_LINKS or not all(np.isfinite([*c, out.offset])):
            raise InputError(f"a joint limit record is malformed: {d!r}")
        return out


@dataclass(frozen=True)
class ActuatorLimits:
    """Torque limits of the four roles and position/velocity limits of joint coordinates.

    Attributes:
        torque: The largest |u_i| of the stance ankle, stance knee, hip and swing knee
            [N m]; infinite where not limited.
        joints: The position and velocity limits.
        source: Where they came from ("--torque-limit", a URDF path).
    """

    torque: tuple[float, float, float, float] = (np.inf,) * 4
    joints: tuple[JointLimit, ...] = ()
    source: str = ""

    def __post_init__(self) -> None:
        t = np.asarray(self.torque, dtype=float)
        if t.shape != (N_LINKS,) or np.any(np.isnan(t)) or np.any(t <= 0):
            raise InputError(f"torque limits must be 4 positive numbers [N m], got {self.torque}")
        for j in self.joints:
            if not (j.lower < j.upper and j.velocity > 0):
                raise InputError(
                    f"joint limit of {j.name}: needs lower < upper and a positive velocity, "
                    f"got {j.lower}, {j.upper}, {j.velocity}"
                )

    @property
    def empty(self) -> bool:
        """No limit at all."""
        return bool(np.all(np.isinf(self.torque))) and not self.joints

    def describe(self) -> str:
        """The limits, one line for the torques and one per joint coordinate."""
        torque = ", ".join(
            f"{role} {v:g}" for role, v in zip(ROLES, self.torque, strict=True) if np.isfinite(v)
        )
        lines = [f"limits from {self.source}: torque [N m] {torque or 'none'}"]
        for j in self.joints:
            lines.append(f"  {j.name}: [{j.lower:g}, {j.upper:g}] rad, {j.velocity:g} rad/s")
        return "\n".join(lines)

    def as_dict(self) -> dict[str, Any]:
        """The limits as gait.json's ``problem.limits`` (an infinite bound as null)."""
        return {
            "source": self.source,
            "torque": [_finite_or_none(v) for v in self.torque],
            "joints": [j.as_dict() for j in self.joints],
        }

    @classmethod
    def from_dict(cls, d: Any) -> ActuatorLimits:
        """The limits of a gait.json ``problem.limits``; InputError if it is malformed."""
        if not isinstance(d, dict) or "torque" not in d or "joints" not in d:
            raise InputError(f"problem.limits must be an object with torque and joints, got {d!r}")
        if not isinstance(d["joints"], list) or not isinstance(d["torque"], list):
            raise InputError("problem.limits.torque and problem.limits.joints must be lists")
        try:
            torque = [_none_to(v, np.inf) for v in d["torque"]]
        except (TypeError, ValueError):
            raise InputError(f"problem.limits.torque is malformed: {d.get('torque')!r}") from None
        if len(torque) != N_LINKS:
            raise InputError(f"problem.limits.torque needs 4 entries, got {len(torque)}")
        joints = tuple(
            JointLimit.from_dict(j) if isinstance(j, dict) else JointLimit.from_dict({})
            for j in d["joints"]
        )
        t = (torque[0], torque[1], torque[2], torque[3])
        return cls(t, joints, str(d.get("source", "")))


def _finite_or_none(v: float) -> float | None:
    return float(v) if np.isfinite(v) else None


def _none_to(v: Any, default: float) -> float:
    if v is None:
        return default
    if isinstance(v, bool) or not isinstance(v, int | float) or np.isnan(v):
        raise ValueError(v)
    return float(v)


def torque_limits(values: list[float]) -> ActuatorLimits:
    """``--torque-limit N_M`` (one number for every role, or four) [N m]."""
    if len(values) not in (1, N_LINKS) or not all(np.isfinite(values)) or min(values) <= 0:
        raise InputError(
            f"--torque-limit takes one or four positive numbers [N m], got "
            f"{' '.join(f'{v:g}' for v in values)}"
        )
    t = [float(v) for v in values] * (N_LINKS // len(values))
    return ActuatorLimits((t[0], t[1], t[2], t[3]), (), "--torque-limit")


def _declared(value: float) -> float:
    """A URDF limit, or inf where it is 0 or below (not declared) or absurdly large."""
    return float(value) if 0 < value < 1e10 else np.inf


def urdf_limits(biped: Biped) -> ActuatorLimits:
    """The limits the biped's URDF declares, or those of the robot it was reduced from."""
    record = biped.reduction
    if record is not None and record.get("other_leg"):
        return _robot_limits(record)
    model = biped.model
    torque, joints = [], []
    for i in range(N_LINKS):
        joint = model.joints[i + 1]
        torque.append(_declared(model.effortLimit[joint.idx_v]))
        lower, upper = model.lowerPositionLimit[joint.idx_q], model.upperPositionLimit[joint.idx_q]
        c = biped.S_inv[i]  # q_i = S⁻¹ (θ - θ_off)
        joints.append(
            JointLimit(
                f"{model.names[i + 1]} ({ROLES[i]})",
                (float(c[0]), float(c[1]), float(c[2]), float(c[3])),
                float(-c @ biped.theta_offset),
                float(lower) if np.isfinite(lower) and lower > -1e10 else -np.inf,
                float(upper) if np.isfinite(upper) and upper < 1e10 else np.inf,
                _declared(model.velocityLimit[joint.idx_v]),
            )
        )
    return ActuatorLimits((torque[0], torque[1], torque[2], torque[3]), tuple(joints), biped.source)


def _robot_limits(record: dict[str, Any]) -> ActuatorLimits:
    """A reduced robot's limits: each leg's hip and knee in both roles, the ankles' efforts."""
    from .robot_motion import RobotMotion

    robot = RobotMotion(record)
    model: pin.Model = robot.model
    torque = [np.inf] * N_LINKS
    joints = []
    for leg, names in enumerate(robot.leg_names):
        ids = [model.getJointId(n) for n in names]
        effort = [_declared(model.effortLimit[model.joints[j].idx_v]) for j in ids]
        torque[2] = min(torque[2], effort[0])  # both hips drive ±u3
        torque[1] = min(torque[1], effort[1])  # the stance knee u2
        torque[3] = min(torque[3], effort[1])  # the swing knee u4
        if len(ids) == 3:
            torque[0] = min(torque[0], effort[2])  # the stance ankle u1
        for stands in (True, False):
            for name, (c, d) in robot.affine(leg, stands).items():
                joint = model.joints[model.getJointId(name)]
                role = "stance" if stands else "swing"
                joints.append(
                    JointLimit(
                        f"{name} ({role})",
                        (float(c[0]), float(c[1]), float(c[2]), float(c[3])),
                        d,
                        float(model.lowerPositionLimit[joint.idx_q]),
                        float(model.upperPositionLimit[joint.idx_q]),
                        _declared(model.velocityLimit[joint.idx_v]),
                    )
                )
    limit = (torque[0], torque[1], torque[2], torque[3])
    return ActuatorLimits(limit, tuple(joints), str(record["urdf"]))


def actuator_limits(
    biped: Biped, mode: str = "none", torque: list[float] | None = None
) -> ActuatorLimits | None:
    """The limits of ``--limits MODE`` ("none" or "urdf") and ``--torque-limit``, the
    tighter of the two for each torque; None if neither is given."""
    if mode not in ("none", "urdf"):
        raise InputError(f"--limits must be none or urdf, got {mode!r}")
    parts = [torque_limits(torque)] if torque is not None else []
    if mode == "urdf":
        parts.append(urdf_limits(biped))
    if not parts:
        return None
    tight = np.min([p.torque for p in parts], axis=0)
    return ActuatorLimits(
        (float(tight[0]), float(tight[1]), float(tight[2]), float(tight[3])),
        tuple(j for p in parts for j in p.joints),
        ", ".join(p.source for p in parts),
    )
