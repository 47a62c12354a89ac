"""The numbers README.md and docs/ quote from runs agree with fresh runs (check_docs.py)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _check_docs() -> Any:
    sys.path.insert(0, str(ROOT / "examples"))
    try:
        import check_docs
    finally:
        sys.path.pop(0)
    return check_docs


# One test per source, block and snippet (check_docs.py --check --only NAME): together they
# took 247 s in one process, the suite's longest test; apart the workers share them.
@pytest.mark.parametrize("name", _check_docs().names())
def test_quoted_numbers_agree_with_fresh_runs(name: str) -> None:
    proc = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "check_docs.py"), "--check", "--only", name],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "the docs agree with fresh runs" in proc.stdout


def test_an_unknown_name_is_refused() -> None:
    proc = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "check_docs.py"), "--check", "--only", "nope"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2 and "no source, block or table named nope" in proc.stdout


@pytest.mark.parametrize("block_name", ["default", "human"])
def test_a_stale_number_is_caught(block_name: str) -> None:
    """The checker is not blind: one iteration count more in a quoted block fails it."""
    import re

    sys.path.insert(0, str(ROOT / "examples"))
    try:
        import check_docs
    finally:
        sys.path.pop(0)
    block = next(b for b in check_docs.BLOCKS if b.name == block_name)
    doc = (ROOT / block.doc).read_text()
    head = f"$ {block.command}\n"
    start = doc.index(head) + len(head)
    end = doc.index("```", start)
    output = doc[start:end]
    count = re.search(r"(\d+) iterations", output)
    assert count is not None
    stale = output.replace(count.group(0), f"{int(count.group(1)) + 1} iterations", 1)
    changed = doc[:start] + stale + doc[end:]
    assert check_docs.check_block(doc, block, output)[1] == []
    assert check_docs.check_block(changed, block, output)[1] != []


def test_a_benchmark_table_is_compared_but_for_its_seconds() -> None:
    sys.path.insert(0, str(ROOT / "examples"))
    try:
        import check_docs
    finally:
        sys.path.pop(0)
    header = "| variant | iterations per case | total | slowest [s] | converged |"
    row = "| as shipped | 28, 43 | 71 | 0.32 | 2/2 |"
    assert check_docs._cells_agree(header, row, row.replace("0.32", "0.61"))  # a time
    assert not check_docs._cells_agree(header, row, row.replace("28, 43", "28, 44"))
    assert not check_docs._cells_agree(header, row, row.replace("2/2", "1/2"))
    printed = f"# machine\n{header}\n|---|---|---|---|---|\n{row}\n\nmore text"
    assert check_docs._pick(printed, header) == f"{header}\n|---|---|---|---|---|\n{row}"
    summary = "iterations: median 102, 90th percentile 327"
    assert check_docs._pick(f"x\n{summary}\n", "iterations: median 1") == summary


def test_a_table_and_its_summary_are_written_from_one_run(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A summary rewritten (its worst case changed) takes its table's rows along, though
    these differ only in seconds: the README quoted one run's summary over another's rows."""
    sys.path.insert(0, str(ROOT / "examples"))
    try:
        import check_docs
    finally:
        sys.path.pop(0)
    header = "| case | its | solve [s] |"
    doc = (
        f"<!-- table: t -->\n{header}\n|---|---|---|\n| a | 3 | 0.10 |\n<!-- /table -->\n"
        "<!-- table: t-summary -->\ntime ratio: median 2, worst a\n<!-- /table -->\n"
    )
    fresh = f"{header}\n|---|---|---|\n| a | 3 | 0.30 |\n\ntime ratio: median 5, worst b\n"
    monkeypatch.setattr(check_docs, "_benchmark_output", lambda command: fresh)
    rows, summary = (check_docs.Table(n, "D.md", "python b.py") for n in ("t", "t-summary"))
    kept, found = check_docs.check_table(doc, rows)
    assert kept == doc and not found  # the doc's seconds kept
    written, found = check_docs.check_table(doc, summary)
    assert found and "worst b" in written and "0.10" in written
    forced, _ = check_docs.check_table(written, rows, force=True)
    assert "0.30" in forced and "0.10" not in forced and "worst b" in forced
