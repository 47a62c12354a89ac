"""gait.json: written atomically, read back, refused when it is not one."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pinbiped import Gait, InputError
from pinbiped.gait import SolverInfo, write_json


def _gait() -> Gait:
    info = SolverInfo("m", True, 1, "ok", 3, 0.1, 0.0, 1e-9)
    knots = {k: np.zeros((2, 4)) for k in ("theta", "dtheta", "ddtheta", "dddtheta")}
    knots["t"] = np.array([0.0, 0.6])
    return Gait(
        model={"name": "x", "urdf": "x.urdf", "links": []},
        problem={
            "period": 0.6,
            "step_length": 0.35,
            "slope": 0.0,
            "lock_knee": "none",
            "weights": [1, 1, 1, 1],
            "segments": 1,
        },
        solver=info,
        J=1.5,
        knots=knots,
        samples={"t": np.linspace(0, 0.6, 3)},
        impact={"impulse": [0.0, 1.0]},
    )


def test_round_trip(tmp_path: Path) -> None:
    path = _gait().write(tmp_path / "gait.json")
    back = Gait.read(path)
    assert back.J == 1.5 and back.solver.iterations == 3
    np.testing.assert_array_equal(back.knots["t"], [0.0, 0.6])
    assert json.loads(path.read_text())["format"] == "pinbiped.gait/1"


def test_no_half_written_file(tmp_path: Path) -> None:
    path = tmp_path / "gait.json"
    with pytest.raises(ValueError):
        write_json(path, {"J": float("nan")})  # not valid JSON: nothing may be left
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "text", ["{", "[]", '{"format": "other"}', '{"format": "pinbiped.gait/1"}']
)
def test_refuses_what_is_not_a_gait(tmp_path: Path, text: str) -> None:
    path = tmp_path / "g.json"
    path.write_text(text)
    with pytest.raises(InputError):
        Gait.read(path)
