"""Rounded and slightly asymmetric URDFs: made exact within the tolerances, refused beyond."""

from __future__ import annotations

import json
from dataclasses import astuple, replace
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from pinbiped import Biped, GaitOptions, GaitProblem, ModelError, shipped_urdf, solve_problem
from pinbiped.adjustments import Tolerances
from pinbiped.urdf import TABLE1, Segment, biped_urdf

from .conftest import run_command

SHIPPED = Path(shipped_urdf()).read_text()
PI = "3.141592653589793"
SWING_KNEE_AXIS = (
    '<child link="swing_shank"/>\n    <origin xyz="0.0 0.0 0.45" rpy="0.0 -0.0 0.0"/>\n'
    '    <axis xyz="0.0 1.0 0.0"/>'
)
SWING_SHANK_MASS = '<origin xyz="0.0 0.0 0.2" rpy="0.0 -0.0 0.0"/>\n      <mass value="0.4"/>'
STANCE_SHANK_MASS = '<origin xyz="0.0 0.0 0.25" rpy="0.0 -0.0 0.0"/>\n      <mass value="0.4"/>'


def _edit(old: str, new: str, xml: str = SHIPPED) -> str:
    assert xml.count(old) == 1, old
    return xml.replace(old, new)


def _tilted_knee(x: float) -> str:
    return _edit(SWING_KNEE_AXIS, SWING_KNEE_AXIS.replace('"0.0 1.0 0.0"', f'"{x!r} 1.0 0.0"'))


def _rpy_axis_error(rpy: float) -> float:
    """Angle [rad] between +y and +y turned by rpy = (r, 0, r) (URDF: Rz(y) Ry(p) Rx(r))."""
    c, s = np.cos(rpy), np.sin(rpy)
    rx = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    y = rz @ rx @ np.array([0.0, 1.0, 0.0])
    return float(np.arctan2(np.hypot(y[0], y[2]), abs(y[1])))


def _J(biped: Biped, lock: str = "none") -> float:
    return solve_problem(GaitProblem(biped, GaitOptions(lock_knee=lock))).J


def _world_axes(model: pin.Model, q: np.ndarray) -> np.ndarray:
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    first = model.njoints - 4
    return np.array([data.oMi[j].rotation[:, 1] for j in range(first, model.njoints)])


@pytest.mark.parametrize("pi", ["3.14159", "3.1416"])
def test_a_rounded_pi_is_made_exact_with_the_same_J(pi: str) -> None:
    exact, rounded = Biped(SHIPPED), Biped(SHIPPED.replace(PI, pi), "rounded.urdf")
    expected = _rpy_axis_error(float(pi))
    assert [(a.what, a.unit) for a in rounded.adjustments] == [
        ("joint 'hip' axis turned onto the common axis", "rad"),
        ("joint 'swing_knee' axis turned onto the common axis", "rad"),
    ]
    for a in rounded.adjustments:
        assert a.amount == pytest.approx(expected, rel=1e-6)
    # Every axis is exactly the plane's normal, in both models, at any configuration.
    rng = np.random.default_rng(0)
    for model in (rounded.model, rounded.impact_model):
        q = rng.uniform(-1, 1, model.nq)
        np.testing.assert_allclose(np.abs(_world_axes(model, q)[:, 1]), 1.0, rtol=0, atol=1e-15)
    for lock in ("none", "stance"):
        assert _J(rounded, lock) == pytest.approx(_J(exact, lock), rel=1e-8)


def test_the_shipped_model_needs_no_adjustment() -> None:
    assert Biped(SHIPPED).adjustments == []


def test_a_tilted_axis_is_refused_beyond_the_tolerance_and_accepted_with_more() -> None:
    xml = _tilted_knee(1e-3)
    with pytest.raises(ModelError, match=r"not parallel.*over the tolerance 0\.0001 rad; "):
        Biped(xml)
    with pytest.raises(ModelError, match="--axis-tolerance accepts more"):
        Biped(xml)
    biped = Biped(xml, tolerances=Tolerances(axis=2e-3))
    (adjustment,) = biped.adjustments
    assert adjustment.what == "joint 'swing_knee' axis turned onto the common axis"
    assert adjustment.amount == pytest.approx(np.arctan(1e-3), rel=1e-9)


def test_a_tilted_plane_is_refused_beyond_the_tolerance() -> None:
    xml = _edit(
        '<child link="stance_shank"/>\n    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>',
        '<child link="stance_shank"/>\n    <origin xyz="0.0 0.0 0.0" rpy="0.001 0.0 0.0"/>',
    )
    with pytest.raises(ModelError, match=r"not horizontal \(0\.001 rad from it, over the"):
        Biped(xml)
    tilted = Biped(xml, tolerances=Tolerances(axis=2e-3))
    # It is the URDF projected onto the plane: every length along the tilted links times
    # cos(0.001), the sagittal moments of inertia turned (cos² I_yy + sin² I_zz).
    c, s = np.cos(1e-3), np.sin(1e-3)

    def projected(seg: Segment, i_zz: float) -> Segment:
        moment = c**2 * seg.inertia + s**2 * i_zz
        return Segment(seg.length * c, seg.mass, seg.com_from_upper_joint * c, moment)

    table = replace(TABLE1, thigh=projected(TABLE1.thigh, 0.00135))
    table = replace(table, shank=projected(TABLE1.shank, 0.00067))
    reference = Biped(biped_urdf(table))
    for mine, theirs in zip(tilted.links, reference.links, strict=True):
        np.testing.assert_allclose(astuple(mine)[1:], astuple(theirs)[1:], rtol=1e-12, atol=1e-15)
    assert _J(tilted) == pytest.approx(_J(reference), rel=1e-10)


def test_slightly_different_legs_get_their_mean() -> None:
    """A 5e-4 relative mass difference is averaged: the model is the exact one with the mean."""
    biped = Biped(_edit(SWING_SHANK_MASS, SWING_SHANK_MASS.replace("0.4", "0.4004")))
    (adjustment,) = biped.adjustments
    assert adjustment.what == "shank mass 0.4 vs 0.4004 set to the mean"
    assert adjustment.amount == pytest.approx(0.0004 / 0.4002, rel=1e-9)
    assert biped.links[0].mass == biped.links[3].mass == pytest.approx(0.4002, rel=1e-15)
    mean = _edit(SWING_SHANK_MASS, SWING_SHANK_MASS.replace("0.4", "0.4002"))
    exact = Biped(_edit(STANCE_SHANK_MASS, STANCE_SHANK_MASS.replace("0.4", "0.4002"), mean))
    assert exact.adjustments == []
    assert _J(biped) == pytest.approx(_J(exact), rel=1e-10)


def test_a_longer_leg_is_averaged_along_its_link() -> None:
    """The swing thigh 0.3 mm longer: both thighs 0.45015 m, the swing knee moved along it."""
    old = '<child link="swing_shank"/>\n    <origin xyz="0.0 0.0 0.45"'
    biped = Biped(_edit(old, old.replace("0.45", "0.4503")))
    lengths = [link.length for link in biped.links]
    np.testing.assert_allclose(lengths, [0.45, 0.45015, 0.45015, 0.45], rtol=1e-14)
    assert any(a.what.startswith("thigh (about the hip) length") for a in biped.adjustments)
    toe = biped.toe(np.array([0.0, 0.0, np.pi, np.pi]))  # legs straight down from the hip
    np.testing.assert_allclose(toe, [0.0, 0.0], atol=1e-14)


@pytest.mark.parametrize(
    ("old", "new", "words"),
    [
        pytest.param(
            '<child link="swing_shank"/>\n    <origin xyz="0.0 0.0 0.45"',
            '<child link="swing_shank"/>\n    <origin xyz="0.0 0.0 0.4725"',
            r"thigh \(about the hip\) length 0\.45 vs 0\.4725 \(0\.049 relative, "
            r"tolerance 0\.001\)",
            id="5%-longer-thigh",
        ),
        pytest.param(
            SWING_SHANK_MASS,
            SWING_SHANK_MASS.replace("0.4", "0.41"),
            r"shank mass 0\.4 vs 0\.41 \(0\.025 relative",
            id="2.5%-heavier-shank",
        ),
    ],
)
def test_different_legs_are_refused_naming_the_number_and_the_option(
    old: str, new: str, words: str
) -> None:
    with pytest.raises(ModelError, match=words) as refused:
        Biped(_edit(old, new))
    assert "not mirror images" in str(refused.value)
    assert "--mirror-tolerance accepts more" in str(refused.value)


def test_inertias_get_ten_times_the_tolerance() -> None:
    swing = SWING_SHANK_MASS + '\n      <inertia ixx="0.067" ixy="0.0" ixz="0.0" iyy="0.067"'
    five = Biped(_edit(swing, swing.replace('iyy="0.067"', 'iyy="0.0673"')))  # 4.5e-3
    assert [a.what for a in five.adjustments] == ["shank inertia 0.067 vs 0.0673 set to the mean"]
    twenty = _edit(
        swing,
        swing.replace(
            'ixx="0.067" ixy="0.0" ixz="0.0" iyy="0.067"',
            'ixx="0.069" ixy="0.0" ixz="0.0" iyy="0.069"',
        ),
    )
    with pytest.raises(ModelError, match=r"shank inertia 0\.067 vs 0\.069 .*tolerance 0\.01\)"):
        Biped(twenty)  # 2.9e-2


def test_a_hip_mass_with_a_small_inertia_is_accepted() -> None:
    """A point-like hip mass (1 kg, 1e-6 kg m^2) on the stance thigh: the thighs differ about
    the hip by that inertia only, which is averaged."""
    hip = SHIPPED.replace(
        "</robot>",
        '<link name="hip_mass"><inertial><mass value="1.0"/><inertia ixx="1e-6" ixy="0" '
        'ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial></link><joint name="hip_mass_joint"'
        ' type="fixed"><parent link="stance_thigh"/><child link="hip_mass"/>'
        '<origin xyz="0 0 0.45"/></joint></robot>',
    )
    biped = Biped(hip)
    (adjustment,) = biped.adjustments
    assert adjustment.what.startswith("thigh (about the hip) inertia 0.153001 vs 0.153")
    assert biped.links[1].mass == pytest.approx(1.8) and biped.links[2].mass == pytest.approx(0.8)


@pytest.mark.parametrize("axis", [-1e-3, float("nan"), 0.5])
def test_tolerances_out_of_range_are_refused(axis: float) -> None:
    with pytest.raises(Exception, match="axis tolerance must be a number in"):
        Tolerances(axis=axis)


def test_the_gait_records_the_adjustments_and_the_tolerances(tmp_path: Path) -> None:
    """optimize prints each adjustment and writes it to gait.json; simulate and view reload
    the model with the gait's tolerances (the default ones would refuse this URDF)."""
    urdf = tmp_path / "tilted.urdf"
    urdf.write_text(_tilted_knee(5e-4))

    refused = run_command("optimize", "--urdf", str(urdf), "--out", "o", cwd=tmp_path)
    assert refused.returncode == 2 and "--axis-tolerance" in refused.stderr
    assert not (tmp_path / "o").exists()
    done = run_command(
        "optimize", "--urdf", str(urdf), "--axis-tolerance", "1e-3", "--out", "o", cwd=tmp_path
    )
    assert done.returncode == 0, done.stderr
    line = "adjusted: joint 'swing_knee' axis turned onto the common axis (0.0005 rad)"
    assert done.stdout.splitlines()[0] == line
    model = json.loads((tmp_path / "o" / "gait.json").read_text())["model"]
    assert model["tolerances"] == {"axis": 1e-3, "mirror": 1e-3}
    assert [a["what"] for a in model["adjustments"]] == [line[10:].split(" (")[0]]
    assert model["adjustments"][0]["amount"] == pytest.approx(np.arctan(5e-4), rel=1e-9)
    walked = run_command(
        "simulate", "o/gait.json", "--steps", "1", "--out", "w", "--quiet", cwd=tmp_path
    )
    assert walked.returncode in (0, 1) and walked.stderr == "", walked.stderr
    shown = run_command("view", "o/gait.json", "--html", "v.html", "--steps", "1", cwd=tmp_path)
    assert shown.returncode == 0 and (tmp_path / "v.html").is_file(), shown.stderr
    bad = run_command(
        "optimize", "--urdf", str(urdf), "--mirror-tolerance", "-1", "--out", "x", cwd=tmp_path
    )
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
    assert "mirror tolerance must be a number in [0, 0.1]" in bad.stderr
