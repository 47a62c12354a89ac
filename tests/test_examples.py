"""The examples run (in a reduced form) so that they cannot rot."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_reproduce_paper_quick(tmp_path: Path) -> None:
    proc = subprocess.run(
        [
            sys.executable,
            str(ROOT / "examples" / "reproduce_paper.py"),
            "--out",
            str(tmp_path),
            "--quick",
            "--restarts",
            "0",
            "--workers",
            "1",
            "--quiet",
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    report = (tmp_path / "REPRODUCTION.md").read_text()
    assert "| the paper says | found here | holds? |" in report
    for fig in (
        "fig5_stick",
        "fig6_torque",
        "fig7_velocity",
        "fig8_no_flexion",
        "fig9_J_vs_T",
        "fig10_forward",
    ):
        assert (tmp_path / f"table1_{fig}.png").stat().st_size > 10_000, fig


def test_friction_figure_quick(tmp_path: Path) -> None:
    out = tmp_path / "friction.png"
    script = str(ROOT / "examples" / "friction_figure.py")
    done = subprocess.run(
        [sys.executable, script, "--out", str(out), "--mu", "0.4"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert out.stat().st_size > 10_000
    lines = done.stdout.splitlines()
    assert lines[1].startswith("μ = 0.4: J = ") and "converged True" in lines[1]
    assert "swing ratio up to 0.4000, impact 0.4000" in lines[1]


def test_atlas_report_quick(tmp_path: Path) -> None:
    script = str(ROOT / "examples" / "atlas_report.py")
    args = ["--out", str(tmp_path), "--results", str(tmp_path / "r"), "--grid", "3"]
    done = subprocess.run(
        [sys.executable, script, *args, "--pairs", "table1:torque", "--workers", "1"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    text = (tmp_path / "ATLAS.md").read_text()
    assert "| table1 | torque |" in text and "Atlases in this run: table1 torque." in text
    assert (tmp_path / "atlas_table1_maps.png").stat().st_size > 10_000
    row = next(line for line in text.splitlines() if line.startswith("| table1 | torque |"))
    again = [sys.executable, script, *args, "--pairs", "table1:torque", "--reuse"]
    reused = subprocess.run(again, capture_output=True, text=True, timeout=600)
    assert reused.returncode == 0 and "another grid" not in reused.stdout, reused.stderr
    assert row in (tmp_path / "ATLAS.md").read_text()
    # an atlas of another grid in --results is not reused: the atlas command runs (and
    # resumes from the cells of this grid, which are there, re-solving none)
    atlas = tmp_path / "r" / "table1_torque" / "atlas.json"
    doc = json.loads(atlas.read_text())
    atlas.write_text(json.dumps({**doc, "periods": doc["periods"][:2]}))
    rerun = subprocess.run(again, capture_output=True, text=True, timeout=600)
    assert rerun.returncode == 0 and "an atlas of another grid" in rerun.stdout, rerun.stderr
    assert json.loads(atlas.read_text())["periods"] == doc["periods"]
    assert row in (tmp_path / "ATLAS.md").read_text()
