"""The Python API's conveniences: what a script gets from ``pinbiped.solve``."""

from __future__ import annotations

import pytest

from pinbiped import GaitOptions, InputError, shipped_urdf, solve


def test_solve_takes_options_and_keywords_together() -> None:
    """Keywords replace those fields of ``options``; an unknown keyword is one InputError."""
    base = GaitOptions(period=0.6, lock_knee="stance")
    sol = solve(None, base, period=0.7)
    assert (sol.problem.options.period, sol.problem.options.lock_knee) == (0.7, "stance")
    with pytest.raises(InputError, match="no option perod"):
        solve(period=0.6, perod=0.7)


def test_a_solution_records_where_its_biped_came_from() -> None:
    urdf = shipped_urdf("biped4_rod")
    gait = solve(urdf, period=0.6).gait(verify=False)
    assert gait.model["urdf"] == str(urdf)
