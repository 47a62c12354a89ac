"""Shared fixtures: the shipped Table 1 biped and its uniform-rod variant; running a command;
the names in a meshcat page."""

from __future__ import annotations

import base64
import re
import subprocess
import sys
import uuid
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


def scene_uuid_versions(page: str) -> set[int]:
    """The UUID versions naming a static meshcat page's geometries (its scene commands are
    base64 msgpack): 1 is meshcat's uuid1, which holds the machine's network address."""
    blobs = re.findall(r"base64,([A-Za-z0-9+/=]+)", page)
    decoded = b"".join(base64.b64decode(b) for b in blobs).decode("latin-1")
    names = re.findall(r"[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}", decoded)
    return {uuid.UUID(n).version for n in names}
