"""Small deviations of a URDF from the model class, made exact and recorded.

Real URDFs are rounded and asymmetric at the digits CAD exporters and people
write: ``rpy="3.14159 0 3.14159"`` tilts a joint axis by 3.7e-6 rad, π as
``3.1416`` by 1.0e-5 rad (iCub's URDF in example-robot-data has such axes, up
to 9e-6 rad), and left and right inertials of one robot differ in the third
digit (IHMC's Alexander: shank with foot 7.3e-3 relative in inertia, thigh
5.8e-3). The paper's model needs parallel, horizontal axes and mirror legs
exactly: the dynamics are planar only then, and the cyclic gait exchanges the
legs. Within :class:`Tolerances` the model is made exact and each change is an
:class:`Adjustment`; beyond them the loader refuses, naming the number, the
tolerance and the option that would accept it.

* Axes: the common axis (the first joint's) is projected onto the horizontal
  plane, then each joint's axis is turned onto it (its frame by the smallest
  rotation that does it, about the joint's origin). Everything else keeps its
  place in the world at q = 0: the joints, the centres of mass, the inertia
  tensors, the toe and the visuals. The planar model is then the projection
  of the URDF onto the plane: a length shortens by a factor cos(tilt), 1 -
  5e-11 at 1e-5 rad.
* Mirror legs: per leg segment, the two legs' numbers are compared and the
  model is given their mean: lengths [m] and masses [kg] relative to their
  value, COM offsets along and across the segment relative to its length,
  inertias about the COM (shanks) and about the hip (thighs: a mass at the
  hip moves with the hip whichever thigh carries it) with ten times the
  tolerance, since CAD tools compute them from meshes and densities. Joints
  and the toe move along their links; a link's inertia tensor is scaled to
  the mean sagittal moment.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np
import pinocchio as pin

from .errors import InputError, ModelError
from .model_class import joint_axis
from .urdf import LegTable, Segment

__all__ = [
    "AXIS_TOLERANCE",
    "MIRROR_TOLERANCE",
    "Adjustment",
    "Tolerances",
    "average_legs",
    "copy_chain",
    "horizontal_axis",
    "mirror_legs",
    "sagittal_rotation",
    "straighten_axes",
]

#: Axes this close to parallel are made exact [rad] (5-digit π, 1.0e-5, and iCub, 9e-6,
#: pass tenfold; 3.142, 5.8e-4, does not).
AXIS_TOLERANCE = 1e-4
#: Legs this close to mirror images are made exact [relative] (rounding to 5 digits
#: stays below 3e-4; 5 % longer legs fail).
MIRROR_TOLERANCE = 1e-3
_INERTIA_FACTOR = 10.0  # inertias get ten times the mirror tolerance
_NEGLIGIBLE_ANGLE = 1e-12  # rad: smaller tilts are rounding (π to 16 digits), left as they are
_NEGLIGIBLE_MIRROR = 1e-9  # relative: smaller leg differences are rounding, left as they are
_AXIS_OPTION = "--axis-tolerance"
_MIRROR_OPTION = "--mirror-tolerance"


@dataclass(frozen=True)
class Tolerances:
    """How far a URDF may be from the model class and still be made exact.

    Attributes:
        axis: Largest angle [rad] between a joint axis and the common axis, and
            between the common axis and the horizontal.
        mirror: Largest relative difference between the legs (lengths, masses,
            COM offsets relative to the segment length; inertias get ten times it).
    """

    axis: float = AXIS_TOLERANCE
    mirror: float = MIRROR_TOLERANCE

    def __post_init__(self) -> None:
        for name, value, limit in (("axis", self.axis, 0.1), ("mirror", self.mirror, 0.1)):
            if not (isinstance(value, float | int) and 0.0 <= value <= limit):
                raise InputError(
                    f"the {name} tolerance must be a number in [0, {limit}], got {value!r}"
                )

    def as_dict(self) -> dict[str, float]:
        """The tolerances as gait.json's ``model.tolerances`` records them."""
        return {k: float(v) for k, v in asdict(self).items()}


@dataclass(frozen=True)
class Adjustment:
    """One change made to the model: what, by how much, in which unit."""

    what: str
    amount: float
    unit: str

    def __str__(self) -> str:
        return f"adjusted: {self.what} ({self.amount:.2g} {self.unit})"

    def as_dict(self) -> dict[str, object]:
        """As gait.json's ``model.adjustments`` records it."""
        return {"what": self.what, "amount": float(self.amount), "unit": self.unit}


def _turn(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation taking unit vector ``a`` onto unit vector ``b`` (not opposite)."""
    axis = np.cross(a, b)
    s, c = np.linalg.norm(axis), float(a @ b)
    if s < 1e-300:
        return np.eye(3)
    return pin.AngleAxis(float(np.arctan2(s, c)), axis / s).matrix()


def horizontal_axis(
    axis: np.ndarray, tolerances: Tolerances, source: str
) -> tuple[np.ndarray, float]:
    """The common axis projected onto the horizontal plane, and its tilt [rad] (checked)."""
    a = axis / np.linalg.norm(axis)
    tilt = float(np.arcsin(min(1.0, abs(a[2]))))
    if tilt > tolerances.axis:
        raise ModelError(
            f"{source}: the joint axis {np.round(a, 6).tolist()} is not horizontal "
            f"({tilt:.3g} rad from it, over the tolerance {tolerances.axis:g} rad; "
            f"{_AXIS_OPTION} accepts more); the plane of motion must contain gravity "
            "(the URDF's -z)"
        )
    flat = a - a[2] * np.array([0.0, 0.0, 1.0])
    return flat / np.linalg.norm(flat), tilt


def sagittal_rotation(
    model: pin.Model, tolerances: Tolerances, source: str
) -> tuple[np.ndarray, list[np.ndarray]]:
    """Rotation R (3 x 3) from the URDF root frame to the benchmark's world frame.

    The first joint's axis, projected onto the horizontal plane (within
    ``tolerances.axis``), becomes +y, gravity stays along -z, and +x is the
    in-plane direction nearest the URDF's +x (its +y when the legs turn about
    x). Also returns the joints' axes in the root frame at q = 0.
    """
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    axes = [data.oMi[j].rotation @ joint_axis(model.joints[j]) for j in range(1, model.njoints)]
    a, _ = horizontal_axis(axes[0], tolerances, source)
    # Legs turning about x (within the tolerance): +x of the walk is the URDF's +y.
    a = a * np.sign(a[1]) if abs(a[1]) > max(tolerances.axis, 1e-9) else -a * np.sign(a[0])
    up = np.array([0.0, 0.0, 1.0])
    return np.vstack([np.cross(a, up), a, up]), axes


def straighten_axes(
    model: pin.Model, axes: list[np.ndarray], tolerances: Tolerances, source: str
) -> list[Adjustment]:
    """Turn each chain joint's frame so that its world axis is exactly ±y (in place).

    ``axes`` are the joints' world axes at q = 0 before the turn (the chain is
    joints 1..4 of ``model``, its first joint already turned into the benchmark
    frame). Raises ModelError for a joint beyond the tolerance.
    """
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    world = {j: pin.SE3(data.oMi[j]) for j in range(model.njoints)}
    made = []
    for j in range(1, model.njoints):
        axis = data.oMi[j].rotation @ joint_axis(model.joints[j])
        target = np.array([0.0, np.sign(axis[1]) or 1.0, 0.0])
        angle = float(np.arctan2(np.linalg.norm(np.cross(axis, target)), axis @ target))
        if angle > tolerances.axis and j > 1:
            raise ModelError(
                f"{source}: joint {model.names[j]!r} turns about "
                f"{np.round(axes[j - 1], 6).tolist()}, not parallel to joint "
                f"{model.names[1]!r}'s {np.round(axes[0], 6).tolist()} ({angle:.3g} rad off "
                f"the common axis, over the tolerance {tolerances.axis:g} rad; "
                f"{_AXIS_OPTION} accepts more); a planar biped's joint axes are parallel"
            )
        if angle > _NEGLIGIBLE_ANGLE:
            turned = _turn(axis, target) @ world[j].rotation
            # Its body (inertia, frames: the toe, visuals) keeps its place in the world.
            back = pin.SE3(turned.T @ world[j].rotation, np.zeros(3))
            model.inertias[j] = back.act(model.inertias[j])
            for k, frame in enumerate(model.frames):
                if frame.parentJoint == j and frame.type != pin.JOINT:
                    frame.placement = back * frame.placement
                    model.frames[k] = frame
            world[j] = pin.SE3(turned, world[j].translation)
            made.append(
                Adjustment(
                    f"joint {model.names[j]!r} axis turned onto the common axis", angle, "rad"
                )
            )
    if made:  # re-placing rounds every placement in its last bit: only when needed
        _place(model, world)
    return made


def _place(model: pin.Model, world: dict[int, pin.SE3]) -> None:
    """Joint placements from the joints' world frames at q = 0 (the frames keep theirs)."""
    for j in range(1, model.njoints):
        model.jointPlacements[j] = world[model.parents[j]].actInv(world[j])


# -- mirror legs --------------------------------------------------------------------------


def _hip_moments(p: np.ndarray) -> np.ndarray:
    length, mass, along, forward, inertia = p
    return np.array(
        [length, mass * along, mass * forward, inertia + mass * (along**2 + forward**2)]
    )


_SHANK = ("length", "mass", "COM along", "COM forward", "inertia")
_THIGH = ("length", "first moment along", "first moment forward", "inertia")


def _differences(
    a: np.ndarray,
    b: np.ndarray,
    labels: tuple[str, ...],
    scales: np.ndarray,
    tolerances: Tolerances,
    rounding: np.ndarray | None = None,
) -> list[tuple[str, float, float, float, float]]:
    """(label, a, b, relative difference, tolerance) of every compared number that differs
    by more than rounding: 1e-9 of ``rounding`` (default ``scales``; for the thighs, whose
    numbers include a hip mass, the heavier thigh's)."""
    out = []
    rounding = scales if rounding is None else rounding
    for k, label in enumerate(labels):
        tol = tolerances.mirror * (_INERTIA_FACTOR if label == "inertia" else 1.0)
        rel = float(abs(a[k] - b[k]) / scales[k]) if scales[k] > 0 else float(a[k] != b[k])
        if abs(a[k] - b[k]) > _NEGLIGIBLE_MIRROR * rounding[k]:
            out.append((label, float(a[k]), float(b[k]), rel, tol))
    return out


def average_legs(
    table: LegTable, other: LegTable, tolerances: Tolerances, source: str
) -> tuple[LegTable, list[Adjustment]]:
    """The mean of a robot's two measured legs (its reduction, :mod:`pinbiped.robots`), with
    each number that differs recorded; refused beyond the mirror tolerance as in
    :func:`mirror_legs` (each segment's length, mass, COM along and forward, inertia)."""
    found = []
    segments = {}
    for label in ("thigh", "shank"):
        a, b = getattr(table, label), getattr(other, label)
        x = np.array([a.length, a.mass, a.com_from_upper_joint, a.com_forward, a.inertia])
        y = np.array([b.length, b.mass, b.com_from_upper_joint, b.com_forward, b.inertia])
        length = 0.5 * (x[0] + y[0])
        scales = np.array([length, 0.5 * (x[1] + y[1]), length, length, 0.5 * (x[4] + y[4])])
        found += [(label, *d) for d in _differences(x, y, _SHANK, scales, tolerances)]
        m = 0.5 * (x + y)
        segments[label] = Segment(m[0], m[1], m[2], m[4], m[3])
    _refuse_beyond(found, source, "the two legs")
    made = [
        Adjustment(f"{seg} {label} {a:.6g} vs {b:.6g} set to the mean", rel, "relative")
        for seg, label, a, b, rel, _ in found
    ]
    return replace(table, thigh=segments["thigh"], shank=segments["shank"]), made


def _refuse_beyond(
    found: list[tuple[str, str, float, float, float, float]], source: str, legs: str
) -> None:
    """ModelError naming every difference over its tolerance (segment, label, a, b, rel, tol)."""
    beyond = [d for d in found if d[4] > d[5]]
    if beyond:
        said = "; ".join(
            f"{seg} {label} {a:.6g} vs {b:.6g} ({rel:.2g} relative, tolerance {tol:g})"
            for seg, label, a, b, rel, tol in beyond
        )
        raise ModelError(
            f"{source}: the legs are not mirror images ({legs}): {said}; the cyclic gait "
            f"exchanges them ({_MIRROR_OPTION} accepts more)"
        )


def mirror_legs(
    model: pin.Model,
    toe_frame: int,
    params: np.ndarray,
    points: np.ndarray,
    names: list[str],
    tolerances: Tolerances,
    source: str,
) -> list[Adjustment]:
    """Give both legs their mean parameters (in place), or refuse beyond the tolerance.

    ``params`` (4 x 5, per link: length [m], mass [kg], COM along from the upper
    joint [m], COM toward the front [m], inertia about the COM [kg m^2]) and
    ``points`` (5 x 2: ankle, knee, hip, knee, toe in (x, z) [m]) are the
    model's at q = 0 in the benchmark frame; links 0 and 3 are the shanks.
    """
    stance_shank, stance_thigh, swing_thigh, swing_shank = params
    length_scale = 0.5 * (stance_shank[0] + swing_shank[0])
    shank_mass = 0.5 * (stance_shank[1] + swing_shank[1])
    shank_scales = np.array(
        [
            length_scale,
            shank_mass,
            length_scale,
            length_scale,
            0.5 * (stance_shank[4] + swing_shank[4]),
        ]
    )
    thighs = _hip_moments(stance_thigh), _hip_moments(swing_thigh)
    thigh_length = 0.5 * (stance_thigh[0] + swing_thigh[0])
    thigh_mass = min(stance_thigh[1], swing_thigh[1])
    thigh_scales = np.array(
        [
            thigh_length,
            thigh_mass * thigh_length,
            thigh_mass * thigh_length,
            0.5 * (thighs[0][3] + thighs[1][3]),
        ]
    )
    found = [
        ("shank", *d)
        for d in _differences(stance_shank, swing_shank, _SHANK, shank_scales, tolerances)
    ]
    heavy = max(stance_thigh[1], swing_thigh[1]) / thigh_mass  # a hip mass on one thigh
    rounding = thigh_scales * np.array([1.0, heavy, heavy, heavy])
    found += [
        ("thigh (about the hip)", *d)
        for d in _differences(thighs[0], thighs[1], _THIGH, thigh_scales, tolerances, rounding)
    ]
    _refuse_beyond(found, source, f"{names[0]}/{names[1]} vs {names[3]}/{names[2]}")
    if not found:
        return []
    target = params.copy()
    target[[0, 3]] = 0.5 * (stance_shank + swing_shank)
    mean = 0.5 * (thighs[0] + thighs[1])
    for i in (1, 2):
        m = params[i, 1]
        along, forward = mean[1] / m, mean[2] / m
        target[i] = [mean[0], m, along, forward, mean[3] - m * (along**2 + forward**2)]
    _set_legs(model, toe_frame, params, target, points)
    return [
        Adjustment(f"{seg} {label} {a:.6g} vs {b:.6g} set to the mean", rel, "relative")
        for seg, label, a, b, rel, _ in found
    ]


def _set_legs(
    model: pin.Model, toe_frame: int, params: np.ndarray, target: np.ndarray, points: np.ndarray
) -> None:
    """Move joints and toe along their links to the target lengths; set masses, COMs, inertias."""
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    pin.updateFramePlacements(model, data)
    world = {j: pin.SE3(data.oMi[j]) for j in range(model.njoints)}
    toe = pin.SE3(data.oMf[toe_frame])
    d = np.diff(points, axis=0)
    d /= np.linalg.norm(d, axis=1)[:, None]
    new = np.vstack([points[0], points[0] + np.cumsum(target[:, 0, None] * d, axis=0)])
    for j in range(1, model.njoints):
        world[j].translation = np.array([new[j - 1, 0], world[j].translation[1], new[j - 1, 1]])
    toe.translation = np.array([new[4, 0], toe.translation[1], new[4, 1]])
    for i in range(4):
        j = i + 1
        upper, lower = (new[i + 1], new[i]) if i < 2 else (new[i], new[i + 1])
        down = (lower - upper) / np.linalg.norm(lower - upper)
        front = np.array([-down[1], down[0]])
        _, mass, along, forward, inertia = target[i]
        old = model.inertias[j]
        com_world = data.oMi[j].act(old.lever)
        plane = upper + along * down + forward * front
        com = np.array([plane[0], com_world[1], plane[1]])
        rot = world[j].rotation
        i_yy = float((rot @ old.inertia @ rot.T)[1, 1])
        model.inertias[j] = pin.Inertia(
            mass, rot.T @ (com - world[j].translation), old.inertia * (inertia / i_yy)
        )
    _place(model, world)
    frame = model.frames[toe_frame]
    frame.placement = world[frame.parentJoint].actInv(toe)
    model.frames[toe_frame] = frame


def copy_chain(model: pin.Model, impact_model: pin.Model, toe: str) -> None:
    """The impact model's chain (joints 2..5 on its free base) made the swing model's 1..4."""
    for j in range(1, model.njoints):
        impact_model.jointPlacements[j + 1] = model.jointPlacements[j]
        impact_model.inertias[j + 1] = model.inertias[j]
    source, dest = model.getFrameId(toe), impact_model.getFrameId(toe)
    frame = impact_model.frames[dest]
    frame.placement = model.frames[source].placement
    impact_model.frames[dest] = frame
