"""Is a URDF in the paper's model class? The checks, and the sagittal frame they find.

The class: from a massless root link (the stance foot), a serial chain of
exactly four revolute joints with parallel, horizontal axes (stance ankle,
stance knee, hip, swing knee), ending in a swing-toe frame fixed to the last
link; any number of extra links fixed to the leg links (a hip mass, a lumped
foot). Names, axis signs, the plane's orientation, link frames and off-axis
centres of mass are free. The two legs must be mirror images. Axes and legs
are compared within :class:`~pinbiped.adjustments.Tolerances` and made exact
(:mod:`pinbiped.adjustments`).

The toe frame is the link named ``swing_toe`` if there is one, otherwise the
leaf link fixed (directly or through fixed joints) to the last link: the only
one, or the only massless one.

Every refusal is a :class:`~pinbiped.errors.ModelError` naming the element
and what would be accepted.
"""

from __future__ import annotations

import os
import re
import sys
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from lxml import etree

from .errors import ModelError

__all__ = [
    "TOE_NAME",
    "UrdfInertial",
    "UrdfJoint",
    "UrdfLink",
    "UrdfRobot",
    "build_models",
    "check_chain",
    "check_inertias",
    "check_model_numbers",
    "find_toe",
    "joint_axis",
    "parse_urdf",
    "scaled_inertials",
]

N_JOINTS = 4
#: The frame at the swing leg's toe, which a biped URDF must have.
TOE_NAME = "swing_toe"
_REVOLUTE = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned")


@dataclass(frozen=True)
class UrdfInertial:
    """An ``<inertial>`` as written: mass [kg] and inertia matrix [kg m^2] (None if absent)."""

    mass: float | None
    inertia: np.ndarray | None


@dataclass(frozen=True)
class UrdfLink:
    """A ``<link>``: its name and ``<inertial>``, if any."""

    name: str
    inertial: UrdfInertial | None


@dataclass(frozen=True)
class UrdfJoint:
    """A ``<joint>``: type, parent and child link names (None if absent), axis, has a limit,
    follows another joint (``<mimic>``)."""

    name: str
    type: str | None
    parent: str | None
    child: str | None
    axis: np.ndarray
    has_limit: bool
    mimic: bool = False


@dataclass(frozen=True)
class UrdfRobot:
    """What the checks read of a URDF: the robot's name, links and joints, in file order."""

    name: str
    links: list[UrdfLink]
    joints: list[UrdfJoint]
    reduction: dict[str, Any] | None = None  # a reduced robot's origin (pinbiped.urdf)

    def masses(self) -> dict[str, float]:
        """Each link's own mass [kg] (0 without an ``<inertial>``)."""
        return {
            link.name: float(link.inertial.mass or 0.0) if link.inertial else 0.0
            for link in self.links
        }


def parse_urdf(xml: str, source: str) -> UrdfRobot:
    """The URDF parsed (lxml) and checked before Pinocchio sees it.

    Pinocchio's parser (urdfdom) is laxer than it should be: it drops an
    ``<inertial>`` whose numbers it cannot read, follows joint cycles until it
    crashes and resolves frames by name across links and joints. So numbers
    are read strictly here (ASCII decimal, finite, three per vector), the
    joints must form a tree from one root, and names must be unique. The
    elements are read as yourdfpy reads them, and what it refuses is refused
    (``_read_robot``), without importing it (and trimesh, networkx: ~1 s).
    """
    if "<!DOCTYPE" in xml or "<!ENTITY" in xml:
        raise ModelError(f"{source}: DTDs and entities are not supported in a URDF")
    try:
        data = xml.encode("utf-8")
    except UnicodeEncodeError as exc:
        raise ModelError(f"{source}: not valid text ({exc.reason} at {exc.start})") from None
    try:
        root = etree.fromstring(data)
    except etree.XMLSyntaxError as exc:
        raise ModelError(f"{source}: malformed XML ({exc})") from None
    _check_numbers(root, source)
    robot = _read_robot(root, source)
    if not robot.links:
        raise ModelError(f"{source}: the URDF has no <link>")
    for kind, items in (("link", robot.links), ("joint", robot.joints)):
        names = [item.name for item in items]
        if any(not name for name in names):
            raise ModelError(f"{source}: a <{kind}> has no name")
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise ModelError(f"{source}: {kind} names used twice: {', '.join(duplicates)}")
    shared = sorted({link.name for link in robot.links} & {j.name for j in robot.joints})
    if shared:
        raise ModelError(f"{source}: names used by a link and a joint: {', '.join(shared)}")
    links = {link.name for link in robot.links}
    for joint in robot.joints:
        _check_joint(joint, links, source)
    _check_tree(robot, source)
    for link in robot.links:
        _check_link(link, source)
    return robot


def scaled_inertials(xml: str, links: set[str], fraction: float) -> str:
    """The URDF with the mass and inertia of ``links`` times ``fraction`` (the rest as is).

    ``xml`` must have passed :func:`parse_urdf`.
    """
    root = etree.fromstring(xml.encode("utf-8"))
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if link.get("name") not in links or inertial is None:
            continue
        for element, keys in (
            (inertial.find("mass"), ("value",)),
            (inertial.find("inertia"), _INERTIA_DEFAULTS),
        ):
            for key in keys if element is not None else ():
                if element.get(key) is not None:
                    element.set(key, repr(fraction * float(element.get(key))))
    return str(etree.tostring(root, encoding="unicode"))


# -- reading the elements, as yourdfpy (0.0.5x) reads them ---------------------------------
#
# ``yourdfpy.URDF.load`` reads the root's name and its <link>, <joint> and <material>
# children (comments stripped), and fails on: a missing name; a joint without <parent> or
# <child>; a <visual> or <collision> without a <geometry> whose first child is a <box>,
# <cylinder>, <sphere> or <mesh> with the sizes float() reads; numbers float() cannot read
# in colours, mesh scales, <mimic>, <calibration> and <safety_controller>. The loader
# refused all of that ("not a URDF robot"); it still does, naming the element. The numbers
# of <origin>, <axis>, <mass>, <inertia> and <limit> have passed _check_numbers.


def _floats(text: str) -> list[float]:
    """Numbers separated by whitespace, each read by float()."""
    return [float(v) for v in text.split()]


def _comma_floats(text: str) -> np.ndarray:
    """Numbers separated by whitespace or commas (box sizes, mesh scales)."""
    return np.array(text.replace(",", " ").split(), dtype=np.float64)


_SHAPES: dict[str, tuple[tuple[str, bool, Callable[[str], object]], ...]] = {
    "box": (("size", True, _comma_floats),),  # (attribute, required, reader)
    "cylinder": (("radius", True, float), ("length", True, float)),
    "sphere": (("radius", True, float),),
    "mesh": (("scale", False, _comma_floats),),
}
_OPTIONAL_FLOATS = {  # joint element: attributes read with float() when present
    "mimic": ("multiplier", "offset"),
    "calibration": ("rising", "falling"),
    "safety_controller": ("soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity"),
}
_INERTIA_DEFAULTS = {"ixx": "1", "ixy": "0", "ixz": "0", "iyy": "1", "iyz": "0", "izz": "1"}


def _read_robot(root: etree._Element, source: str) -> UrdfRobot:
    """The robot's name, links and joints; what yourdfpy would not read is refused."""
    name = _name(root, source)
    links = [_read_link(element, source) for element in root.findall("link")]
    joints = [_read_joint(element, source) for element in root.findall("joint")]
    for material in root.findall("material"):
        _check_material(material, source)
    return UrdfRobot(name, links, joints, _reduction(root, source))


def _reduction(root: etree._Element, source: str) -> dict[str, Any] | None:
    """The ``<!-- pinbiped-reduction: {JSON} -->`` comment of a reduced robot, if any."""
    from .files import load_json
    from .urdf import REDUCTION_TAG

    for item in root:
        text = item.text or "" if item.tag is etree.Comment else ""
        if text.strip().startswith(REDUCTION_TAG):
            from .robots import check_reduction

            doc = load_json(text.strip()[len(REDUCTION_TAG) :], f"{source}: {REDUCTION_TAG}")
            return check_reduction(doc, f"{source}: {REDUCTION_TAG}")
    return None


def _name(element: etree._Element, source: str) -> str:
    name = element.get("name")
    if name is None:
        raise ModelError(f"{source}: <{element.tag}> at line {element.sourceline} has no name")
    return str(name)


def _read_link(element: etree._Element, source: str) -> UrdfLink:
    name = _name(element, source)
    for part in ("visual", "collision"):
        for item in element.findall(part):
            _check_geometry(item, f"{source}: <{part}> of link {name!r}", source)
            material = item.find("material") if part == "visual" else None
            if material is not None:
                _check_material(material, source)
    inertial = element.find("inertial")
    if inertial is None:
        return UrdfLink(name, None)
    mass, inertia = inertial.find("mass"), inertial.find("inertia")
    matrix = None
    if inertia is not None:
        i = {key: inertia.get(key, default) for key, default in _INERTIA_DEFAULTS.items()}
        rows = [["ixx", "ixy", "ixz"], ["ixy", "iyy", "iyz"], ["ixz", "iyz", "izz"]]
        matrix = np.array([[i[key] for key in row] for row in rows], dtype=np.float64)
    value = None if mass is None else float(mass.get("value", "0"))
    return UrdfLink(name, UrdfInertial(value, matrix))


def _read_joint(element: etree._Element, source: str) -> UrdfJoint:
    name = _name(element, source)
    ends = []
    for end in ("parent", "child"):
        ref = element.find(end)
        if ref is None:
            raise ModelError(f'{source}: joint {name!r} has no <{end} link="..."/>')
        ends.append(ref.get("link"))
    for tag, attributes in _OPTIONAL_FLOATS.items():
        item = element.find(tag)
        for attribute in attributes if item is not None else ():
            _readable(item, attribute, float, source)
    axis = element.find("axis")
    xyz = [1.0, 0.0, 0.0] if axis is None else _floats(axis.get("xyz", "1 0 0"))
    limit = element.find("limit") is not None
    mimic = element.find("mimic") is not None
    return UrdfJoint(name, element.get("type"), ends[0], ends[1], np.array(xyz), limit, mimic)


def _readable(
    element: etree._Element, attribute: str, read: Callable[[str], object], source: str
) -> None:
    """``read`` takes the attribute's text, if there is one (raises ModelError)."""
    text = element.get(attribute)
    if text is None:
        return
    try:
        read(text)
    except ValueError:
        raise ModelError(
            f'{source}: <{element.tag} {attribute}="{text}"> at line {element.sourceline} '
            "is not a number"
        ) from None


def _check_geometry(item: etree._Element, where: str, source: str) -> None:
    """A <visual> or <collision> has a <geometry> whose first child is a shape, with sizes."""
    geometry = item.find("geometry")
    children = [] if geometry is None else [c for c in geometry if c.tag is not etree.Comment]
    if not children or children[0].tag not in _SHAPES:
        raise ModelError(
            f"{where} at line {item.sourceline}: expected a <geometry> whose first element "
            f"is a <{'>, <'.join(_SHAPES)}>"
        )
    shape = children[0]
    for attribute, required, read in _SHAPES[str(shape.tag)]:
        if required and shape.get(attribute) is None:
            raise ModelError(
                f'{where}: <{shape.tag}> at line {shape.sourceline} needs {attribute}="..."'
            )
        _readable(shape, attribute, read, source)


def _check_material(material: etree._Element, source: str) -> None:
    """A <material>'s colour, if given, is read by float() (the default is white)."""
    color = material.find("color")
    if color is not None:
        _readable(color, "rgba", _floats, source)


_NUMBER = re.compile(r"[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?")
_LIMITS = {"length": 1e3, "mass": 1e6, "inertia": 1e9}  # m, kg, kg m^2: beyond is not a biped
_NUMERIC = {  # element: (attribute, count, bound)
    "origin": (("xyz", 3, "length"), ("rpy", 3, "length")),
    "axis": (("xyz", 3, "length"),),
    "mass": (("value", 1, "mass"),),
    "inertia": tuple((a, 1, "inertia") for a in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")),
    "limit": tuple((a, 1, "inertia") for a in ("lower", "upper", "effort", "velocity")),
}


def _check_numbers(root: etree._Element, source: str) -> None:
    """Every number an ASCII decimal, finite and in range; vectors of exactly 3."""
    for element in root.iter(*_NUMERIC):
        for attribute, count, bound in _NUMERIC[str(element.tag)]:
            text = element.get(attribute)
            if text is None:
                if element.tag in ("axis", "mass") or (
                    element.tag == "inertia" and element.getparent() is not None
                ):
                    raise ModelError(
                        f"{source}: <{element.tag}> at line {element.sourceline} needs "
                        f'{attribute}="..." ({count} number{"s" * (count > 1)})'
                    )
                continue
            tokens = text.split(" ") if count > 1 else [text]
            tokens = [t for t in tokens if t] if count > 1 else tokens
            ok = len(tokens) == count and all(_NUMBER.fullmatch(t) for t in tokens)
            if ok:
                values = [float(t) for t in tokens]
                ok = all(np.isfinite(v) and abs(v) <= _LIMITS[bound] for v in values)
            if not ok:
                raise ModelError(
                    f'{source}: <{element.tag} {attribute}="{text}"> at line '
                    f"{element.sourceline}: expected {count} finite decimal number"
                    f"{'s' * (count > 1)} (|x| <= {_LIMITS[bound]:g})"
                )


def _check_tree(robot: UrdfRobot, source: str) -> None:
    """Joints form one tree: no self-loops, each link the child of at most one joint."""
    parents: dict[str, str] = {}
    for joint in robot.joints:  # parent and child name links of the URDF (_check_joint)
        child = str(joint.child)
        if joint.parent == child:
            raise ModelError(f"{source}: joint {joint.name!r} joins link {child!r} to itself")
        if child in parents:
            raise ModelError(
                f"{source}: link {child!r} is the child of two joints "
                f"({parents[child]!r} and {joint.name!r}); a URDF is a tree"
            )
        parents[child] = joint.name
    roots = [link.name for link in robot.links if link.name not in parents]
    if len(roots) != 1:
        raise ModelError(
            f"{source}: expected one root link (the stance foot), found {len(roots)}: "
            f"{', '.join(roots) or 'none (the joints form a cycle)'}"
        )
    children: dict[str, list[str]] = {}
    for joint in robot.joints:
        children.setdefault(str(joint.parent), []).append(str(joint.child))
    reached, todo = set(), [roots[0]]
    while todo:
        link = todo.pop()
        reached.add(link)
        todo += [c for c in children.get(link, []) if c not in reached]
    lost = sorted({link.name for link in robot.links} - reached)
    if lost:
        raise ModelError(f"{source}: links not connected to the root (a cycle): {', '.join(lost)}")


def _check_joint(joint: UrdfJoint, links: set[str], source: str) -> None:
    """Type, ends, axis and limit of one joint (its numbers passed :func:`_check_numbers`)."""
    where = f"{source}: joint {joint.name!r}"
    if joint.type not in ("revolute", "fixed"):
        raise ModelError(
            f"{where} is {joint.type}; the model class takes revolute joints (the 4 leg "
            "joints) and fixed joints (extra links, the toe)"
        )
    for end in (joint.parent, joint.child):
        if end not in links:
            raise ModelError(f"{where} names link {end!r}, which is not in the URDF")
    if joint.mimic:
        raise ModelError(
            f"{where} has a <mimic>: the model class has four independent joints (a knee "
            "that follows another is --lock-knee stance or both)"
        )
    if joint.type == "revolute":
        axis = np.asarray(joint.axis, dtype=float)
        if np.linalg.norm(axis) < 1e-9:
            raise ModelError(f"{where}: <axis xyz> must be a non-zero vector, got {axis}")
        if not joint.has_limit:
            raise ModelError(f"{where}: a revolute joint needs a <limit> (URDF requires it)")


def _check_link(link: UrdfLink, source: str) -> None:
    """Mass and inertia of one link as written (its numbers passed :func:`_check_numbers`)."""
    inertial = link.inertial
    if inertial is None:
        return
    where = f"{source}: link {link.name!r}"
    if inertial.mass is None or inertial.inertia is None:
        raise ModelError(f"{where}: an <inertial> needs a <mass> and an <inertia>")
    if inertial.mass < 0:
        raise ModelError(f"{where}: mass must be a number >= 0 kg, got {inertial.mass}")
    inertia = np.asarray(inertial.inertia, dtype=float)
    _check_moments(inertia, f"{where} (as written)", allow_zero=True)


def _check_moments(inertia: np.ndarray, where: str, allow_zero: bool) -> None:
    """Principal moments >= 0 (> 0 unless allow_zero), each at most the sum of the others."""
    if not np.all(np.isfinite(inertia)):
        raise ModelError(f"{where}: the inertia is not finite (an overflow?)")
    moments = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
    tol = 1e-12 * max(1.0, float(np.abs(moments).max()))
    positive = moments.min() >= -tol if allow_zero else moments.min() > tol
    if not positive or 2 * moments.max() > moments.sum() + tol:
        accepted = ">= 0" if allow_zero else "> 0"
        raise ModelError(
            f"{where}: principal moments of inertia {np.round(moments, 8).tolist()} kg m^2; "
            f"expected all {accepted} and each at most the sum of the other two "
            "(triangle inequality)"
        )


def check_chain(model: pin.Model, source: str) -> None:
    """Four revolute joints in one serial chain from the root (raises ModelError)."""
    names = list(model.names)[1:]
    for j in range(1, model.njoints):
        kind = model.joints[j].shortname()
        if kind not in _REVOLUTE:
            raise ModelError(f"{source}: joint {model.names[j]!r} is {kind}, expected revolute")
    for parent in range(model.njoints):
        children = [model.names[j] for j in range(1, model.njoints) if model.parents[j] == parent]
        if len(children) > 1:
            where = "the root link" if parent == 0 else f"the link of {model.names[parent]!r}"
            raise ModelError(
                f"{source}: the chain branches: joints {', '.join(map(repr, children))} all hang "
                f"from {where}; expected one serial chain"
            )
    if model.njoints - 1 != N_JOINTS:
        raise ModelError(
            f"{source}: expected a chain of exactly 4 revolute joints (stance ankle, stance "
            f"knee, hip, swing knee), found {model.njoints - 1}: {names}"
        )


def find_toe(model: pin.Model, masses: dict[str, float], source: str) -> str:
    """Name of the swing-toe frame: ``swing_toe``, else the leaf fixed to the last link.

    ``masses`` are the URDF links' own masses [kg], to tell a lumped mass from the toe.
    """
    last = model.njoints - 1
    if model.existFrame(TOE_NAME):
        if model.frames[model.getFrameId(TOE_NAME)].parentJoint != last:
            raise ModelError(
                f"{source}: link {TOE_NAME!r} is not fixed to the last link of the chain "
                f"(the swing shank, moved by joint {model.names[last]!r})"
            )
        return TOE_NAME
    bodies = [
        i
        for i, f in enumerate(model.frames)
        if f.type == pin.BODY and f.parentJoint == last and f.parentFrame != 0
    ]
    has_child = {f.parentFrame for f in model.frames if f.type == pin.FIXED_JOINT}
    own = [i for i in bodies if model.frames[model.frames[i].parentFrame].type == pin.JOINT]
    leaves = [model.frames[i] for i in bodies if i not in own and i not in has_child]
    if len(leaves) > 1:  # a lumped mass is a leaf too; the toe is the massless one
        leaves = [f for f in leaves if masses.get(f.name, 0.0) == 0.0] or leaves
    if len(leaves) != 1:
        found = f"found {', '.join(f.name for f in leaves)}" if leaves else "found none"
        raise ModelError(
            f"{source}: no toe frame: name it {TOE_NAME!r}, or fix exactly one leaf link to the "
            f"swing shank (moved by joint {model.names[last]!r}) at the toe; {found}"
        )
    return str(leaves[0].name)


def joint_axis(joint: pin.JointModel) -> np.ndarray:
    """Unit rotation axis of a revolute joint in its own frame."""
    name = joint.shortname()
    if name in ("JointModelRX", "JointModelRY", "JointModelRZ"):
        return np.eye(3)["XYZ".index(name[-1])]
    axis = np.asarray(joint.extract().axis, dtype=float)
    return axis / np.linalg.norm(axis)


def check_inertias(model: pin.Model, source: str) -> None:
    """Massless root; every moving link massive with a physical inertia (raises ModelError)."""
    if model.inertias[0].mass > 0.0:
        raise ModelError(
            f"{source}: the root link (the stance foot) carries {model.inertias[0].mass:g} kg; "
            "it must be massless (lump a foot into the shank)"
        )
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        if not inertia.mass > 0.0:
            raise ModelError(
                f"{source}: the link moved by joint {model.names[j]!r} has mass "
                f"{inertia.mass} kg (with its fixed links), expected > 0"
            )
        _check_moments(inertia.inertia, f"{source}: link of joint {model.names[j]!r}", False)


def check_model_numbers(model: pin.Model, expected_mass: float, source: str) -> None:
    """Pinocchio's model is finite and carries every kilogram written in the file."""
    for j in range(model.njoints):
        inertia, placement = model.inertias[j], model.jointPlacements[j]
        values = [
            inertia.mass,
            *inertia.lever,
            *inertia.inertia.ravel(),
            *placement.homogeneous.ravel(),
        ]
        if not np.all(np.isfinite(values)):
            raise ModelError(f"{source}: numbers overflow in the link of {model.names[j]!r}")
    total = float(sum(inertia.mass for inertia in model.inertias))
    if not np.isclose(total, expected_mass, rtol=1e-9, atol=1e-12):
        raise ModelError(
            f"{source}: the file has {expected_mass:g} kg of links but the URDF parser read "
            f"{total:g} kg; an <inertial> was not understood"
        )


@contextmanager
def _captured_stderr() -> Iterator[list[str]]:
    """The process's stderr (urdfdom prints there from C++) captured into a list of one string."""
    sys.stderr.flush()
    saved = os.dup(2)
    captured: list[str] = []
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield captured
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            captured.append(tmp.read().decode("utf-8", errors="replace"))


def build_models(xml: str, source: str) -> tuple[pin.Model, pin.Model]:
    """The swing model (ankle fixed) and the impact model (free sagittal base, PX then PZ).

    urdfdom's own messages are kept off the terminal and quoted in the error if
    Pinocchio cannot build the model.
    """
    base = pin.JointModelComposite(2)
    base.addJoint(pin.JointModelPX())
    base.addJoint(pin.JointModelPZ())
    try:
        with _captured_stderr() as messages:
            model = pin.buildModelFromXML(xml)
            impact_model = pin.buildModelFromXML(xml, base)
    except (RuntimeError, ValueError) as exc:
        said = " ".join(" ".join(messages).split())[:300]
        raise ModelError(f"{source}: not a URDF Pinocchio can read ({exc}; {said})") from None
    return model, impact_model
