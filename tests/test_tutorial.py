"""examples/tutorial.ipynb: it runs from a clean kernel, and its stored outputs read as run."""

from __future__ import annotations

import html
import json
import subprocess
import sys
from pathlib import Path

from .conftest import scene_uuid_versions

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOK = ROOT / "examples" / "tutorial.ipynb"
SHOWS = ("print(", "show(", "display(")


def test_the_tutorial_runs_from_a_clean_kernel() -> None:
    """Every cell runs without an error (``run_tutorial.py --check`` exits 1 on one)."""
    done = subprocess.run(
        [sys.executable, "examples/run_tutorial.py", "--check"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]


def test_the_stored_outputs_are_of_one_clean_run() -> None:
    """Every code cell that prints or shows (at its top level) has its output, numbered
    in order from 1 (one run from a fresh kernel, as ``run_tutorial.py`` stores it), with
    no error and no path of the machine that ran it."""
    nb = json.loads(NOTEBOOK.read_text(encoding="utf-8"))
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    assert [c["execution_count"] for c in code] == list(range(1, len(code) + 1))
    shows = [c for c in code if any(line.startswith(SHOWS) for line in c["source"])]
    assert all(c["outputs"] for c in shows)
    outputs = [o for c in code for o in c["outputs"]]
    assert not [o for o in outputs if o["output_type"] == "error"]
    text = json.dumps(outputs)
    for private in (str(ROOT), str(Path.home()), "/tmp/"):
        assert private not in text
    figures = sum("image/png" in o.get("data", {}) for o in outputs)
    assert figures >= 7  # Fig. 5, 6, 8, 9, 10, the walk and the passive cycle
    pages = ["".join(o.get("data", {}).get("text/html", "")) for o in outputs]
    assert any("<iframe srcdoc=" in page for page in pages)
    # The scene's commands name no machine: meshcat's uuid1 names hold its network address.
    assert scene_uuid_versions(html.unescape("".join(pages))) == {5}
