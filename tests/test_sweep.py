"""Sweeps: range parsing, executors that agree, the files a sweep writes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pinbiped import GaitOptions, InputError, shipped_urdf
from pinbiped.optimize import main
from pinbiped.sweep import parse_locks, parse_periods, run_sweep


def test_parse_periods_and_locks() -> None:
    assert parse_periods("0.4:1.0:0.05") == pytest.approx(np.arange(0.4, 1.0001, 0.05))
    assert len(parse_periods("0.4:1.0:0.05")) == 13
    assert parse_periods("0.6,0.5,0.6") == [0.5, 0.6]
    assert parse_locks("none,stance") == ["none", "stance"]
    for bad in ("0.4:0.3:0.1", "a,b", "0.4:1:0", "-1", "0.5:"):
        with pytest.raises(InputError):
            parse_periods(bad)
    with pytest.raises(InputError):
        parse_locks("none,bent")


def _run(**kw: object) -> list:
    return run_sweep(
        str(shipped_urdf()),
        GaitOptions(),
        [0.6, 0.7],
        ["none"],
        restarts=0,
        rounds=1,
        quiet=True,
        **kw,
    )  # type: ignore[arg-type]


def test_executors_agree() -> None:
    """Inline, a process pool and a Dask LocalCluster find the same optima.

    Bit-for-bit equality is not on offer: Eigen's vectorised kernels round
    differently with the arrays' memory alignment, and trust-constr's path
    amplifies that; J and the gait agree to solver precision.
    """
    distributed = pytest.importorskip("dask.distributed")
    inline = _run()
    pool = _run(workers=2)
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        dask = _run(dask_address=cluster.scheduler_address)
    for a, b, c in zip(inline, pool, dask, strict=True):
        assert a.success and b.success and c.success, (a.info, b.info, c.info)
        assert pytest.approx(a.J, rel=1e-10) == b.J
        assert pytest.approx(a.J, rel=1e-10) == c.J
        # The gait itself: knot angles [rad] and rates [rad/s]. The knots' second and
        # third derivatives are left out: J is nearly flat along torque-free motions (the
        # Gauss-Newton Hessian's condition number is ~1e13), so a solve converged to
        # optimality 1e-8 fixes them only to ~1e-4 relative, executor or not.
        for other in (b, c):
            np.testing.assert_allclose(other.knots[:, :2], a.knots[:, :2], rtol=0, atol=1e-5)


def test_cli_sweep_writes_runs_sweep_json_and_figure(tmp_path: Path) -> None:
    code = main(
        [
            "--period",
            "0.6,0.7",
            "--lock-knee",
            "none",
            "--restarts",
            "0",
            "--workers",
            "1",
            "--out",
            str(tmp_path),
            "--quiet",
        ]
    )
    assert code == 0
    doc = json.loads((tmp_path / "sweep.json").read_text())
    assert [r["period"] for r in doc["runs"]] == [0.6, 0.7]
    for run in doc["runs"]:
        assert {"period", "lock_knee", "J", "success", "iterations", "seconds", "gait"} <= set(run)
        gait = json.loads((tmp_path / run["gait"]).read_text())
        assert gait["J"] == pytest.approx(run["J"], rel=1e-12)
        assert gait["verification"]["forward_max_angle_error"] < 1e-5
    assert doc["runs"][1]["J"] < doc["runs"][0]["J"]
    assert (tmp_path / "J_vs_T.png").stat().st_size > 10_000
