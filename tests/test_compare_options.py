"""benchmarks/compare_options.py: two bench_options runs compared case by case."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _row(case: str, iterations: int, objective: float) -> dict[str, object]:
    return {"case": case, "iterations": iterations, "objective": objective}


def test_two_runs_are_compared_case_by_case(tmp_path: Path) -> None:
    before = [_row("a", 100, 1.0), _row("b", 300, 2.0), _row("c", 40, 3.0)]
    after = [_row("a", 90, 1.0 + 1e-9), _row("b", 120, 2.2), _row("c", 400, 2.7)]
    after.append({"case": "d", "error": "refused"})  # a refused case is left out
    for name, rows in (("before", before), ("after", after)):
        (tmp_path / f"{name}.json").write_text(json.dumps(rows))
    done = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "compare_options.py"),
         str(tmp_path / "before.json"), str(tmp_path / "after.json")],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    lines = done.stdout.splitlines()
    assert "| b | 300 | 120 | +1.00e-01 (higher) |" in lines
    assert "| c | 40 | 400 | -1.00e-01 (lower) |" in lines
    assert not any(line.startswith("| a |") for line in lines)  # J within rtol, 10 fewer
    assert lines[-1] == (
        "3 cases: iterations 440 -> 610, median 100 -> 120, over 150 1 -> 1; "
        "objective higher on 1, lower on 1 (rtol 1e-06)"
    )


def test_a_file_that_is_no_run_is_refused_on_one_line(tmp_path: Path) -> None:
    (tmp_path / "x.json").write_text('[{"name": 1}]')
    done = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "compare_options.py"),
         str(tmp_path / "x.json"), str(tmp_path / "missing.json")],
        capture_output=True, text=True,
    )  # fmt: skip
    assert done.returncode == 2 and done.stderr.count("\n") == 1
    assert "error" in done.stderr and "Traceback" not in done.stderr
