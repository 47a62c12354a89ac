"""The optimiser end to end: the CLI on the benchmark, bad input, and a multi-start check."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pinbiped import Biped, GaitOptions, GaitProblem, solve_problem, solver
from pinbiped.model import exchange_angles
from pinbiped.optimize import main
from pinbiped.paths import shipped_urdf

CONTRACT = {
    "model": ["name", "urdf", "links"],
    "problem": ["period", "step_length", "slope", "lock_knee", "weights", "segments"],
    "solver": [
        "method",
        "success",
        "status",
        "message",
        "iterations",
        "seconds",
        "constraint_violation",
    ],
    "knots": ["t", "theta", "dtheta", "ddtheta", "dddtheta"],
    "samples": ["t", "theta", "dtheta", "ddtheta", "torque", "toe", "ground_reaction"],
    "impact": ["impulse", "velocity_before", "velocity_after", "kinetic_energy_loss"],
    "verification": [
        "forward_max_angle_error",
        "forward_max_velocity_error",
        "touchdown_time_error",
    ],
}


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "pinbiped.optimize", *args],
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_cli_benchmark(tmp_path: Path) -> None:
    out = tmp_path / "res"
    proc = _run("--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert "J = " in proc.stdout and "converged" in proc.stdout
    g = json.loads((out / "gait.json").read_text())
    assert g["format"] == "pinbiped.gait/1"
    for key, subkeys in CONTRACT.items():
        assert set(subkeys) <= set(g[key]), key
    assert g["solver"]["success"] and g["solver"]["constraint_violation"] <= 1e-8
    assert g["solver"]["optimality"] <= 1e-6
    assert g["problem"]["period"] == 0.6 and g["problem"]["lock_knee"] == "none"
    s, k = {n: np.array(v) for n, v in g["samples"].items()}, g["knots"]
    assert len(s["t"]) >= 101 and s["t"][0] == 0.0 and np.isclose(s["t"][-1], 0.6)
    # J is the integral of the squared torques in the file.
    assert np.isclose(np.trapezoid((s["torque"] ** 2).sum(axis=1), s["t"]), g["J"], rtol=1e-3)
    # Touchdown at the step length; cyclic angles and rates.
    np.testing.assert_allclose(s["toe"][-1], [0.35, 0.0], atol=1e-9)
    np.testing.assert_allclose(s["toe"][0], [-0.35, 0.0], atol=1e-9)
    np.testing.assert_allclose(k["theta"][0], exchange_angles(k["theta"][-1]), atol=1e-12)
    np.testing.assert_allclose(k["dtheta"][0], g["impact"]["velocity_after"], atol=1e-8)
    np.testing.assert_allclose(k["dtheta"][-1], g["impact"]["velocity_before"], atol=1e-12)
    # Knees flex only; the toe clears the ground; the stance foot is pressed down.
    assert np.all(s["theta"][:, 1] - s["theta"][:, 0] <= 1e-9)
    assert np.all(s["theta"][:, 3] - s["theta"][:, 2] >= -1e-9)
    assert s["toe"][1:-1, 1].min() >= -1e-6
    assert g["impact"]["kinetic_energy_loss"] > 0 and g["impact"]["impulse"][1] > 0
    # The plan walks: feed-forward simulation reproduces it (paper Fig. 10).
    v = g["verification"]
    assert v["forward_max_angle_error"] <= 1e-5
    assert abs(v["touchdown_time_error"]) <= 1e-6


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--period", "-1"], "positive"),
        (["--lock-knee", "bent"], "choose from"),
        (["--urdf", "nowhere.urdf"], "cannot read"),
        (["--step-length", "3"], "reach less than 1.8 m"),
        (["--step-length", "-0.1"], "positive"),
        (["--weights", "1", "-1", "1", "1"], "non-negative"),
        (["--weights", "0", "0", "0", "0"], "not all zero"),
        (["--weights", "1", "1"], "--weights"),
        (["--segments", "0"], "segments"),
        (["--slope", "-31"], "±30"),
        (["--clearance", "maybe"], "--clearance"),
        (["--period", "free", "--period-bounds", "0.7", "0.5"], "period bounds"),
        (["--period", "free", "--lock-knee", "none,stance"], "free"),
        (["--period-bounds", "0.4", "0.9"], "--period-bounds is for --period free"),
        (["--max-iterations", "0"], "--max-iterations"),
        (["--slope", "60"], "slope"),
        (["--period", "0.5:inf:0.1"], "--period"),
        (["--period", "nan"], "positive"),
        (["--row-scale", "0"], "row scale must be a positive number"),
        (["--row-scale", "inf"], "row scale must be a positive number"),
        (["--trunk", "lump"], "--trunk is for --robot"),
        (["--robot", "atlas"], "invalid choice"),
        (["--robot", "human", "--trunk", "half"], "invalid choice"),
        (["--workers", "0", "--period", "0.5,0.6"], "--workers"),
        (["--dask", "tcp://127.0.0.1:1"], "--dask is for sweeps"),
        (["--period", "0.5,0.6", "--dask", "not a url::"], "no Dask scheduler there"),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path: Path, capsys, args, words) -> None:
    out = tmp_path / "res"
    with pytest.raises(SystemExit) as exc:
        raise SystemExit(main([*args, "--out", str(out)]))
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert words in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not out.exists()


def test_bad_urdf_exits_2(tmp_path: Path) -> None:
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'/></robot>")
    proc = _run("--urdf", str(bad), "--out", str(tmp_path / "res"))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "res").exists()


@pytest.mark.parametrize("lock", ["none", "stance"])
@pytest.mark.parametrize("period", [0.5, 0.6])
def test_default_start_reaches_the_lowest_j_of_many_starts(biped: Biped, lock, period) -> None:
    problem = GaitProblem(biped, GaitOptions(period=period, lock_knee=lock))
    default = solve_problem(problem)
    assert default.info.success
    rng = np.random.default_rng(2026)
    found = []
    for _ in range(3):
        start = problem.initial_guess() + rng.normal(scale=0.3, size=problem.n_x)
        sol = solve_problem(problem, start)
        if sol.info.success:
            found.append(sol.J)
    assert found, "no random start converged"
    assert min(found) * (1 + 1e-7) >= default.J, (default.J, found)


def test_out_below_a_file_is_refused_before_solving(tmp_path: Path, capsys) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["--out", str(blocker / "sub")]) == 2
    assert "is a file" in capsys.readouterr().err


def test_more_segments_never_raise_j(biped: Biped) -> None:
    found = [solve_problem(GaitProblem(biped, GaitOptions(segments=m))) for m in (1, 2, 4)]
    assert all(sol.info.success for sol in found)
    j = [sol.J for sol in found]
    assert j[1] <= j[0] * (1 + 1e-9) and j[2] <= j[1] * (1 + 1e-9), j


def test_restarts_on_one_gait_keep_the_lowest_j(tmp_path: Path, capsys) -> None:
    """--restarts K on a single solve, on a pool: the default with the rows scaled by each of
    PATH_SCALES first, then seeded random starts."""
    from pinbiped.solver import PATH_SCALES, solve_best

    args = ["--period", "0.8", "--lock-knee", "stance", "--restarts", "3", "--workers", "2"]
    assert main([*args, "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "J from 4 starts: default" in out and "restart 1" in out and "restart 2" not in out
    assert all(f"row scale {k:g} " in out for k in PATH_SCALES) and len(PATH_SCALES) == 2
    written = json.loads((tmp_path / "gait.json").read_text())
    options = GaitOptions(period=0.8, lock_knee="stance")
    problem = GaitProblem(Biped.from_urdf(shipped_urdf()), options)
    best, starts = solve_best(problem, str(shipped_urdf()), 3, workers=1)
    assert [label for label, _, _ in starts] == [
        "default",
        "row scale 3",
        "row scale 10",
        "restart 1",
    ]
    assert written["J"] == pytest.approx(best.J, rel=1e-12)
    # The lowest, to IMPROVEMENT: a later start replaces the one kept only if that much lower.
    lowest = min(J for _, J, ok in starts if ok)
    assert any(J == best.J for _, J, ok in starts if ok)
    assert lowest <= best.J <= lowest / (1 - solver.IMPROVEMENT)


def test_forward_warnings_say_only_what_was_measured() -> None:
    from pinbiped.optimize import _forward_warnings

    on = {"clearance": True, "check_intervals": 24}
    assert (
        _forward_warnings({"touchdown_time_error": 1.3e-14, "forward_min_toe_height": 4e-4}, on)
        == []
    )
    (line,) = _forward_warnings(
        {"touchdown_time_error": 1e-13, "forward_min_toe_height": -1.4e-5}, on
    )
    assert "1.4e-05 m below the ground" in line and "k T / 24" in line and "touches" not in line
    (line,) = _forward_warnings(
        {"touchdown_time_error": -0.009, "forward_min_toe_height": 5e-4}, on
    )
    assert line.endswith("touches down 0.009 s before T")
    off = {"clearance": False}
    lines = _forward_warnings({"touchdown_time_error": None, "forward_min_toe_height": -1e-3}, off)
    assert "does not touch down by 1.5 T" in lines[0] and "clearance is off" in lines[1]


def test_a_contact_the_ground_cannot_make_is_a_warning_with_its_numbers(biped: Biped) -> None:
    """The benchmark's gait needs none (gait.json's ``ground`` of a real solve); a pulled
    foot, a pulling impulse or an old stance foot driven into the ground each say so, with
    the number, and what adds the constraints (or that --friction's rows did not hold it);
    a shortfall at rounding level (below ROW_TOL of the step's scale) is none."""
    from dataclasses import replace

    from pinbiped.optimize import _contact_warnings

    gait = solve_problem(GaitProblem(biped, GaitOptions())).gait(verify=False)
    assert gait.ground["feasible"] and _contact_warnings(gait) == []
    pulled = {**gait.ground, "min_normal_force": -104.73, "feasible": False}
    (line,) = _contact_warnings(replace(gait, ground=pulled))
    assert "stance foot pulled down (normal force to -104.7 N)" in line
    assert "impulse" not in line and "--friction MU adds them" in line
    both = {**pulled, "impulse_normal": -0.0038, "stance_foot_lift_off_speed": -0.0047}
    (line,) = _contact_warnings(
        replace(gait, ground=both, problem={**gait.problem, "friction": 0.8})
    )
    assert "(-0.0038 N s)" in line and "into the ground after the impact (0.0047 m/s)" in line
    assert line.endswith("(the friction rows of --friction did not hold it)")
    rounding = {
        **gait.ground,
        "min_normal_force": -1e-9,
        "impulse_normal": -1e-12,
        "stance_foot_lift_off_speed": -1e-10,
        "feasible": False,
    }
    assert _contact_warnings(replace(gait, ground=rounding)) == []
