"""Shared fixtures: the shipped Table 1 biped and its uniform-rod variant; running a command."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from pinbiped import Biped, shipped_urdf

# The paper's Table 1, typed in from the paper (the test's own source of truth).
TABLE1 = {
    "length": (0.45, 0.45, 0.45, 0.45),
    "mass": (0.4, 0.8, 0.8, 0.4),
    "com_from_upper_joint": (0.2, 0.15, 0.15, 0.2),
    "inertia": (0.067, 0.135, 0.135, 0.067),
}


@pytest.fixture(scope="session")
def biped() -> Biped:
    return Biped.from_urdf(shipped_urdf("biped4"))


@pytest.fixture(scope="session")
def rod_biped() -> Biped:
    return Biped.from_urdf(shipped_urdf("biped4_rod"))


def run_command(module: str, *args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """``python -m pinbiped.MODULE ARGS`` in ``cwd``, its output captured (2 min at most)."""
    return subprocess.run(
        [sys.executable, "-m", f"pinbiped.{module}", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=120,
    )
