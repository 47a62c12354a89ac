"""Any URDF of the model class loads to the same biped; every refusal names what is wrong.

The "foreign" URDF below is the shipped Table 1 model rewritten by hand as
another author might have: other names, the legs turning about x (a y-z
plane), some axes reversed, every link frame rotated, a toe not called
``swing_toe``, and part of a shank's mass on an extra fixed link.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from lxml import etree

from pinbiped.errors import ModelError
from pinbiped.model import Biped
from pinbiped.paths import shipped_urdf
from pinbiped.solver import solve
from pinbiped.urdf import TABLE1, LegTable, Segment, biped_urdf


def _tf(origin: etree._Element | None) -> np.ndarray:
    if origin is None:
        return np.eye(4)
    xyz = np.array(origin.get("xyz", "0 0 0").split(), dtype=float)
    rpy = np.array(origin.get("rpy", "0 0 0").split(), dtype=float)
    return pin.SE3(pin.rpy.rpyToMatrix(*rpy), xyz).homogeneous


def _set(parent: etree._Element, tf: np.ndarray) -> None:
    origin = parent.find("origin")
    if origin is None:
        origin = etree.SubElement(parent, "origin")
    origin.set("xyz", " ".join(repr(float(v)) for v in tf[:3, 3]))
    origin.set("rpy", " ".join(repr(float(v)) for v in pin.rpy.matrixToRpy(tf[:3, :3])))


def _rotate_link_frame(root: etree._Element, link: str, rot: np.ndarray) -> None:
    """Re-express ``link`` in a frame turned by ``rot``; the robot is physically unchanged."""
    turn = np.eye(4)
    turn[:3, :3] = rot
    for joint in root.iter("joint"):
        if joint.find("child").get("link") == link:
            _set(joint, _tf(joint.find("origin")) @ turn)
            axis = joint.find("axis")
            if axis is not None:
                new = rot.T @ np.array(axis.get("xyz").split(), dtype=float)
                axis.set("xyz", " ".join(repr(float(v)) for v in new))
        if joint.find("parent").get("link") == link:
            _set(joint, np.linalg.inv(turn) @ _tf(joint.find("origin")))
    element = next(e for e in root.iter("link") if e.get("name") == link)
    for child in element.findall("inertial") + element.findall("visual"):
        _set(child, np.linalg.inv(turn) @ _tf(child.find("origin")))


def _foreign_urdf() -> str:
    root = etree.fromstring(biped_urdf(TABLE1).encode())
    rng = np.random.default_rng(3)
    # Half the swing shank's mass on a fixed link at an arbitrary pose, same COM and inertia.
    shank = next(e for e in root.iter("link") if e.get("name") == "swing_shank")
    inertial = shank.find("inertial")
    mass = inertial.find("mass")
    mass.set("value", repr(float(mass.get("value")) / 2))
    inertia = inertial.find("inertia")
    for key in inertia.attrib:
        inertia.set(key, repr(float(inertia.get(key)) / 2))
    mount = pin.SE3.Random().homogeneous
    lump = etree.SubElement(root, "link", name="lumped_half")
    lump.append(etree.fromstring(etree.tostring(inertial)))
    _set(lump.find("inertial"), np.linalg.inv(mount) @ _tf(inertial.find("origin")))
    joint = etree.SubElement(root, "joint", name="lump_mount", type="fixed")
    etree.SubElement(joint, "parent", link="swing_shank")
    etree.SubElement(joint, "child", link="lumped_half")
    _set(joint, mount)
    # Every link frame turned at random, two axes reversed, the plane turned to y-z.
    for link in ("stance_shank", "stance_thigh", "swing_thigh", "swing_shank", "swing_toe"):
        _rotate_link_frame(root, link, pin.SE3.Random().rotation)
    for name in ("stance_knee", "swing_knee"):
        axis = next(j for j in root.iter("joint") if j.get("name") == name).find("axis")
        axis.set("xyz", " ".join(repr(-float(v)) for v in axis.get("xyz").split()))
    ankle = next(j for j in root.iter("joint") if j.get("name") == "stance_ankle")
    yaw = np.eye(4)
    yaw[:3, :3] = pin.rpy.rpyToMatrix(0.0, 0.0, np.pi / 2)  # y-axes become -x
    offset = np.eye(4)
    offset[:3, 3] = rng.normal(size=3)  # the ankle anywhere in the root frame
    _set(ankle, offset @ yaw @ _tf(ankle.find("origin")))
    # Other names throughout; the toe becomes the chain's (only) tip.
    text = etree.tostring(root).decode()
    for old, new in (
        ("swing_toe", "r_tip"),
        ("stance_", "R_"),
        ("swing_", "L_"),
        ('"hip"', '"pelvis_pitch"'),
    ):
        text = text.replace(old, new)
    return text


def test_foreign_urdf_is_the_same_biped() -> None:
    foreign, shipped = Biped(_foreign_urdf()), Biped.from_urdf(shipped_urdf())
    assert foreign.toe_frame == "r_tip"
    for a, b in zip(foreign.links, shipped.links, strict=True):
        np.testing.assert_allclose(
            [a.length, a.mass, a.com_from_upper_joint, a.inertia, a.com_forward],
            [b.length, b.mass, b.com_from_upper_joint, b.inertia, b.com_forward],
            atol=1e-12,
        )
    assert list(foreign.axis_sign) == [1.0, -1.0, 1.0, -1.0]
    theta = np.array([0.3, 0.1, 2.9, 3.3])
    np.testing.assert_allclose(foreign.points(theta), shipped.points(theta), atol=1e-12)
    # The planar shortcut used by the clearance constraint, against Pinocchio's FK.
    thetas = np.random.default_rng(4).normal(size=(6, 4)) * 2
    fk = np.array([np.diff(foreign.points(t), axis=0) for t in thetas])
    np.testing.assert_allclose(foreign.link_vectors_at(thetas), fk, atol=1e-12)


def test_foreign_urdf_gives_the_same_gait() -> None:
    foreign = solve(Biped(_foreign_urdf()))
    shipped = solve(Biped.from_urdf(shipped_urdf()))
    assert foreign.info.success and shipped.info.success
    assert abs(foreign.J - shipped.J) <= 1e-8 * shipped.J


def test_hip_mass_on_either_thigh_is_the_same_biped() -> None:
    table = LegTable("hipped", TABLE1.thigh, TABLE1.shank, hip_mass=3.0)
    on_stance = biped_urdf(table)
    mount = '<child link="hip_mass"/>\n    <origin xyz="0.0 0.0 {}"'
    on_swing = on_stance.replace(
        f'<parent link="stance_thigh"/>\n    {mount.format("0.45")}',
        f'<parent link="swing_thigh"/>\n    {mount.format("0.0")}',
    )
    assert on_swing != on_stance
    a, b = Biped(on_stance), Biped(on_swing)
    assert a.links[1].mass == pytest.approx(0.8 + 3.0) and b.links[2].mass == pytest.approx(3.8)
    q, v = np.array([0.2, -0.3, 0.4, 0.5]), np.array([1.0, -2.0, 0.5, 3.0])
    tau = pin.rnea(a.model, a.data, q, v, v)
    np.testing.assert_allclose(pin.rnea(b.model, b.data, q, v, v), tau, atol=1e-12)


def test_forward_centre_of_mass_reads_back() -> None:
    shank = Segment(0.45, 0.4, 0.2, 0.0067, com_forward=0.03)
    biped = Biped(biped_urdf(LegTable("foot", TABLE1.thigh, shank)))
    assert [link.com_forward for link in biped.links] == pytest.approx([0.03, 0, 0, 0.03])
    assert biped.links[0].com_from_upper_joint == pytest.approx(0.2)


def _edit(old: str, new: str, nth: int = 0, xml: str | None = None) -> str:
    """The Table 1 URDF (or ``xml``) with the nth occurrence of ``old`` replaced."""
    xml = biped_urdf(TABLE1) if xml is None else xml
    at = -1
    for _ in range(nth + 1):
        at = xml.index(old, at + 1)
    return xml[:at] + new + xml[at + len(old) :]


_EXTRA = (
    '<link name="extra"><inertial><mass value="0.1"/><inertia ixx="1e-3" ixy="0" ixz="0" '
    'iyy="1e-3" iyz="0" izz="1e-3"/></inertial></link><joint name="extra_joint" '
    'type="revolute"><parent link="{parent}"/><child link="extra"/><axis xyz="0 1 0"/>'
    '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
)


@pytest.mark.parametrize(
    ("xml", "words"),
    [
        pytest.param(biped_urdf(TABLE1)[:-40], "malformed XML", id="malformed"),
        pytest.param("<robot name='x'/>", "no <link>", id="no-links"),
        pytest.param(
            _edit('type="revolute"', 'type="fixed"'),
            "exactly 4 revolute joints.*found 3",
            id="missing-joint",
        ),
        pytest.param(
            _edit("</robot>", _EXTRA.format(parent="swing_toe")),
            "exactly 4 revolute joints.*found 5",
            id="extra-joint",
        ),
        pytest.param(
            _edit("</robot>", _EXTRA.format(parent="stance_thigh")),
            "branches: joints 'extra_joint', 'hip'",
            id="branch",
        ),
        pytest.param(
            _edit(
                '<child link="stance_shank"/>\n    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>',
                '<child link="stance_shank"/>\n    <origin xyz="0.0 0.0 0.0" rpy="0.3 0.0 0.0"/>',
            ),
            "not horizontal",
            id="tilted-plane",
        ),
        pytest.param(
            _edit('<axis xyz="0.0 1.0 0.0"/>', '<axis xyz="1 0 0"/>', nth=2),
            "not parallel",
            id="non-parallel",
        ),
        pytest.param(_edit('type="revolute"', 'type="prismatic"'), "is prismatic", id="prismatic"),
        pytest.param(
            _edit('type="revolute"', 'type="continuous"'), "is continuous", id="continuous"
        ),
        pytest.param(
            _edit('<mass value="0.8"/>', '<mass value="0.0"/>'), "expected > 0", id="zero-mass"
        ),
        pytest.param(
            _edit('<mass value="0.8"/>', '<mass value="-0.8"/>'), "mass must be", id="negative-mass"
        ),
        pytest.param(
            _edit('<mass value="0.8"/>', '<mass value="nan"/>'),
            "expected 1 finite decimal",
            id="nan-mass",
        ),
        pytest.param(_edit('iyy="0.067"', 'iyy="-0.067"'), "principal moments", id="not-pd"),
        pytest.param(_edit('izz="0.00067"', 'izz="0.5"'), "triangle inequality", id="triangle"),
        pytest.param(
            _edit(
                "</robot>",
                '<link name="toe_b"/><joint name="tb" type="fixed">'
                '<parent link="swing_shank"/><child link="toe_b"/></joint></robot>',
            ).replace('"swing_toe"', '"toe_a"'),
            "no toe frame",
            id="two-tips",
        ),
        pytest.param(
            _edit('<link name="swing_toe">', '<link name="swing_tip">')
            .replace('link="swing_toe"', 'link="swing_tip"')
            .replace(
                '<parent link="swing_shank"/>\n    <child link="swing_tip"/>',
                '<parent link="swing_thigh"/>\n    <child link="swing_tip"/>',
            ),
            "no toe frame",
            id="no-toe",
        ),
        pytest.param(
            _edit('<mass value="0.4"/>', '<mass value="0.5"/>'),
            "not mirror images.*shank mass 0.5 vs 0.4",
            id="asymmetric-mass",
        ),
        pytest.param(
            _edit(
                '<origin xyz="0.0 0.0 0.45" rpy="0.0 -0.0 0.0"/>',
                '<origin xyz="0.0 0.0 0.5" rpy="0.0 -0.0 0.0"/>',
            ),
            "not mirror images.*length",
            id="asymmetric-length",
        ),
    ],
)
def test_refusals_name_the_problem(xml: str, words: str) -> None:
    with pytest.raises(ModelError, match=words):
        Biped(xml)
