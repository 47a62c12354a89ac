"""Shared fixtures: the shipped Table 1 biped and its uniform-rod variant."""

from __future__ import annotations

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
