"""The gait atlas: cells agree with single solves, the fit, resume, Dask, failures, bad input."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pinbiped import Biped, GaitOptions, GaitProblem, solve_problem
from pinbiped.atlas import curvature_fit, optimal_steps, power_law_fit

from .conftest import run_command

GRID = ["--period", "0.5:0.7:0.1", "--step-length", "0.3:0.4:0.05"]


def _cells(out: Path) -> dict[tuple[float, float], dict]:
    doc = json.loads((out / "atlas.json").read_text())
    assert doc["format"] == "pinbiped.atlas/1"
    return {(c["period"], c["step_length"]): c for c in doc["cells"]}


@pytest.fixture(scope="module")
def atlas(tmp_path_factory: pytest.TempPathFactory) -> Path:
    cwd = tmp_path_factory.mktemp("atlas")
    done = run_command("atlas", *GRID, "--workers", "1", "--out", "a", cwd=cwd)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "9 cells solved (0 not converged, 0 out of reach)" in done.stdout
    return cwd / "a"


def test_cells_agree_with_single_solves(atlas: Path, biped: Biped) -> None:
    cells = _cells(atlas)
    assert len(cells) == 9
    for (period, step), cell in cells.items():
        single = solve_problem(GaitProblem(biped, GaitOptions(period=period, step_length=step)))
        assert cell["J"] == pytest.approx(single.J, rel=1e-8, abs=0)
        assert cell["J_per_distance"] == pytest.approx(cell["J"] / step)
        assert cell["speed"] == pytest.approx(step / period)
        assert (atlas / cell["gait"]).is_file()
    assert (atlas / "atlas_maps.png").stat().st_size > 10_000


def test_power_law_fit_on_synthetic_data() -> None:
    v = np.linspace(0.5, 2.0, 12)
    exact = power_law_fit(v, 0.7 * v**0.42)
    assert exact["b"] == pytest.approx(0.42, abs=1e-12)
    assert exact["a"] == pytest.approx(0.7, rel=1e-12)
    rng = np.random.default_rng(0)
    noisy = power_law_fit(v, 0.7 * v**0.42 * np.exp(rng.normal(scale=0.02, size=v.size)))
    assert noisy["b_low"] < 0.42 < noisy["b_high"]
    assert noisy["b_high"] - noisy["b_low"] < 0.1


def test_curvature_fit_on_synthetic_data() -> None:
    """A straight power law has c = 0; ln y = 0.5 ln v - 0.3 (ln v)² has c = -0.3 and a
    local exponent of 0.5 - 0.6 ln v."""
    v = np.linspace(0.3, 2.0, 15)
    straight = curvature_fit(v, 0.7 * v**0.42)
    assert straight["c"] == pytest.approx(0.0, abs=1e-12)
    assert straight["b_local_low"] == pytest.approx(0.42, abs=1e-12)
    lv = np.log(v)
    curved = curvature_fit(v, np.exp(0.5 * lv - 0.3 * lv**2))
    assert curved["c"] == pytest.approx(-0.3, abs=1e-12)
    assert (curved["a"], curved["b"]) == (pytest.approx(1.0, abs=1e-12), pytest.approx(0.5))
    assert curved["b_local_low"] == pytest.approx(0.5 - 0.6 * np.log(0.3), abs=1e-12)
    assert curved["b_local_high"] == pytest.approx(0.5 - 0.6 * np.log(2.0), abs=1e-12)
    rng = np.random.default_rng(1)
    noisy = curvature_fit(v, np.exp(0.5 * lv - 0.3 * lv**2 + rng.normal(scale=0.02, size=15)))
    assert noisy["c_low"] < -0.3 < noisy["c_high"] < 0.0


def test_optimal_steps_on_a_known_bowl() -> None:
    """cost = (s - 0.5 v)² + 1: the least cost at each speed is at s = 0.5 v."""
    periods, steps = np.linspace(0.4, 1.2, 30), np.linspace(0.2, 0.8, 30)
    t, s = np.meshgrid(periods, steps, indexing="ij")
    v, best = optimal_steps(periods, steps, (s - 0.5 * (s / t)) ** 2 + 1.0)
    assert len(v) > 5
    np.testing.assert_allclose(best, 0.5 * v, rtol=0.03)  # bilinear interpolation: 2 %


def _finished(out: Path) -> list[Path]:
    """The cell files written whole: not a write's temporary (``.NAME.XXXX.json``, which
    pathlib's glob matches too; counted, it made an interruption look as if it lost a cell)."""
    return [p for p in (out / "cells").glob("*.json") if not p.name.startswith(".")]


def test_resume_after_an_interruption_gives_the_same_atlas(atlas: Path, tmp_path: Path) -> None:
    out = tmp_path / "a"
    cmd = [sys.executable, "-m", "pinbiped.atlas", *GRID, "--workers", "1", "--out", str(out)]
    run = subprocess.Popen(
        cmd,
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # if pytest runs as `&`
    )
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(_finished(out)) < 3:
        time.sleep(0.05)
    os.kill(run.pid, signal.SIGINT)
    _, err = run.communicate(timeout=60)
    assert run.returncode == 130, err
    kept = len(_finished(out))
    assert 3 <= kept < 9
    assert not (out / "atlas.json").exists()
    done = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    again, first = _cells(out), _cells(atlas)
    for key, cell in first.items():
        assert again[key]["J"] == pytest.approx(cell["J"], rel=1e-10, abs=0)


def test_a_finished_atlas_run_again_solves_nothing(
    atlas: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Its rounds had settled (no cell improved): a rerun reads the cells and writes the
    same atlas without a solve; a cell written anew unsettles it."""
    import pinbiped.atlas as atlas_module

    solves: list[int] = []
    real = atlas_module._run

    def counted(executor: object, jobs: list, progress: object, finished: object) -> None:
        solves.append(len(jobs))
        real(executor, jobs, progress, finished)

    monkeypatch.setattr(atlas_module, "_run", counted)
    out = tmp_path / "again"
    shutil.copytree(atlas, out)
    assert (out / "cells" / atlas_module.SETTLED).is_file()
    assert atlas_module.main([*GRID, "--workers", "1", "--out", str(out), "--quiet"]) == 0
    assert sum(solves) == 0
    again, first = _cells(out), _cells(atlas)
    assert {k: c["J"] for k, c in again.items()} == {k: c["J"] for k, c in first.items()}
    next(iter((out / "cells").glob("*.json"))).unlink()  # one cell to solve again
    assert atlas_module.main([*GRID, "--workers", "1", "--out", str(out), "--quiet"]) == 0
    assert solves[0] == 0 and solves[1] == 1 and sum(solves[2:]) > 0  # and a round after it


def test_unreachable_and_failing_cells_do_not_stop_the_atlas(tmp_path: Path) -> None:
    done = run_command(
        "atlas",
        "--period",
        "0.6",
        "--step-length",
        "0.35,1.85",
        "--max-iterations",
        "3",
        "--workers",
        "1",
        "--out",
        "a",
        cwd=tmp_path,
    )
    assert done.returncode == 1, done.stdout + done.stderr
    cells = _cells(tmp_path / "a")
    assert cells[(0.6, 1.85)] == {
        "period": 0.6,
        "step_length": 1.85,
        "speed": 1.85 / 0.6,
        "reachable": False,
    }
    assert cells[(0.6, 0.35)]["success"] is False


def test_atlas_on_a_dask_local_cluster(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        done = run_command(
            "atlas",
            "--period",
            "0.5,0.6",
            "--step-length",
            "0.35",
            "--dask",
            cluster.scheduler_address,
            "--out",
            "a",
            cwd=tmp_path,
        )
    assert done.returncode == 0, done.stdout + done.stderr
    assert len(_cells(tmp_path / "a")) == 2


@pytest.mark.parametrize(
    "args",
    [
        ["--period", "0.6", "--step-length", "x"],
        ["--period", "0.6:0.5:0.1", "--step-length", "0.35"],
        ["--period", "0.6", "--step-length", "0.35", "--lock-knee", "none,stance"],
        ["--period", "0.6"],
    ],
)
def test_bad_atlas_input(tmp_path: Path, args: list[str]) -> None:
    done = run_command("atlas", *args, "--out", "a", cwd=tmp_path)
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert not (tmp_path / "a" / "atlas.json").exists()


def test_cells_of_another_atlas_are_refused(atlas: Path, tmp_path: Path) -> None:
    import shutil

    shutil.copytree(atlas / "cells", tmp_path / "a" / "cells")
    done = run_command("atlas", *GRID, "--slope", "2", "--out", "a", cwd=tmp_path)
    assert done.returncode == 2
    assert "a cell of another atlas" in done.stderr


def test_a_cell_whose_solver_fails_does_not_stop_the_atlas(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A SolverError in one cell (proxsuite's impact QP at a wild iterate) makes that cell
    not converged; the others are solved and the atlas written."""
    from pinbiped import atlas, shipped_urdf
    from pinbiped.errors import SolverError

    real = atlas.solve_point

    def flaky(urdf, options, *rest):  # type: ignore[no-untyped-def]
        if options.period == 0.5:
            raise SolverError("impact QP not solved: proxsuite status PROXQP_MAX_ITER_REACHED")
        return real(urdf, options, *rest)

    monkeypatch.setattr(atlas, "solve_point", flaky)
    urdf, base = str(shipped_urdf()), GaitOptions()
    cells = atlas.run_atlas(urdf, base, [0.5, 0.6], [0.35], tmp_path, quiet=True)
    assert not cells[(0.5, 0.35)].success and cells[(0.6, 0.35)].success
    atlas.write_atlas(urdf, base, [0.5, 0.6], [0.35], cells, tmp_path)
    rows = _cells(tmp_path)
    assert rows[(0.5, 0.35)]["success"] is False and "impact QP" in rows[(0.5, 0.35)]["message"]
    again = atlas.run_atlas(urdf, base, [0.5, 0.6], [0.35], tmp_path, quiet=True)  # resumed
    assert not again[(0.5, 0.35)].success


def test_an_older_cell_through_the_ground_is_solved_again(biped: Biped, tmp_path: Path) -> None:
    """A cell an older pinbiped wrote (no ground_rows key) whose converged gait has the
    stance knee below the ground is not kept on resume: the cell is solved again, above
    the ground. Such a gait: Table 1 from the guess with its stance shank turned by 3.1
    rad, solved without the ground rows (J = 0.199, the knee 0.45 m below)."""
    from pinbiped import shipped_urdf
    from pinbiped.atlas import _write_cell, run_atlas
    from pinbiped.solver import WARM_VIOLATION, _solve_once
    from pinbiped.sweep import SweepPoint

    problem = GaitProblem(biped, GaitOptions())
    knots = problem.knots(problem.initial_guess())
    knots[:, 0, 0] += 3.1
    through = _solve_once(problem, problem.x_from_knots(knots), 3000, WARM_VIOLATION)
    assert through.info.success and abs(through.J - 0.199) < 5e-4
    assert -0.46 < through.problem.lowest_ground_point(through.x)[1] < -0.44
    cells = tmp_path / "cells"
    cells.mkdir()
    point = SweepPoint(problem.options, through.J, through.objective, through.info,
                       problem.knots(through.x), "default")  # fmt: skip
    _write_cell(cells, point)
    (cell,) = cells.glob("T*.json")
    doc = json.loads(cell.read_text())
    del doc["ground_rows"]  # as an older pinbiped wrote it
    cell.write_text(json.dumps(doc))
    done = run_atlas(str(shipped_urdf()), GaitOptions(), [0.6], [0.35], tmp_path, quiet=True)
    kept = done[(0.6, 0.35)]
    assert kept is not None and kept.success
    assert abs(kept.J - 0.6028827094) < 1e-8  # the benchmark optimum, not J = 0.199
