"""The shipped URDFs are a fresh generation from the parameter tables."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yourdfpy

from pinbiped.urdf import TABLE1, TABLE1_ROD, biped_urdf, main

URDF_DIR = Path(__file__).resolve().parent.parent / "urdf"


def test_shipped_files_equal_fresh_generation(tmp_path: Path) -> None:
    assert main([str(tmp_path)]) == 0
    for name in ("biped4", "biped4_rod"):
        assert (URDF_DIR / f"{name}.urdf").read_text() == (tmp_path / f"{name}.urdf").read_text()


def test_rod_variant_has_uniform_rod_inertia() -> None:
    for seg in (TABLE1_ROD.thigh, TABLE1_ROD.shank):
        assert np.isclose(seg.inertia, seg.mass * seg.length**2 / 12)
    assert np.isclose(TABLE1_ROD.thigh.inertia, 0.0135)
    assert np.isclose(TABLE1_ROD.shank.inertia, 0.00675)
    # The verbatim table is exactly 10x the rod value (the likely slip).
    assert np.isclose(TABLE1.thigh.inertia, 10 * TABLE1_ROD.thigh.inertia)


def test_yourdfpy_reads_it_with_visuals(tmp_path: Path) -> None:
    path = tmp_path / "b.urdf"
    path.write_text(biped_urdf(TABLE1))
    robot = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False)
    assert robot.validate()
    names = [j.name for j in robot.robot.joints]
    assert names == ["stance_ankle", "stance_knee", "hip", "swing_knee", "swing_toe_joint"]
    shapes = {
        ("cylinder" if v.geometry.cylinder is not None else "sphere")
        for link in robot.robot.links
        for v in link.visuals
    }
    assert shapes == {"cylinder", "sphere"}
