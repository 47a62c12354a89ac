"""The gait exported as joint trajectories: checked by forward kinematics of the URDF itself."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from pinbiped import Gait

from .conftest import run_command


@pytest.fixture(scope="module", params=["none", "stance"])
def solved(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("gait")
    done = run_command(
        "optimize",
        "--lock-knee",
        request.param,
        "--slope",
        "2",
        "--out",
        str(out),
        "--quiet",
        cwd=out,
    )
    assert done.returncode == 0, done.stderr
    return out / "gait.json"


def _angles(model: pin.Model, q: np.ndarray) -> np.ndarray:
    """Absolute link angles (from +z toward +x) from the joint and toe positions."""
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    points = [data.oMi[j].translation for j in range(1, 5)]
    points.append(data.oMf[model.getFrameId("swing_toe")].translation)
    d = np.diff(np.array(points), axis=0)
    return np.arctan2(d[:, 0], d[:, 2])


def test_exported_angles_and_torques_are_the_urdfs_own(solved: Path, tmp_path: Path) -> None:
    """The URDF loaded by Pinocchio alone, at the exported joint angles, puts the links at
    the gait's angles, sample for sample, every step; RNEA there gives the exported
    torques; the stance leg alternates and the foot moves one step along the slope."""
    gait = Gait.read(solved)
    period = gait.problem["period"]
    rate = 120 / period  # the export's samples fall on the gait file's 121 sample times
    out = tmp_path / "traj.npz"
    done = run_command(
        "export",
        str(solved),
        "--steps",
        "3",
        "--rate",
        repr(rate),
        "--out",
        str(out),
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    cols = dict(np.load(out))
    names = [str(n) for n in cols["joint_names"]]
    assert names == ["stance_ankle", "stance_knee", "hip", "swing_knee"]
    assert len(cols["t"]) == 3 * 120 + 1
    model = pin.buildModelFromUrdf(gait.model["urdf"])
    data = model.createData()
    theta = np.array(gait.samples["theta"])
    for n in range(0, len(cols["t"]), 7):
        q = np.array([cols[f"q_{j}"][n] for j in names])
        dq = np.array([cols[f"dq_{j}"][n] for j in names])
        ddq = np.array([cols[f"ddq_{j}"][n] for j in names])
        k = n % 120 if n < len(cols["t"]) - 1 else 120
        wrapped = np.angle(np.exp(1j * (_angles(model, q) - theta[k])))
        np.testing.assert_allclose(wrapped, 0.0, atol=1e-9, err_msg=f"sample {n}")
        tau = pin.rnea(model, data, q, dq, ddq)
        np.testing.assert_allclose(tau, [cols[f"tau_{j}"][n] for j in names], atol=1e-9)
    np.testing.assert_array_equal(cols["stance_leg"][[0, 119, 120, 240, 360]], [0, 0, 1, 0, 0])
    slope, step = gait.problem["slope"], gait.problem["step_length"]
    np.testing.assert_allclose(
        [cols["stance_foot_x"][240], cols["stance_foot_z"][240]],
        [2 * step * np.cos(slope), -2 * step * np.sin(slope)],
        atol=1e-12,
    )
    np.testing.assert_allclose(cols["touchdown_times"], period * np.arange(1, 4), rtol=1e-15)


def test_csv_holds_the_same_columns(solved: Path, tmp_path: Path) -> None:
    out, npz = tmp_path / "traj.csv", tmp_path / "traj.npz"
    for path in (out, npz):
        done = run_command("export", str(solved), "--rate", "200", "--out", str(path), cwd=tmp_path)
        assert done.returncode == 0, done.stderr
    cols = dict(np.load(npz))
    with out.open() as fh:
        rows = list(csv.reader(fh))
    header, body = rows[0], np.array(rows[1:], dtype=float)
    for k, name in enumerate(header):
        np.testing.assert_array_equal(body[:, k], cols[name].astype(float), err_msg=name)


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--steps", "0"], "--steps must be an integer in 1..10000"),
        (["--rate", "0"], "--rate must be in (0, 100000] Hz"),
        (["--rate", "nan"], "--rate must be in"),
        (["--steps", "10000", "--rate", "100000"], "samples (10000 steps at 100000 Hz) of 23"),
        (["--steps", "10000", "--rate", "1000"], "values; lower --steps or --rate"),
        (["--out", "{gait}"], "--out is the gait file itself"),
        (["--format", "xlsx"], "invalid choice"),
    ],
)
def test_bad_input_is_one_line_and_writes_nothing(
    solved: Path, tmp_path: Path, args: list[str], words: str
) -> None:
    argv = [a.format(gait=solved) for a in args]
    if "--out" not in argv:
        argv += ["--out", str(tmp_path / "x.csv")]
    proc = run_command("export", str(solved), *argv, cwd=tmp_path)
    assert proc.returncode == 2 and words in proc.stderr, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(("robot", "up"), [("human", 1), ("bolt", 2)])  # y-up, z-up URDFs
def test_a_reduced_robot_walks_the_gait_on_its_own_joints(
    robot: str, up: int, tmp_path: Path
) -> None:
    """--robot's gait exported on the whole robot's joints: Pinocchio's forward kinematics
    of the robot's own URDF (root fixed upright), at the exported angles, puts each leg's
    knee and sole where the 4-link model has them relative to the hip, in the plane
    (front = +x of the root, up = its +y or +z), leg by leg as they alternate."""
    from pinbiped import Biped
    from pinbiped.robots import load_robot, robot_urdf, sagittal_leg

    extra = ["--period", "0.55", "--step-length", "0.6"] if robot == "human" else []
    done = run_command("optimize", "--robot", robot, *extra, "--out", "o", "--quiet", cwd=tmp_path)
    assert done.returncode in (0, 1), done.stderr
    gait = Gait.read(tmp_path / "o" / "gait.json")
    period = gait.problem["period"]
    out = tmp_path / "t.npz"
    assert (
        run_command(
            "export",
            "o/gait.json",
            "--steps",
            "2",
            "--rate",
            repr(120 / period),
            "--out",
            str(out),
            cwd=tmp_path,
        ).returncode
        == 0
    )
    cols = dict(np.load(out))
    origin = gait.model["reduced_from"]
    model = load_robot(robot_urdf(origin["urdf"]))
    data = model.createData()
    ends = (origin["end_frame"], origin["other_end_frame"])
    legs = [
        sagittal_leg(model, names, origin["posture"], end, origin["sole_depth"])
        for names, end in zip((origin["leg"], origin["other_leg"]), ends, strict=True)
    ]
    pin.forwardKinematics(model, data, legs[0].q0)
    sole = [  # each leg's contact point, fixed in its knee's body
        data.oMi[model.getJointId(names[1])].actInv(leg.contact)
        for names, leg in zip((origin["leg"], origin["other_leg"]), legs, strict=True)
    ]
    four = Biped.from_urdf(tmp_path / "o" / f"{robot}_drop.urdf")
    theta = np.array(gait.samples["theta"])
    plane = [0, up]  # front, up coordinates of the root frame
    for n in range(0, len(cols["t"]) - 1, 5):
        q = pin.neutral(model)
        for j in range(1, model.njoints):
            if model.joints[j].nq == 1:
                q[model.joints[j].idx_q] = cols[f"q_{model.names[j]}"][n]
        pin.forwardKinematics(model, data, q)
        points = four.points(theta[n % 120])  # ankle, knee, hip, knee, toe (x, z)
        stance = int(cols["stance_leg"][n])
        for k, names in enumerate((origin["leg"], origin["other_leg"])):
            hip = data.oMi[model.getJointId(names[0])].translation
            knee = data.oMi[model.getJointId(names[1])].translation
            contact = data.oMi[model.getJointId(names[1])].act(sole[k])
            want_knee, want_sole = (points[1], points[0]) if k == stance else (points[3], points[4])
            np.testing.assert_allclose((knee - hip)[plane], want_knee - points[2], atol=1e-9)
            np.testing.assert_allclose((contact - hip)[plane], want_sole - points[2], atol=1e-9)
