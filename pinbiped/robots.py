"""Sagittal 4-link leg models reduced from example-robot-data robots.

``robot_table(name)`` turns one leg of a real robot's URDF (as installed by the
``example-robot-data`` package; nothing is downloaded) into a :class:`~pinbiped.urdf.LegTable`:

1. Pinocchio loads the full URDF with the root link fixed; every joint except
   the leg's sagittal chain (hip pitch, knee, ankle pitch) is locked at the
   neutral configuration with ``pin.buildReducedModel``, which welds each
   locked body to its parent. At neutral both robots stand with straight legs.
2. The sagittal plane is the plane normal to the hip pitch axis (the human
   URDF is y-up with pitch axis z, Bolt's z-up with pitch axis y). Thigh = the
   hip joint's body (hip -> knee); shank = the knee's body and everything below
   it (lower leg, ankle, foot), welded at neutral: the foot is lumped into the
   shank and the ankle is rigid.
3. The shank ends at a contact point (the planar model's "toe") on the leg line
   at the sole, ``sole_depth`` below the ankle: the lowest point of the foot
   mesh below the ankle for the human (7.65 cm), the foot ball's radius for
   Bolt (1.6 cm; Bolt has a fixed ankle and a round foot). The leg length
   hip -> knee -> contact is so the hip height when standing straight.
4. Per segment, from its joint origins and its composite inertia: length l [m]
   = the in-plane distance from the upper joint to the lower one (contact
   point); a [m] = the in-plane COM offset along the segment from its upper
   joint; com_forward [m] = the in-plane offset perpendicular to it, positive
   toward the robot's front (+x of its root link for both robots); inertia
   [kg m^2] = the composite moment of inertia about the sagittal axis through
   the segment's COM (lateral offsets do not count).

Both legs are taken to be mirror images (``leg`` picks which one is measured).
``trunk="drop"`` keeps only the legs, as the paper's model; ``trunk="lump"``
puts everything that is not in either leg (pelvis, trunk, arms, head; Bolt's
body and hip-abduction shoulders) as a point mass at the hip [kg]: its height
above the hip and its own inertia are neglected.
"""

from __future__ import annotations

import importlib.metadata
import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from .adjustments import AXIS_TOLERANCE
from .errors import InputError, ModelError
from .urdf import LegTable, Segment

__all__ = [
    "LEGS",
    "ROBOTS",
    "TRUNK_OPTIONS",
    "SagittalLeg",
    "check_reduction",
    "load_robot",
    "reduce_robot",
    "reduction",
    "robot_table",
    "robot_urdf",
    "robots_dir",
    "sagittal_leg",
    "stored_reduction",
]

#: The example-robot-data robots with a built-in reduction (``--robot``).
ROBOTS = ("human", "bolt")
#: The trunk dropped, or lumped at the hip as a point mass (``--trunk``).
TRUNK_OPTIONS = ("drop", "lump")
#: The robot's leg the 4-link model is reduced from (``--leg``).
LEGS = ("left", "right")


@dataclass(frozen=True)
class _Spec:
    """Where one robot's leg is in its URDF; ``{}`` in a name is the side."""

    urdf: str  # relative to robots_dir()
    sides: tuple[str, str]  # left, right as spelled in the joint names
    chain: tuple[str, ...]  # hip pitch, knee, (ankle pitch): the joints kept
    contact_frame: str  # frame at the ankle (the bottom of the shank's rigid chain)
    sole_depth: float  # m: contact point below contact_frame, along the leg


_SPECS = {
    "human": _Spec(
        "human_description/robots/human.urdf",
        ("left", "right"),
        ("{}_hip_Z", "{}_knee_Z", "{}_ankle_Z"),
        "{}_foot",
        0.0765,
    ),
    "bolt": _Spec(
        "bolt_description/robots/bolt.urdf", ("L", "R"), ("F{}_HFE", "F{}_KFE"), "F{}_FOOT", 0.016
    ),
}
_FRONT = np.array([1.0, 0.0, 0.0])  # the robots' front, in their root-link frame


def robots_dir() -> Path:
    """The ``robots`` folder of the installed example-robot-data package."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        raise ModelError(
            "example-robot-data is not installed: pip install example-robot-data"
        ) from None
    return Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))


def _check(value: str, accepted: tuple[str, ...], what: str) -> None:
    if value not in accepted:
        raise InputError(f"unknown {what} {value!r}, expected one of {', '.join(accepted)}")


def _segment(
    inertia: pin.Inertia, upper: np.ndarray, lower: np.ndarray, axis: np.ndarray
) -> Segment:
    """A segment from its world inertia and joint points, in the plane normal to ``axis``."""
    plane = np.eye(3) - np.outer(axis, axis)
    along = plane @ (lower - upper)
    length = float(np.linalg.norm(along))
    if length < 1e-6:
        raise InputError(
            "--leg: a segment of the leg is not apart in the plane of the hip axis (0 m from "
            "its upper joint to its lower one): not a leg"
        )
    along /= length
    forward = np.cross(axis, along)
    if abs(forward @ _FRONT) < 0.99:
        raise ModelError("the robot's front (+x) is not in the sagittal plane, across the leg")
    forward *= np.sign(forward @ _FRONT)
    com = inertia.lever - upper
    moment = float(axis @ inertia.inertia @ axis)
    return Segment(length, inertia.mass, float(com @ along), moment, float(com @ forward))


def robot_table(name: str, trunk: str = "drop", leg: str = "left") -> LegTable:
    """The 4-link leg table of an example-robot-data robot (see the module docstring).

    Args:
        name: One of ``ROBOTS``.
        trunk: "drop" (legs only, hip_mass = 0) or "lump" (the rest of the robot
            as a point mass at the hip).
        leg: Which leg is measured, "left" or "right".

    Raises:
        InputError: for an unknown name, trunk option or leg.
    """
    _check(name, ROBOTS, "robot")
    _check(trunk, TRUNK_OPTIONS, "trunk option")
    _check(leg, LEGS, "leg")
    spec = _SPECS[name]
    model = pin.buildModelFromUrdf(str(robots_dir() / spec.urdf))
    side, other = spec.sides[LEGS.index(leg)], spec.sides[1 - LEGS.index(leg)]
    return reduce_robot(
        model,
        [j.format(side) for j in spec.chain],
        [j.format(other) for j in spec.chain],
        trunk,
        end_frame=spec.contact_frame.format(side),
        sole_depth=spec.sole_depth,
        name=f"{name}_{trunk}",
    )


_STORED = "example-robot-data:"  # a robot URDF named relative to robots_dir()


def reduction(
    urdf: str,
    leg: Sequence[str],
    other_leg: Sequence[str] | None,
    trunk: str,
    posture: Mapping[str, float] | None = None,
    end_frame: str | None = None,
    sole_depth: float | None = None,
    other_end_frame: str | None = None,
) -> dict[str, Any]:
    """Where a reduced model came from, as its URDF and gait.json record it
    (``model.reduced_from``): the whole robot's URDF, the two legs' joints, the trunk
    option, the locked joints' posture [rad] and the sole (each leg's end frame)."""
    return {
        "other_end_frame": other_end_frame,
        "urdf": urdf,
        "leg": list(leg),
        "other_leg": list(other_leg) if other_leg else None,
        "trunk": trunk,
        "posture": dict(posture or {}),
        "end_frame": end_frame,
        "sole_depth": sole_depth,
    }


def check_reduction(doc: object, where: str) -> dict[str, Any]:
    """A reduction record (:func:`reduction`) as read from a file, strictly checked."""

    def names(value: object) -> bool:
        return (
            isinstance(value, list)
            and 2 <= len(value) <= 3
            and all(isinstance(n, str) and n for n in value)
        )

    def depth(value: object) -> bool:
        number = isinstance(value, int | float) and not isinstance(value, bool)
        return value is None or (number and 0 <= value <= 10)  # type: ignore[operator]

    if not isinstance(doc, dict) or not {"urdf", "leg", "trunk"} <= set(doc):
        raise InputError(f"{where}: a reduction record needs urdf, leg and trunk")
    posture = doc.get("posture") or {}
    checks = {
        "urdf": isinstance(doc["urdf"], str) and bool(doc["urdf"]),
        "leg": names(doc["leg"]),
        "other_leg": doc.get("other_leg") is None or names(doc.get("other_leg")),
        "trunk": doc["trunk"] in TRUNK_OPTIONS,
        "posture": isinstance(posture, dict)
        and all(
            isinstance(k, str)
            and isinstance(v, int | float)
            and not isinstance(v, bool)
            and abs(v) <= 2 * np.pi
            for k, v in posture.items()
        ),
        "end_frame": doc.get("end_frame") is None or isinstance(doc.get("end_frame"), str),
        "other_end_frame": doc.get("other_end_frame") is None
        or isinstance(doc.get("other_end_frame"), str),
        "sole_depth": depth(doc.get("sole_depth")),
    }
    bad = [key for key, ok in checks.items() if not ok]
    if bad:
        raise InputError(f"{where}: its reduction record's {bad[0]} is malformed")
    return doc


def stored_reduction(name: str, trunk: str = "drop", leg: str = "left") -> dict[str, Any]:
    """:func:`reduction` of :func:`robot_table`'s model."""
    spec = _SPECS[name]
    side, other = spec.sides[LEGS.index(leg)], spec.sides[1 - LEGS.index(leg)]
    return reduction(
        _STORED + spec.urdf,
        [j.format(side) for j in spec.chain],
        [j.format(other) for j in spec.chain],
        trunk,
        end_frame=spec.contact_frame.format(side),
        sole_depth=spec.sole_depth,
        other_end_frame=spec.contact_frame.format(other),
    )


def robot_urdf(recorded: str) -> Path:
    """The whole robot's URDF named by a reduction (``example-robot-data:`` or a path)."""
    if recorded.startswith(_STORED):
        return robots_dir() / recorded[len(_STORED) :]
    return Path(recorded)


def load_robot(path: str | Path) -> pin.Model:
    """A whole robot's URDF as a Pinocchio model, root link fixed (raises ModelError)."""
    from .files import read_input
    from .model_class import _captured_stderr

    xml = read_input(path, "URDF", ModelError)
    try:
        with _captured_stderr() as said:
            model = pin.buildModelFromXML(xml)
    except (RuntimeError, ValueError) as exc:
        words = " ".join(" ".join(said).split())[:200]
        raise ModelError(f"{path}: not a URDF Pinocchio can read ({exc}; {words})") from None
    return model


_REVOLUTE = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned")


def revolute_joints(model: pin.Model) -> list[str]:
    """The names of the model's revolute joints (one angle with limits: not continuous,
    not prismatic), in model order."""
    return [
        str(model.names[j])
        for j in range(1, model.njoints)
        if model.joints[j].shortname() in _REVOLUTE
    ]


def _joint_ids(model: pin.Model, names: Sequence[str], option: str) -> list[int]:
    """The ids of a leg's hip pitch, knee (and ankle pitch) joints, a serial chain."""
    if not 2 <= len(names) <= 3:
        raise InputError(f"{option}: expected HIP,KNEE[,ANKLE] joint names, got {len(names)}")
    twice = sorted({n for n in names if list(names).count(n) > 1})
    if twice:
        raise InputError(f"{option}: joint {twice[0]!r} given twice; a leg has 2 or 3 joints")
    revolute = revolute_joints(model)
    ids = []
    for name in names:
        if name not in revolute:
            raise InputError(
                f"{option}: no revolute joint {name!r} in the URDF; its revolute joints: "
                f"{', '.join(revolute[:40])}{' ...' if len(revolute) > 40 else ''}"
            )
        ids.append(model.getJointId(name))
    for upper, lower in itertools.pairwise(ids):
        chain, j = [], lower
        while j > 0:
            chain.append(j)
            j = model.parents[j]
        if upper not in chain:
            raise InputError(
                f"{option}: {model.names[lower]!r} does not hang below {model.names[upper]!r}; "
                "a leg is a serial chain hip -> knee -> ankle"
            )
    return ids


def _posture(model: pin.Model, posture: Mapping[str, float] | None) -> np.ndarray:
    """The configuration the other joints are locked at: zero, or ``posture`` [rad]."""
    q = pin.neutral(model)
    for name, value in (posture or {}).items():
        if name not in revolute_joints(model):
            raise InputError(f"--posture: no revolute joint {name!r} in the URDF")
        if not (np.isfinite(value) and abs(value) <= 2 * np.pi):
            raise InputError(f"--posture: {name}={value} is not an angle in [-2 pi, 2 pi]")
        q[model.joints[model.getJointId(name)].idx_q] = value
    return q


def _lowest_frame(model: pin.Model, data: pin.Data, joints: set[int], down: np.ndarray) -> str:
    """The frame attached to ``joints`` farthest along ``down`` (the sole, a foot's tip)."""
    frames = [f for f in model.frames if f.parentJoint in joints]
    return str(
        max(frames, key=lambda f: data.oMf[model.getFrameId(f.name)].translation @ down).name
    )


@dataclass(frozen=True)
class SagittalLeg:
    """One leg of a whole robot at its posture, in the robot's root frame: the reduced
    model (the leg's joints only) and its data there, the joints' axes, the hip, knee and
    contact points [m], and the robot's configuration (the posture)."""

    reduced: pin.Model
    data: pin.Data
    axes: list[np.ndarray]
    hip: np.ndarray
    knee: np.ndarray
    contact: np.ndarray
    q0: np.ndarray


def sagittal_leg(
    model: pin.Model,
    leg: Sequence[str],
    posture: Mapping[str, float] | None = None,
    end_frame: str | None = None,
    sole_depth: float | None = None,
    axis_tolerance: float = AXIS_TOLERANCE,
) -> SagittalLeg:
    """The leg named ``leg`` (hip, knee[, ankle]) as :func:`reduce_robot` measures it."""
    return _leg(
        model, _joint_ids(model, leg, "--leg"), posture, end_frame, sole_depth, axis_tolerance
    )


def _leg(
    model: pin.Model,
    keep: list[int],
    posture: Mapping[str, float] | None,
    end_frame: str | None,
    sole_depth: float | None,
    axis_tolerance: float,
) -> SagittalLeg:
    q0 = _posture(model, posture)
    lock = [j for j in range(1, model.njoints) if j not in keep]
    reduced = pin.buildReducedModel(model, lock, q0)
    data = reduced.createData()
    q = pin.neutral(reduced)
    for k, j in enumerate(keep):  # the kept joints at the posture's angles too
        q[reduced.joints[k + 1].idx_q] = q0[model.joints[j].idx_q]
    pin.forwardKinematics(reduced, data, q)
    pin.updateFramePlacements(reduced, data)
    pin.computeJointJacobians(reduced, data, q)
    hip, knee = 1, 2  # the kept joints, in chain order
    axes = [
        pin.getJointJacobian(reduced, data, j, pin.WORLD)[3:, reduced.joints[j].idx_v]
        for j in range(1, reduced.njoints)
    ]
    axis = axes[0]
    for j, other in enumerate(axes[1:], start=2):
        angle = float(np.arcsin(min(1.0, float(np.linalg.norm(np.cross(axis, other))))))
        if angle > axis_tolerance:
            raise InputError(
                f"--leg: joint {reduced.names[j]!r} turns about {np.round(other, 6).tolist()}, "
                f"not parallel to {reduced.names[1]!r}'s {np.round(axis, 6).tolist()} "
                f"({angle:.3g} rad, over the tolerance {axis_tolerance:g} rad; --axis-tolerance "
                "accepts more): a sagittal leg's joints turn about one axis"
            )
    plane = np.eye(3) - np.outer(axis, axis)
    p_hip, p_knee = data.oMi[hip].translation, data.oMi[knee].translation
    below = set(range(knee, reduced.njoints))
    if end_frame is None:
        end = data.oMi[3].translation if len(keep) == 3 else None
    else:
        if not reduced.existFrame(end_frame):
            raise InputError(f"no frame {end_frame!r} in the URDF")
        end = data.oMf[reduced.getFrameId(end_frame)].translation
    down = plane @ ((end if end is not None else p_knee) - p_hip)
    if np.linalg.norm(down) < 1e-6 or np.linalg.norm(plane @ (p_knee - p_hip)) < 1e-6:
        raise InputError(
            f"--leg: the hip, knee and foot of {', '.join(map(repr, reduced.names[1:]))} are "
            "not apart in the plane of the hip axis: not a leg"
        )
    down /= np.linalg.norm(down)
    lowest = data.oMf[reduced.getFrameId(_lowest_frame(reduced, data, below, down))].translation
    if end is None:
        end = lowest
    depth = max(0.0, float((lowest - end) @ down)) if sole_depth is None else sole_depth
    contact = end + depth * down
    return SagittalLeg(reduced, data, axes, p_hip, p_knee, contact, q0)


def reduce_robot(
    model: pin.Model,
    leg: Sequence[str],
    other_leg: Sequence[str] | None = None,
    trunk: str = "drop",
    posture: Mapping[str, float] | None = None,
    end_frame: str | None = None,
    sole_depth: float | None = None,
    name: str = "robot",
    axis_tolerance: float = AXIS_TOLERANCE,
) -> LegTable:
    """The sagittal 4-link table of a whole robot's leg (see the module docstring).

    Args:
        model: The robot (:func:`load_robot`).
        leg: Hip pitch, knee and (optionally) ankle pitch joint names of the leg measured.
        other_leg: The other leg's, for the trunk's mass (without it the other leg is
            taken to weigh what this one does).
        trunk: "drop" or "lump" (see :func:`robot_table`).
        posture: Angles [rad] of the locked joints by name (default 0: the URDF's zero).
        end_frame: The frame the shank ends at (default: the ankle joint, else the
            lowest frame below the knee); the contact point is ``sole_depth`` [m] below
            it along the leg (default: down to the lowest frame below the knee).
        name: The table's (and the reduced URDF's) name.
        axis_tolerance: Largest angle [rad] between the leg joints' axes.

    Raises:
        InputError: for joint names not in the model, a leg that is not a serial chain or
            whose joints do not turn about one axis, a bad posture or trunk option.
    """
    _check(trunk, TRUNK_OPTIONS, "trunk option")
    keep = _joint_ids(model, leg, "--leg")
    others = _joint_ids(model, other_leg, "--other-leg") if other_leg else None
    if others and set(keep) & set(others):
        raise InputError("--other-leg shares joints with --leg; give the other leg's joints")
    if sole_depth is not None and not (np.isfinite(sole_depth) and 0 <= sole_depth <= 10):
        raise InputError(f"--sole-depth must be a finite depth in [0, 10] m, got {sole_depth}")
    leg_ = _leg(model, keep, posture, end_frame, sole_depth, axis_tolerance)
    reduced, data, axis = leg_.reduced, leg_.data, leg_.axes[0]
    hip, knee = 1, 2  # the kept joints, in chain order
    p_hip, p_knee, contact = leg_.hip, leg_.knee, leg_.contact
    world = [data.oMi[j].act(reduced.inertias[j]) for j in range(reduced.njoints)]
    thigh = _segment(world[hip], p_hip, p_knee, axis)
    shank = _segment(sum(world[knee + 1 :], world[knee]), p_knee, contact, axis)
    hip_mass = 0.0
    if trunk == "lump":
        subtree = model.createData()
        pin.computeSubtreeMasses(model, subtree)
        total = sum(inertia.mass for inertia in model.inertias)  # the root link is on joint 0
        mine = subtree.mass[keep[0]]
        hip_mass = float(total - mine - (subtree.mass[others[0]] if others else mine))
    return LegTable(name, thigh, shank, hip_mass)
