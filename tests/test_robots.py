"""Leg tables of example-robot-data robots, checked by routes other than the reduction.

Lengths come from yourdfpy's forward kinematics and the foot meshes (trimesh,
a yourdfpy dependency), centres of mass from the URDF's inertials placed by
yourdfpy, masses from the <mass> elements, inertias from Pinocchio's CRBA of the
full (unreduced) model.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import astuple
from functools import cache
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pinocchio as pin
import pytest
import trimesh
import yourdfpy

from pinbiped import Biped, InputError
from pinbiped.robots import ROBOTS, robot_table, robots_dir
from pinbiped.urdf import LegTable, biped_urdf, describe

from .conftest import run_command

URDFS = {  # the file and its root link
    "human": ("human_description/robots/human.urdf", "middle_pelvis"),
    "bolt": ("bolt_description/robots/bolt.urdf", "base_link"),
}


class Leg(NamedTuple):
    """One leg's names, typed in from the URDFs."""

    hip: str  # hip pitch joint
    knee: str  # knee joint
    foot: str  # link at the ankle (Bolt: at the bottom of the lower leg)
    thigh: tuple[str, ...]  # links between hip and knee
    shank: tuple[str, ...]  # links below the knee


def leg_names(name: str, leg: str = "left") -> Leg:
    if name == "human":
        s = leg
        return Leg(
            f"{s}_hip_Z",
            f"{s}_knee_Z",
            f"{s}_foot",
            (f"{s}_upperleg",),
            (f"{s}_lowerleg", f"{s}_foot"),
        )
    s = "FL" if leg == "left" else "FR"
    return Leg(
        f"{s}_HFE", f"{s}_KFE", f"{s}_FOOT", (f"{s}_UPPER_LEG",), (f"{s}_LOWER_LEG", f"{s}_FOOT")
    )


@cache
def table(name: str, trunk: str = "drop", leg: str = "left") -> LegTable:
    return robot_table(name, trunk, leg)


@cache
def urdf(name: str) -> yourdfpy.URDF:
    return yourdfpy.URDF.load(
        str(robots_dir() / URDFS[name][0]), build_scene_graph=True, load_meshes=False
    )


def _sole_depth(robot: yourdfpy.URDF, foot: str, down: np.ndarray) -> float:
    """Depth of the foot mesh's lowest point below the foot frame, along ``down`` [m]."""
    visual = robot.link_map[foot].visuals[0]
    path = robots_dir().parent / visual.geometry.mesh.filename.removeprefix(
        "package://example-robot-data/"
    )
    scale = visual.geometry.mesh.scale
    mesh = trimesh.load_mesh(str(path))
    vertices = mesh.vertices * (1.0 if scale is None else np.asarray(scale))
    vertices = vertices @ visual.origin[:3, :3].T + visual.origin[:3, 3]
    return float((vertices @ down).max())


@pytest.mark.parametrize("name", ROBOTS)
def test_lengths_match_forward_kinematics_and_foot_mesh(name: str) -> None:
    robot, base = urdf(name), URDFS[name][1]
    hip, knee, foot, _, _ = leg_names(name)

    def placement(joint: str) -> np.ndarray:
        return robot.get_transform(robot.joint_map[joint].child, base)

    p_hip, p_knee = placement(hip)[:3, 3], placement(knee)[:3, 3]
    tf_foot = robot.get_transform(foot, base)
    axis = placement(hip)[:3, :3] @ robot.joint_map[hip].axis
    plane = np.eye(3) - np.outer(axis, axis)
    down = plane @ (tf_foot[:3, 3] - p_hip)
    down /= np.linalg.norm(down)
    sole = _sole_depth(robot, foot, tf_foot[:3, :3].T @ down)
    assert 0.005 < sole < 0.15  # a foot below the ankle, a few cm
    leg = table(name)
    assert leg.thigh.length == pytest.approx(np.linalg.norm(plane @ (p_knee - p_hip)), abs=1e-9)
    expected = np.linalg.norm(plane @ (tf_foot[:3, 3] - p_knee)) + sole
    assert leg.shank.length == pytest.approx(expected, abs=2e-4)  # the depth is rounded
    # Standing straight at neutral: hip, knee and foot on one line in the plane.
    assert np.linalg.norm(np.cross(plane @ (p_knee - p_hip), down)) < 1e-9


@pytest.mark.parametrize("name", ROBOTS)
def test_centres_of_mass_match_the_urdf_inertials(name: str) -> None:
    robot, base = urdf(name), URDFS[name][1]
    names = leg_names(name)
    front = np.array([1.0, 0.0, 0.0])  # +x of the root link, across the straight leg

    def origin(joint: str) -> np.ndarray:
        return robot.get_transform(robot.joint_map[joint].child, base)[:3, 3]

    down = origin(names.knee) - origin(names.hip)
    down -= (down @ robot.joint_map[names.hip].axis) * robot.joint_map[names.hip].axis
    down /= np.linalg.norm(down)
    assert abs(down @ front) < 1e-12
    for seg, links, upper in (
        (table(name).thigh, names.thigh, origin(names.hip)),
        (table(name).shank, names.shank, origin(names.knee)),
    ):
        inertials = [robot.link_map[n].inertial for n in links]
        masses = np.array([i.mass for i in inertials])
        points = [
            (robot.get_transform(n, base) @ i.origin)[:3, 3]
            for n, i in zip(links, inertials, strict=True)
        ]
        com = masses @ np.array(points) / masses.sum() - upper
        assert seg.com_from_upper_joint == pytest.approx(com @ down, abs=1e-12)
        assert seg.com_forward == pytest.approx(com @ front, abs=1e-12)


@pytest.mark.parametrize("name", ROBOTS)
def test_masses_add_up_to_the_urdf(name: str) -> None:
    path = robots_dir() / URDFS[name][0]
    masses = {
        link.get("name"): float(m.attrib["value"])
        for link in ET.parse(path).getroot().iter("link")
        for m in link.iter("mass")
    }
    thigh = sum(masses[n] for n in leg_names(name).thigh)
    shank = sum(masses[n] for n in leg_names(name).shank)
    drop, lump = table(name), table(name, "lump")
    assert drop.thigh.mass == pytest.approx(thigh, rel=1e-12)
    assert drop.shank.mass == pytest.approx(shank, rel=1e-12)
    assert drop.hip_mass == 0.0
    assert (lump.thigh, lump.shank) == (drop.thigh, drop.shank)
    # Exact if the right leg weighs as the left one (checked by the mirror test).
    total = 2 * (lump.thigh.mass + lump.shank.mass) + lump.hip_mass
    assert total == pytest.approx(sum(masses.values()), rel=1e-12)
    assert 0.5 < lump.hip_mass / total < 0.8  # the trunk is most of the robot


@pytest.mark.parametrize("name", ROBOTS)
def test_legs_are_mirror_images(name: str) -> None:
    left, right = table(name), table(name, leg="right")
    for a, b in ((left.thigh, right.thigh), (left.shank, right.shank)):
        np.testing.assert_allclose(
            [a.length, a.mass, a.com_from_upper_joint, a.com_forward],
            [b.length, b.mass, b.com_from_upper_joint, b.com_forward],
            atol=1e-4,
        )
        assert a.inertia == pytest.approx(b.inertia, rel=1e-3)


@pytest.mark.parametrize("name", ROBOTS)
def test_inertias_match_crba_of_the_full_model(name: str) -> None:
    # M[i, i] at neutral is the moment of inertia of joint i's subtree about its
    # axis: for the knee the shank, for the hip the straight leg.
    model = pin.buildModelFromUrdf(str(robots_dir() / URDFS[name][0]))
    data = model.createData()
    M = pin.crba(model, data, pin.neutral(model))
    hip, knee = leg_names(name)[:2]
    i_hip, i_knee = (model.joints[model.getJointId(j)].idx_v for j in (hip, knee))
    t, s = table(name).thigh, table(name).shank
    about_knee = s.inertia + s.mass * (s.com_from_upper_joint**2 + s.com_forward**2)
    thigh_about_hip = t.inertia + t.mass * (t.com_from_upper_joint**2 + t.com_forward**2)
    shank_offset = (t.length + s.com_from_upper_joint) ** 2 + s.com_forward**2
    about_hip = thigh_about_hip + s.inertia + s.mass * shank_offset
    assert M[i_knee, i_knee] == pytest.approx(about_knee, rel=1e-9)
    assert M[i_hip, i_hip] == pytest.approx(about_hip, rel=1e-9)


def test_physical_ranges() -> None:
    human, bolt = table("human", "lump"), table("bolt", "lump")
    assert 0.85 < human.thigh.length + human.shank.length < 1.0  # m: an adult's hip height
    assert 0.35 < bolt.thigh.length + bolt.shank.length < 0.5  # m: Bolt is about 0.5 m tall
    leg_mass = human.thigh.mass + human.shank.mass
    leg_share = leg_mass / (human.hip_mass + 2 * leg_mass)
    assert 0.13 < leg_share < 0.22  # one leg: about 16 % of the body mass in anthropometry
    for seg in (human.thigh, human.shank, bolt.thigh, bolt.shank):
        assert 0.2 < seg.com_from_upper_joint / seg.length < 0.65
        assert abs(seg.com_forward) < 0.05 * seg.length
        # Radius of gyration between a point mass at the COM and a uniform rod's.
        assert 0.05 < np.sqrt(seg.inertia / seg.mass) / seg.length < 0.35


@pytest.mark.parametrize("name", ROBOTS)
@pytest.mark.parametrize("trunk", ["drop", "lump"])
def test_table_gives_a_biped(name: str, trunk: str) -> None:
    leg = table(name, trunk)
    biped = Biped(biped_urdf(leg))
    total = 2 * (leg.thigh.mass + leg.shank.mass) + leg.hip_mass
    assert biped.total_mass == pytest.approx(total, rel=1e-12)
    lengths = [link.length for link in biped.links]
    np.testing.assert_allclose(
        lengths,
        [leg.shank.length, leg.thigh.length, leg.thigh.length, leg.shank.length],
        rtol=1e-12,
    )
    text = describe(leg)
    assert leg.name in text and f"{total:.4f}" in text


@pytest.mark.parametrize(
    ("args", "accepted"),
    [
        (("atlas",), "human, bolt"),
        (("human", "keep"), "drop, lump"),
        (("bolt", "drop", "mid"), "left, right"),
    ],
)
def test_bad_options_raise_input_error(args: tuple[str, ...], accepted: str) -> None:
    with pytest.raises(InputError, match=accepted) as info:
        robot_table(*args)
    assert "\n" not in str(info.value)


# -- any biped URDF, reduced (pinbiped.robots.reduce_robot, optimize --urdf ... --leg) --------

_WHOLE = {  # example-robot-data's bipeds and humanoids: URDF, left and right sagittal legs
    "talos": (
        "talos_data/robots/talos_reduced.urdf",
        "leg_left_3_joint,leg_left_4_joint,leg_left_5_joint",
        "leg_right_3_joint,leg_right_4_joint,leg_right_5_joint",
    ),
    "romeo": (
        "romeo_description/urdf/romeo_small.urdf",
        "LHipPitch,LKneePitch,LAnklePitch",
        "RHipPitch,RKneePitch,RAnklePitch",
    ),
    "g1": (
        "g1_description/urdf/g1_29dof_rev_1_0.urdf",
        "left_hip_pitch_joint,left_knee_joint,left_ankle_pitch_joint",
        "right_hip_pitch_joint,right_knee_joint,right_ankle_pitch_joint",
    ),
}


def _whole(name: str) -> tuple[pin.Model, list[str], list[str]]:
    from pinbiped.robots import load_robot

    path, left, right = _WHOLE[name]
    return load_robot(robots_dir() / path), left.split(","), right.split(",")


@pytest.mark.parametrize(
    ("name", "leg", "other", "depth"),
    [
        (
            "human",
            "left_hip_Z,left_knee_Z,left_ankle_Z",
            "right_hip_Z,right_knee_Z,right_ankle_Z",
            0.0765,
        ),
        ("bolt", "FL_HFE,FL_KFE", "FR_HFE,FR_KFE", 0.016),
    ],
)
@pytest.mark.parametrize("trunk", ["drop", "lump"])
def test_the_stored_robots_reduce_the_same_from_their_files(
    name: str, leg: str, other: str, depth: float, trunk: str
) -> None:
    """--robot is the general reduction with stored joint names: from the URDF file with
    the same names (and sole depth) the table is the same to rounding."""
    from pinbiped.robots import _SPECS, load_robot, reduce_robot

    model = load_robot(robots_dir() / _SPECS[name].urdf)
    table = reduce_robot(model, leg.split(","), other.split(","), trunk, sole_depth=depth)
    stored = robot_table(name, trunk)
    for seg in ("thigh", "shank"):
        np.testing.assert_allclose(
            astuple(getattr(table, seg)), astuple(getattr(stored, seg)), rtol=1e-12, atol=1e-15
        )
    assert table.hip_mass == pytest.approx(stored.hip_mass, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("name", sorted(_WHOLE))
def test_a_whole_robot_reduces_to_its_own_masses_and_lengths(name: str) -> None:
    """Independent checks on the reduction of robots --robot does not know: the legs and the
    lumped trunk add up to the URDF's mass; the thigh is the hip-knee distance in the
    plane normal to the hip axis; the legs are mirror images to 1e-6."""
    from pinbiped.robots import reduce_robot

    model, left, right = _whole(name)
    lump = reduce_robot(model, left, right, "lump")
    total = sum(inertia.mass for inertia in model.inertias)
    legs = 2 * (lump.thigh.mass + lump.shank.mass)
    assert legs + lump.hip_mass == pytest.approx(total, rel=1e-12)
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    hip, knee = (data.oMi[model.getJointId(j)] for j in left[:2])
    kind = model.joints[model.getJointId(left[0])].shortname()  # JointModelR{X,Y,Z}
    axis = hip.rotation @ np.eye(3)["XYZ".index(kind[-1])]
    d = knee.translation - hip.translation
    assert lump.thigh.length == pytest.approx(np.linalg.norm(d - (d @ axis) * axis), rel=1e-12)
    mirror = reduce_robot(model, right, left, "lump")
    for seg in ("thigh", "shank"):
        np.testing.assert_allclose(
            astuple(getattr(mirror, seg)), astuple(getattr(lump, seg)), rtol=1e-6, atol=1e-9
        )
    Biped(biped_urdf(lump))  # in the model class


def test_the_cli_reduces_a_whole_robot_and_refuses_bad_legs(tmp_path: Path) -> None:
    path, left, right = _WHOLE["talos"]
    urdf = str(robots_dir() / path)
    done = run_command(
        "optimize",
        "--urdf",
        urdf,
        "--leg",
        left,
        "--other-leg",
        right,
        "--trunk",
        "lump",
        "--step-length",
        "0.5",
        "--max-iterations",
        "20",
        "--out",
        "o",
        cwd=tmp_path,
    )
    assert done.returncode in (0, 1), done.stderr
    assert done.stdout.startswith("model talos_lump\n")
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == ["gait.json", "talos_lump.urdf"]
    bad = {
        "--leg leg_left_3_joint,nope": "no revolute joint 'nope' in the URDF",
        "--leg leg_left_4_joint,leg_left_3_joint": "does not hang below 'leg_left_4_joint'",
        "--leg leg_left_2_joint,leg_left_4_joint": "not parallel to 'leg_left_2_joint''s",
        "--leg a": "expected HIP,KNEE[,ANKLE] joint names, got 1",
        f"--leg {left} --posture nope=1": "--posture: no revolute joint 'nope'",
        f"--leg {left} --posture leg_right_1_joint=x": "expected JOINT=RADIANS",
        f"--other-leg {right}": "--other-leg is for --leg",
    }
    for args, words in bad.items():
        proc = run_command("optimize", "--urdf", urdf, *args.split(), "--out", "x", cwd=tmp_path)
        assert proc.returncode == 2 and words in proc.stderr, (args, proc.stderr)
        assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert not (tmp_path / "x").exists()
