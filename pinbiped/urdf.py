"""Biped URDFs written from a table of segment parameters (with yourdfpy).

The URDF describes the swing-phase chain of the paper's Fig. 2, rooted at the
stance foot: ``stance_ankle`` -> stance shank -> ``stance_knee`` -> stance thigh
-> ``hip`` -> swing thigh -> ``swing_knee`` -> swing shank -> ``swing_toe``.
All joints are revolute about +y (the x-z plane is sagittal) so that q holds
one angle per joint; at q = 0 the biped stands straight on its stance leg with
the swing leg hanging. ``python -m pinbiped.make_urdf`` is the command line;
the shipped ``urdf/biped4.urdf`` and ``urdf/biped4_rod.urdf`` are its presets.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from ._startup import held_signals
from .errors import InputError

if TYPE_CHECKING:  # yourdfpy (trimesh, networkx: ~1 s) is imported when a URDF is written
    from yourdfpy.urdf import Inertial, Joint, Link, Material

__all__ = [
    "PRESETS",
    "REDUCTION_TAG",
    "TABLE1",
    "TABLE1_ROD",
    "LegTable",
    "Segment",
    "biped_urdf",
    "describe",
    "table_from_mapping",
]

_JOINT_LIMIT = 2.0 * np.pi  # rad: wide revolute limits, one angle per joint
_LINK_RADIUS = 0.02  # m, visual only
_JOINT_RADIUS = 0.035  # m, visual only


@dataclass(frozen=True)
class Segment:
    """One leg segment (thigh or shank), as in the paper's Table 1.

    Attributes:
        length: Joint-to-joint length l [m].
        mass: Mass m [kg].
        com_from_upper_joint: Distance a from the upper joint (hip for a thigh,
            knee for a shank) to the centre of mass, along the segment [m].
        inertia: Moment of inertia about the centre of mass, about the
            sagittal axis [kg m^2].
        com_forward: Offset of the centre of mass from the segment's line,
            toward the front of the leg (a lumped foot) [m].

    Raises:
        InputError: for a non-positive length, mass or inertia, or a centre of
            mass outside the segment (0 <= a <= l).

    Example:
        >>> from pinbiped import Segment
        >>> Segment(length=0.45, mass=0.8, com_from_upper_joint=0.15, inertia=0.135)
        Segment(length=0.45, mass=0.8, com_from_upper_joint=0.15, inertia=0.135, com_forward=0.0)
    """

    length: float
    mass: float
    com_from_upper_joint: float
    inertia: float
    com_forward: float = 0.0

    def __post_init__(self) -> None:
        values = (self.length, self.mass, self.com_from_upper_joint, self.inertia, self.com_forward)
        if not all(isinstance(v, (int, float)) and np.isfinite(v) for v in values):
            raise InputError(f"segment parameters must be finite numbers, got {values}")
        for label, value in (("length", self.length), ("mass", self.mass)):
            if value <= 0:
                raise InputError(f"segment {label} must be > 0, got {value}")
        if self.inertia <= 0:
            raise InputError(f"segment inertia must be > 0 kg m^2, got {self.inertia}")
        if not 0 <= self.com_from_upper_joint <= self.length:
            raise InputError(
                f"segment centre of mass must lie between its joints, 0 <= a <= {self.length} m,"
                f" got a = {self.com_from_upper_joint} m"
            )

    def as_uniform_rod(self) -> Segment:
        """The same segment with the inertia of a uniform rod, m l^2 / 12."""
        return Segment(
            self.length,
            self.mass,
            self.com_from_upper_joint,
            self.mass * self.length**2 / 12.0,
            self.com_forward,
        )


@dataclass(frozen=True)
class LegTable:
    """Segment parameters of one leg (both legs are identical) and a hip mass.

    Attributes:
        name: Robot name in the URDF.
        thigh: Hip to knee.
        shank: Knee to toe (a foot lumped in).
        hip_mass: Point mass at the hip (pelvis, a lumped trunk), on a link
            ``hip_mass`` fixed to the stance thigh [kg]. A point mass at the
            hip moves with the hip whichever thigh carries it.

    Example:
        Your own legs, as a URDF and a :class:`~pinbiped.model.Biped`:

        >>> from pinbiped import Biped, LegTable, Segment, biped_urdf
        >>> legs = LegTable(
        ...     name="my_legs",
        ...     thigh=Segment(length=0.5, mass=1.0, com_from_upper_joint=0.2, inertia=0.02),
        ...     shank=Segment(length=0.5, mass=0.5, com_from_upper_joint=0.2, inertia=0.01),
        ...     hip_mass=2.0,
        ... )
        >>> Biped(biped_urdf(legs)).total_mass  # [kg]
        5.0
    """

    name: str
    thigh: Segment
    shank: Segment
    hip_mass: float = 0.0

    def __post_init__(self) -> None:
        if not (isinstance(self.hip_mass, (int, float)) and np.isfinite(self.hip_mass)):
            raise InputError(f"hip mass must be a finite number of kg, got {self.hip_mass}")
        if self.hip_mass < 0:
            raise InputError(f"hip mass must be >= 0 kg, got {self.hip_mass}")
        if not re.fullmatch(r"[A-Za-z_][\w.-]*", self.name):
            raise InputError(
                f"robot name must be a word (letters, digits, _ . -), got {self.name!r}"
            )


TABLE1 = LegTable(
    name="biped4",
    thigh=Segment(length=0.45, mass=0.8, com_from_upper_joint=0.15, inertia=0.135),
    shank=Segment(length=0.45, mass=0.4, com_from_upper_joint=0.2, inertia=0.067),
)
"""The paper's Table 1, verbatim."""

TABLE1_ROD = LegTable(
    name="biped4_rod", thigh=TABLE1.thigh.as_uniform_rod(), shank=TABLE1.shank.as_uniform_rod()
)
"""Table 1 with uniform-rod inertias m l^2 / 12 (the table's 10x is likely a slip)."""

#: The shipped leg tables by name.
PRESETS = {"table1": TABLE1, "table1_rod": TABLE1_ROD}
"""The shipped models by preset name (their URDFs are ``urdf/<table.name>.urdf``)."""

_SEGMENT_KEYS = tuple(f.name for f in fields(Segment))


def table_from_mapping(doc: Mapping[str, Any], base: LegTable = TABLE1) -> LegTable:
    """A table from a mapping (a JSON or YAML document); keys not given keep ``base``'s.

    ``{"name": str, "hip_mass": kg, "thigh": {"length": m, "mass": kg,
    "com_from_upper_joint": m, "inertia": kg m^2, "com_forward": m}, "shank": {...}}``.
    """
    if not isinstance(doc, Mapping):
        raise InputError(f"segment table must be a mapping, got {type(doc).__name__}")
    unknown = set(doc) - {"name", "hip_mass", "thigh", "shank"}
    if unknown:
        raise InputError(
            f"unknown keys {sorted(unknown)}; a segment table has name, hip_mass, thigh, shank"
        )
    segments = {}
    for part in ("thigh", "shank"):
        given = doc.get(part, {})
        if not isinstance(given, Mapping) or set(given) - set(_SEGMENT_KEYS):
            raise InputError(
                f"{part}: expected a mapping with keys from {', '.join(_SEGMENT_KEYS)}"
            )
        if not all(_is_number(v) for v in given.values()):
            raise InputError(f"{part}: every value must be a number, got {dict(given)}")
        try:
            segments[part] = replace(getattr(base, part), **{k: float(v) for k, v in given.items()})
        except InputError as exc:
            raise InputError(f"{part}: {exc}") from None
    hip_mass = doc.get("hip_mass", base.hip_mass)
    if not _is_number(hip_mass):
        raise InputError(f"hip_mass must be a number, got {hip_mass!r}")
    name = doc.get("name", base.name)
    if not isinstance(name, str) or not name:
        raise InputError(f"name must be a non-empty string, got {name!r}")
    return LegTable(name, hip_mass=float(hip_mass), **segments)


def _is_number(value: object) -> bool:
    """A JSON/YAML number: not a numeric string, not a boolean."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _origin(z: float = 0.0, flip: bool = False, x: float = 0.0) -> np.ndarray:
    """Homogeneous transform: translation (x, 0, z), optionally rotated pi about y."""
    tf = np.eye(4)
    if flip:
        tf[:3, :3] = np.diag([-1.0, 1.0, -1.0])
    tf[0, 3], tf[2, 3] = x + 0.0, z  # + 0.0: no "-0.0" in the file
    return tf


def _from_lower(seg: Segment) -> float:
    """Distance of the centre of mass from the lower joint [m], free of round-off noise."""
    return round(seg.length - seg.com_from_upper_joint, 12)


def _link(name: str, seg: Segment, com_from_origin: float, forward: float, color: Material) -> Link:
    """A leg link along its local +z from its joint, with inertia and visuals.

    ``forward`` is the centre of mass's offset along local +x [m].
    """
    from yourdfpy.urdf import Cylinder, Geometry, Inertial, Link, Sphere, Visual

    i_axial = 0.01 * seg.inertia  # about the link axis: irrelevant in the plane, > 0
    inertia = np.diag([seg.inertia, seg.inertia, i_axial])
    visuals = [
        Visual(
            name=f"{name}_rod",
            origin=_origin(seg.length / 2.0),
            geometry=Geometry(cylinder=Cylinder(radius=_LINK_RADIUS, length=seg.length)),
            material=color,
        ),
        Visual(
            name=f"{name}_joint",
            origin=_origin(0.0),
            geometry=Geometry(sphere=Sphere(radius=_JOINT_RADIUS)),
            material=color,
        ),
    ]
    return Link(
        name=name,
        inertial=Inertial(
            origin=_origin(com_from_origin, x=forward), mass=seg.mass, inertia=inertia
        ),
        visuals=visuals,
    )


def _ball_link(name: str, radius: float, color: Material, inertial: Inertial | None = None) -> Link:
    """A link drawn as a ball at its origin (the toe; a point mass) [m]."""
    from yourdfpy.urdf import Geometry, Link, Sphere, Visual

    ball = Visual(
        name=f"{name}_ball",
        origin=_origin(),
        geometry=Geometry(sphere=Sphere(radius=radius)),
        material=color,
    )
    return Link(name=name, inertial=inertial, visuals=[ball])


def _revolute(name: str, parent: str, child: str, origin: np.ndarray) -> Joint:
    from yourdfpy.urdf import Joint, Limit

    return Joint(
        name=name,
        type="revolute",
        parent=parent,
        child=child,
        origin=origin,
        axis=np.array([0.0, 1.0, 0.0]),
        limit=Limit(effort=1000.0, velocity=100.0, lower=-_JOINT_LIMIT, upper=_JOINT_LIMIT),
    )


#: The tag of the comment in a reduced robot's URDF that records its origin.
REDUCTION_TAG = "pinbiped-reduction:"


def biped_urdf(table: LegTable, reduction: Mapping[str, Any] | None = None) -> str:
    """The URDF text of the 4-link biped described by ``table``.

    ``reduction``: where the table was reduced from (:func:`pinbiped.robots.reduction`),
    kept in the URDF as a comment ``<!-- pinbiped-reduction: {JSON} -->`` for the
    export and the viewer. ``python -m pinbiped.make_urdf`` writes it to a file.

    Example:
        >>> from pinbiped.urdf import TABLE1, biped_urdf
        >>> biped_urdf(TABLE1).startswith("<?xml")
        True
    """
    import json

    from lxml import etree

    with held_signals():  # see pinbiped._startup: trimesh, under yourdfpy
        from yourdfpy import URDF
        from yourdfpy.urdf import Color, Inertial, Joint, Link, Material, Robot

    stance = Material(name="stance", color=Color(rgba=np.array([0.2, 0.4, 0.8, 1.0])))
    swing = Material(name="swing", color=Color(rgba=np.array([0.85, 0.35, 0.2, 1.0])))
    thigh, shank = table.thigh, table.shank
    toe = _ball_link("swing_toe", _JOINT_RADIUS, swing)
    links = [
        Link(name="stance_foot"),
        # Chain order; each link is directed along the chain, so the stance
        # segments have their upper joint at their far end.
        # Local +x is the front for the stance links, the back for the swing
        # links (turned by pi at the hip).
        _link("stance_shank", shank, _from_lower(shank), shank.com_forward, stance),
        _link("stance_thigh", thigh, _from_lower(thigh), thigh.com_forward, stance),
        _link("swing_thigh", thigh, thigh.com_from_upper_joint, -thigh.com_forward, swing),
        _link("swing_shank", shank, shank.com_from_upper_joint, -shank.com_forward, swing),
        toe,
    ]
    joints = [
        _revolute("stance_ankle", "stance_foot", "stance_shank", _origin(0.0)),
        _revolute("stance_knee", "stance_shank", "stance_thigh", _origin(shank.length)),
        _revolute("hip", "stance_thigh", "swing_thigh", _origin(thigh.length, flip=True)),
        _revolute("swing_knee", "swing_thigh", "swing_shank", _origin(thigh.length)),
        Joint(
            name="swing_toe_joint",
            type="fixed",
            parent="swing_shank",
            child="swing_toe",
            origin=_origin(shank.length),
        ),
    ]
    if table.hip_mass > 0:
        point = Inertial(origin=_origin(), mass=table.hip_mass, inertia=np.zeros((3, 3)))
        links.append(_ball_link("hip_mass", 2 * _JOINT_RADIUS, stance, point))
        joints.append(
            Joint(
                name="hip_mass_joint",
                type="fixed",
                parent="stance_thigh",
                child="hip_mass",
                origin=_origin(thigh.length),
            )
        )
    materials = [stance, swing]
    robot = Robot(name=table.name, links=links, joints=joints, materials=materials)
    tree = URDF(robot=robot, build_scene_graph=False, load_meshes=False).write_xml()
    if reduction is not None:
        said = json.dumps(dict(reduction), sort_keys=True).replace("--", "-\\u002d")  # XML
        tree.getroot().insert(0, etree.Comment(f" {REDUCTION_TAG} {said} "))
    # yourdfpy's write_xml_string drops its keyword arguments: pretty-print here.
    return etree.tostring(tree, pretty_print=True, xml_declaration=True, encoding="UTF-8").decode()


def describe(table: LegTable) -> str:
    """A short table of the segments, the hip mass and the total mass (SI units)."""
    rows = [f"model {table.name}"]
    rows.append(f"{'':6}{'l [m]':>9}{'m [kg]':>10}{'a [m]':>9}{'fwd [m]':>10}{'I [kg m^2]':>12}")
    for label, s in (("thigh", table.thigh), ("shank", table.shank)):
        rows.append(
            f"{label:6}{s.length:9.4f}{s.mass:10.4f}{s.com_from_upper_joint:9.4f}"
            f"{s.com_forward:10.4f}{s.inertia:12.3e}"
        )
    leg = table.thigh.length + table.shank.length
    total = 2 * (table.thigh.mass + table.shank.mass) + table.hip_mass
    rows.append(f"leg length {leg:.4f} m, hip mass {table.hip_mass:.4f} kg, total {total:.4f} kg")
    return "\n".join(rows)
