"""Constraints over the whole swing, not only at the check times: a semi-infinite exchange.

The benchmark asks for the swing toe's height h(t) >= 0 at t_k = k T / 24
only, and an optimum may dip between them (tens of µm on the rod model, mm on
Bolt); a torque or friction limit imposed at the check times may likewise be
exceeded between them. So the solve is repeated with the interior minima of
each row that are below zero added as check times (``GaitOptions.extra_times``),
each solve starting from the last optimum, until no minimum on a grid of
``GRID`` points per check interval, refined by Brent's method, is below
``DEPTH_TOL`` m (the toe) or ``ROW_TOL`` (the physical rows, scaled to ~1).
The toe's minima count with ``--clearance continuous``, the physical rows'
whenever there are any.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import minimize_scalar

if TYPE_CHECKING:
    from .problem import GaitProblem

__all__ = ["DEPTH_TOL", "MAX_ROUNDS", "ROW_TOL", "lowest", "needed", "toe_heights", "with_minima"]

#: An interior minimum of the toe height lower than -this is added as a check time [m].
DEPTH_TOL = 1e-9
#: The same for a physical row, in its scale (a fraction of a limit, of m g, rad).
ROW_TOL = 1e-5
#: solves with added times before the solve is reported as not converged
MAX_ROUNDS = 20
GRID = 40  # points per check interval of the search for minima
# Grid minima below these are refined: on the benchmark's grid (T / 960) a toe with 100 m/s²
# of vertical acceleration dips 5e-6 m between grid points, a row with a curvature of
# 1e3 / s² 5e-5.
NEAR_TOE = 1e-4  # m
NEAR_ROW = 1e-3


def toe_heights(problem: GaitProblem, x: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The swing toe's height above the ground at times t [s] ([m])."""
    g, o = problem._theta_map(np.atleast_1d(np.asarray(t, dtype=float)))
    r = problem.biped.link_vectors_at(g @ x + o)
    return np.asarray(r.sum(axis=1) @ problem.normal)


def _rows(problem: GaitProblem, x: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The physical state rows (n_t, r) at times t [s]."""
    maps = [problem._joint_map(t, d) for d in range(3)]
    q, v, a = (g @ x + o for g, o in maps)
    values, _ = problem.physical.state_rows(q, v, a, derivatives=False)
    return values


def _minima(
    fun: Callable[[np.ndarray], np.ndarray], period: float, n: int, near: float
) -> tuple[np.ndarray, np.ndarray]:
    """Interior local minima in (0, T) of each column of fun(t) (n_t, r): times [s], values.

    Only the grid's minima below ``near`` are refined (and returned): between grid points
    a smooth row dips far less than that.
    """
    t = np.linspace(0.0, period, n)
    f = fun(t)
    f = f[:, None] if f.ndim == 1 else f
    times, values = [], []
    for col in range(f.shape[1]):
        c = f[:, col]
        low = (c[1:-1] <= c[:-2]) & (c[1:-1] <= c[2:]) & (c[1:-1] < near)
        for i in np.flatnonzero(low) + 1:
            res = minimize_scalar(
                lambda s, col=col: float(np.atleast_2d(fun(np.array([s])).T).T[0, col]),
                bounds=(t[i - 1], t[i + 1]),
                method="bounded",
                options={"xatol": 1e-12 * period},
            )
            times.append(float(res.x))
            values.append(float(res.fun))
    return np.array(times), np.array(values)


def lowest(problem: GaitProblem, x: np.ndarray) -> dict[str, float]:
    """The lowest value inside (0, T) of the toe height [m] and of the physical rows [-]:
    their refined minima, or the grid's lowest where no minimum is near zero."""
    n, period = GRID * problem.options.checks + 1, problem.options.period
    inner = np.linspace(0.0, period, n)[1:-1]
    _, toe = _minima(lambda t: toe_heights(problem, x, t), period, n, NEAR_TOE)
    out = {"toe": float(min(toe.min(initial=np.inf), toe_heights(problem, x, inner).min()))}
    if problem.physical.n_state:
        _, rows = _minima(lambda t: _rows(problem, x, t), period, n, NEAR_ROW)
        out["physical"] = float(min(rows.min(initial=np.inf), _rows(problem, x, inner).min()))
    return out


def needed(problem: GaitProblem) -> bool:
    """Whether the problem has constraints to hold between its check times."""
    return problem.options.continuous_clearance or bool(problem.physical.n_state)


def with_minima(problem: GaitProblem, x: np.ndarray) -> tuple[GaitProblem, int]:
    """The problem with x's interior minima below the tolerances added as check times
    (the toe's with continuous clearance, the physical rows' if any), and how many were
    added (0: x meets its constraints over the whole swing)."""
    opt = problem.options
    n, period = GRID * opt.checks + 1, opt.period
    low: list[float] = []
    if opt.continuous_clearance:
        times, heights = _minima(lambda t: toe_heights(problem, x, t), period, n, NEAR_TOE)
        low += list(times[heights < -DEPTH_TOL])
    if problem.physical.n_state:
        times, rows = _minima(lambda t: _rows(problem, x, t), period, n, NEAR_ROW)
        low += list(times[rows < -ROW_TOL])
    fresh = {s for s in (t / period for t in low) if 0.0 < s < 1.0} - set(opt.extra_times)
    if not fresh:
        return problem, 0
    added = tuple(sorted({*opt.extra_times, *fresh}))
    return type(problem)(problem.biped, replace(opt, extra_times=added)), len(fresh)
