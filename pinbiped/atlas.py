"""The gait atlas: the optimal gait over a grid of periods and step lengths.

``python -m pinbiped.atlas --period A:B:S --step-length A:B:S [optimize's model and
problem options] --out DIR`` solves every cell (T, step) from the default start (and
``--restarts`` seeded perturbations), then re-solves each from the optima of its
four grid neighbours (after the first round, only the cells next to one that
improved: the others would start from the same optima again), rescaled in time
(rates by T_old / T_new, as the period sweep does) and in space (the legs' swing
about the vertical by the ratio of the touchdown half-angles), keeping a lower
objective, until no cell improves. Each finished cell is written at once to
``DIR/cells/<cell>.json`` (atomically), so an interrupted atlas resumes from its
finished cells; a cell that fails does not stop the atlas.

Outputs: ``DIR/atlas.json`` (format ``pinbiped.atlas/1``, see :func:`write_atlas`), a
gait file per cell in ``DIR/runs/<cell>/gait.json``, and the figures
``DIR/atlas_maps.png`` and ``DIR/atlas_power_law.png`` (:mod:`pinbiped.plots`).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats
from scipy.interpolate import RegularGridInterpolator

from .adjustments import Tolerances
from .cli import check_output_dir, command, report, tolerances
from .errors import ExecutorError, InputError, PinbipedError, SolverError
from .files import load_json, read_input, write_json, write_text
from .gait import Gait, SolverInfo, _problem_dict
from .model import Biped
from .problem import GaitOptions, GaitProblem
from .solver import METHOD, above_ground, improves
from .sweep import (
    SweepPoint,
    _first_starts,
    _LostError,
    _map,
    _Progress,
    _rescaled,
    executor_for,
    parse_periods,
    solve_point,
)

__all__ = [
    "CELL_FORMAT",
    "FORMAT",
    "cell_name",
    "curvature_fit",
    "optimal_steps",
    "power_law_fit",
    "run_atlas",
    "write_atlas",
]

#: The ``format`` of ``atlas.json``.
FORMAT = "pinbiped.atlas/1"
#: The ``format`` of a cell's file in an atlas' ``cells/`` folder.
CELL_FORMAT = "pinbiped.atlas-cell/1"
MAX_CELLS = 10_000
MAX_ROUNDS = 10  # rounds of re-solves from the neighbours
SETTLED = ".rounds-settled"  # in cells/: the last round improved no cell
_REFERENCE = np.array([0.0, 0.0, np.pi, np.pi])  # the links' vertical: stance up, swing down

Key = tuple[float, float]  # (period [s], step length [m])


def cell_name(period: float, step: float) -> str:
    """``T0.6000_s0.3500``: a cell's file and folder name."""
    return f"T{period:.4f}_s{step:.4f}"


def _space_rescaled(knots: np.ndarray, old_step: float, new_step: float, leg: float) -> np.ndarray:
    """The same gait for another step length: each link's angle from its vertical (and its
    derivatives) scaled by the ratio of the touchdown half-angles asin(step / 2 leg)."""
    ratio = np.arcsin(min(new_step / (2 * leg), 0.999)) / np.arcsin(
        min(old_step / (2 * leg), 0.999)
    )
    out = knots.copy()
    out[:, 0] = _REFERENCE + ratio * (knots[:, 0] - _REFERENCE)
    out[:, 1:] = ratio * knots[:, 1:]
    return out


def _key(options: GaitOptions) -> dict[str, Any]:
    """What makes two cells part of the same atlas: every problem option but the grid's."""
    d = _problem_dict(options)
    for k in ("period", "step_length", "extra_check_times", "ground_rows"):
        d.pop(k)
    return d


def _write_cell(folder: Path, point: SweepPoint) -> None:
    opt = point.options
    write_json(
        folder / f"{cell_name(opt.period, opt.step_length)}.json",
        {
            "format": CELL_FORMAT,
            "atlas": _key(opt),
            "period": opt.period,
            "step_length": opt.step_length,
            "extra_check_times": list(opt.extra_times),
            "ground_rows": opt.ground_rows,
            "J": _number(point.J),
            "objective": _number(point.objective),
            "start": point.start,
            "solver": {k: _number(v) for k, v in asdict(point.info).items()},
            "knots": point.knots.tolist(),
        },
    )


def _number(value: Any) -> Any:
    """A non-finite float as None (JSON has neither NaN nor inf); anything else as it is."""
    return None if isinstance(value, float) and not np.isfinite(value) else value


def _read_cell(path: Path, base: GaitOptions, segments: int) -> SweepPoint:
    """A finished cell of this atlas (InputError if it is of another one or malformed)."""
    doc = load_json(read_input(path, "atlas cell"), str(path))
    try:
        if doc["format"] != CELL_FORMAT:
            raise ValueError
        if doc["atlas"] != _key(base):
            raise InputError(
                f"{path}: a cell of another atlas (other model or problem options); give "
                "another --out, or remove DIR/cells"
            )
        options = replace(
            base,
            period=float(doc["period"]),
            step_length=float(doc["step_length"]),
            extra_times=tuple(float(v) for v in doc["extra_check_times"]),
            ground_rows=bool(doc.get("ground_rows", False)),
        )
        knots = np.array(doc["knots"], dtype=float)
        if knots.shape != (segments + 1, 4, 4) or not np.all(np.isfinite(knots)):
            raise ValueError
        solver = dict(doc["solver"])
        if solver.get("constraint_violation") is None:
            solver["constraint_violation"] = float("inf")
        info = SolverInfo(**solver)
        j, objective = (np.nan if doc[k] is None else float(doc[k]) for k in ("J", "objective"))
        return SweepPoint(options, j, objective, info, knots, str(doc["start"]))
    except (KeyError, TypeError, ValueError):
        raise InputError(f"{path}: not an atlas cell this pinbiped can read") from None


def run_atlas(
    urdf: str,
    base: GaitOptions,
    periods: Sequence[float],
    steps: Sequence[float],
    out: Path,
    restarts: int = 0,
    workers: int = 1,
    dask_address: str | None = None,
    quiet: bool = False,
    maxiter: int = 3000,
    tolerances: Tolerances | None = None,
) -> dict[Key, SweepPoint | None]:
    """Solve the grid (see the module docstring); None for a cell out of the legs' reach.

    Raises:
        ExecutorError: the workers or the Dask scheduler were lost (the finished cells
            are in ``out/cells``; run again to resume).
    """
    biped = Biped.from_urdf(urdf, tolerances)
    leg = min(
        biped.links[0].length + biped.links[1].length, biped.links[2].length + biped.links[3].length
    )
    cells: dict[Key, SweepPoint | None] = {}
    grid: list[Key] = [(t, s) for s in steps for t in periods]
    for t, s in grid:
        try:
            GaitProblem(biped, replace(base, period=t, step_length=s)).initial_guess()
        except InputError:
            cells[(t, s)] = None  # out of reach
    folder = out / "cells"
    for t, s in grid:
        path = folder / f"{cell_name(t, s)}.json"
        if (t, s) not in cells and path.is_file():
            point = _read_cell(path, base, base.segments)
            problem = GaitProblem(biped, point.options)
            x = problem.x_from_knots(point.knots)
            # A cell of an older pinbiped whose gait went through the ground is solved again
            # (:func:`pinbiped.solver.solve_problem` now holds the knees and the hip above it).
            if point.options.ground_rows or above_ground(problem, x):
                cells[(t, s)] = point

    # Written when a round improves no cell, removed when a cell is written: a rerun of a
    # finished atlas then re-solves nothing (its first round would start every cell from
    # the same neighbours' optima again).
    settled = folder / SETTLED
    rounds_done = settled.is_file() and all(key in cells for key in grid)

    def keep(point: SweepPoint) -> None:
        settled.unlink(missing_ok=True)
        _write_cell(folder, point)

    with executor_for(workers, dask_address) as executor:
        progress = _Progress(quiet)
        try:
            todo = [key for key in grid if key not in cells]
            opts = {key: replace(base, period=key[0], step_length=key[1]) for key in grid}
            jobs = [
                (urdf, opts[key], _first_starts(biped, opts[key], restarts), maxiter, tolerances)
                for key in todo
            ]
            progress.phase("cells", len(jobs))

            def first(k: int, point: SweepPoint) -> None:
                cells[todo[k]] = point
                keep(point)

            _run(executor, jobs, progress, first)
            changed = set(grid)  # the cells whose optimum is new since the last round
            for round_ in range(0 if rounds_done else MAX_ROUNDS):
                jobs, index = [], []
                for key in grid:
                    if cells.get(key) is None or not _near(key, changed, periods, steps):
                        continue  # its neighbours' starts are those it was re-solved from before
                    starts = _neighbour_starts(cells, key, periods, steps, leg)
                    if starts:
                        jobs.append((urdf, opts[key], starts, maxiter, tolerances))
                        index.append(key)
                improved: list[Key] = []
                better = _Better(cells, index, improved, keep)
                progress.phase(f"re-solves, round {round_ + 1}", len(jobs))
                _run(executor, jobs, progress, better)
                if not improved:
                    write_text(settled, "no cell improved in the last round\n")
                    break
                changed = set(improved)
        finally:
            progress.close()
    return cells


class _Better:
    """A round's ``finished`` callback: keep a re-solved cell if it improves (and write it)."""

    def __init__(
        self,
        cells: dict[Key, SweepPoint | None],
        index: list[Key],
        improved: list[Key],
        keep: Any,
    ) -> None:
        self.cells, self.index, self.improved, self.keep = cells, index, improved, keep

    def __call__(self, k: int, new: SweepPoint) -> None:
        key = self.index[k]
        old = self.cells[key]
        if old is not None and _improves(new, old):
            self.cells[key] = new
            self.keep(new)
            self.improved.append(key)


def solve_cell(
    urdf: str,
    options: GaitOptions,
    starts: Sequence[tuple[str, np.ndarray | None]],
    maxiter: int = 3000,
    tolerances: Tolerances | None = None,
) -> SweepPoint:
    """:func:`pinbiped.sweep.solve_point`, or a not-converged cell (J NaN, the default start's
    knots) if a solver failed where it must not (proxsuite's impact QP at a wild iterate):
    one cell does not stop the atlas."""
    try:
        return solve_point(urdf, options, starts, maxiter, tolerances)
    except SolverError as exc:
        problem = GaitProblem(Biped.from_urdf(urdf, tolerances), options)
        info = SolverInfo(
            METHOD,
            False,
            -1,
            f"failed: {exc}",
            0,
            0.0,
            float("inf"),
        )
        knots = problem.knots(problem.initial_guess())
        return SweepPoint(options, float("nan"), float("nan"), info, knots, "failed")


def _improves(new: SweepPoint, old: SweepPoint) -> bool:
    return improves(new.success, new.objective, old.success, old.objective)


def _run(executor: Any, jobs: list[tuple[Any, ...]], progress: _Progress, finished: Any) -> None:
    try:
        _map(executor, solve_cell, jobs, progress, finished)
    except _LostError as exc:
        raise ExecutorError(
            f"{exc.reason}; the finished cells are kept in DIR/cells: run the same command "
            "again to resume"
        ) from None


def _near(key: Key, changed: set[Key], periods: Sequence[float], steps: Sequence[float]) -> bool:
    """Whether one of the cell's four grid neighbours is in ``changed``."""
    i, j = list(periods).index(key[0]), list(steps).index(key[1])
    for di, dj in ((-1, 0), (1, 0), (0, -1), (0, 1)):
        inside = 0 <= i + di < len(periods) and 0 <= j + dj < len(steps)
        if inside and (periods[i + di], steps[j + dj]) in changed:
            return True
    return False


def _neighbour_starts(
    cells: dict[Key, SweepPoint | None],
    key: Key,
    periods: Sequence[float],
    steps: Sequence[float],
    leg: float,
) -> list[tuple[str, np.ndarray]]:
    """The converged optima of the cell's four grid neighbours, rescaled to the cell."""
    i, j = list(periods).index(key[0]), list(steps).index(key[1])
    out = []
    for di, dj in ((-1, 0), (1, 0), (0, -1), (0, 1)):
        if not (0 <= i + di < len(periods) and 0 <= j + dj < len(steps)):
            continue
        nb = cells.get((periods[i + di], steps[j + dj]))
        if nb is None or not nb.success:
            continue
        knots = _rescaled(nb.knots, nb.options.period, key[0])
        knots = _space_rescaled(knots, nb.options.step_length, key[1], leg)
        label = f"from T = {nb.options.period:g} s, step {nb.options.step_length:g} m"
        out.append((label, knots))
    return out


# -- analysis ---------------------------------------------------------------------------


def power_law_fit(x: np.ndarray, y: np.ndarray, level: float = 0.95) -> dict[str, float]:
    """y = a x^b by least squares in log-log: a, b, the confidence interval of b at
    ``level`` (Student's t with n - 2 degrees of freedom) and R²."""
    lx, ly = np.log(np.asarray(x, dtype=float)), np.log(np.asarray(y, dtype=float))
    if len(lx) < 3:
        raise InputError("a power-law fit needs at least 3 points")
    fit = stats.linregress(lx, ly)
    half = stats.t.ppf(0.5 + level / 2, len(lx) - 2) * fit.stderr
    return {
        "a": float(np.exp(fit.intercept)),
        "b": float(fit.slope),
        "b_low": float(fit.slope - half),
        "b_high": float(fit.slope + half),
        "r2": float(fit.rvalue**2),
        "points": len(lx),
    }


def curvature_fit(x: np.ndarray, y: np.ndarray, level: float = 0.95) -> dict[str, float]:
    """ln y = ln a + b ln x + c (ln x)² by least squares: is the power law curved?

    Returns a, b and c, c's confidence interval at ``level`` (Student's t with n - 3
    degrees of freedom), and the local exponent d ln y / d ln x = b + 2 c ln x at the
    smallest and the largest x (``b_local_low``, ``b_local_high``). c = 0 is a straight
    power law; c < 0, an exponent that falls with x.
    """
    lx, ly = np.log(np.asarray(x, dtype=float)), np.log(np.asarray(y, dtype=float))
    n = len(lx)
    if n < 4:
        raise InputError("a curved power-law fit needs at least 4 points")
    design = np.column_stack([np.ones(n), lx, lx**2])
    coef, *_ = np.linalg.lstsq(design, ly, rcond=None)
    residual = ly - design @ coef
    cov = (residual @ residual / (n - 3)) * np.linalg.inv(design.T @ design)
    half = stats.t.ppf(0.5 + level / 2, n - 3) * np.sqrt(cov[2, 2])
    ln_a, b, c = map(float, coef)
    return {
        "a": float(np.exp(ln_a)),
        "b": b,
        "c": c,
        "c_low": c - half,
        "c_high": c + half,
        "b_local_low": b + 2 * c * float(lx.min()),
        "b_local_high": b + 2 * c * float(lx.max()),
    }


def optimal_steps(
    periods: np.ndarray,
    steps: np.ndarray,
    cost: np.ndarray,
    samples: int = 400,
    edges: list[str] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The step length of least ``cost`` (n_T x n_step, NaN where none) at each speed.

    Along each iso-speed line step = v T through the grid, the cost is interpolated
    (bilinear) at ``samples`` points; a speed counts only where the minimum is at least
    one grid cell (in step length, and in period) inside the stretch of the line that
    the grid covers: a minimum at the grid's edge is the grid's, not the model's.
    ``edges``, if given, gets "short" or "long" for each speed whose least is at the
    short-step or the long-step end of its line instead.
    """
    interp = RegularGridInterpolator((periods, steps), cost, bounds_error=False)
    cell_t = (periods.max() - periods.min()) / max(len(periods) - 1, 1)
    cell_s = (steps.max() - steps.min()) / max(len(steps) - 1, 1)
    speeds = np.linspace(steps.min() / periods.max(), steps.max() / periods.min(), 40)
    found_v, found_s = [], []
    for v in speeds:
        s = np.linspace(steps.min(), steps.max(), samples)
        t = s / v
        inside = (t >= periods.min()) & (t <= periods.max())
        if inside.sum() < 5:
            continue
        c = interp(np.column_stack([t[inside], s[inside]]))
        if np.isnan(c).any():
            continue
        k = int(np.argmin(c))
        best, ends = s[inside][k], s[inside][[0, -1]]
        margin = max(cell_s, v * cell_t)  # one cell in step length, or in period along the line
        if ends[0] + margin <= best <= ends[1] - margin:
            found_v.append(v)
            found_s.append(best)
        elif edges is not None:
            edges.append("short" if best < ends[0] + margin else "long")
    return np.array(found_v), np.array(found_s)


def _families(cells: dict[Key, SweepPoint | None], keys: list[Key]) -> dict[Key, int]:
    """Cells linked by the neighbour whose optimum their own came from, numbered."""
    parent = {k: k for k in keys if cells.get(k) is not None}

    def root(k: Key) -> Key:
        while parent[k] != k:
            k = parent[k]
        return k

    for k in parent:
        start = cells[k].start  # type: ignore[union-attr]
        if start.startswith("from T = "):
            t = float(start.split("T = ")[1].split(" s")[0])
            s = float(start.split("step ")[1].split(" m")[0])
            near = min(parent, key=lambda q: abs(q[0] - t) + abs(q[1] - s))
            parent[root(k)] = root(near)
    roots = sorted({root(k) for k in parent}, key=keys.index)
    return {k: roots.index(root(k)) for k in parent}


def write_atlas(
    urdf: str,
    base: GaitOptions,
    periods: Sequence[float],
    steps: Sequence[float],
    cells: dict[Key, SweepPoint | None],
    out: Path,
    tolerances: Tolerances | None = None,
) -> Path:
    """``out/runs/<cell>/gait.json`` per solved cell (without the forward check: run
    ``pinbiped.simulate`` on one), ``out/atlas.json`` and the figures.

    atlas.json: the model's URDF, the problem options but the grid's, the grid
    (``periods`` [s], ``step_lengths`` [m]) and per cell: period [s], step_length [m],
    speed [m/s], J [N² m² s], J_per_distance [N² m s], mechanical_work [J],
    cost_of_transport [-], success, iterations, start (which start gave the optimum),
    family (cells linked by the neighbour their optimum came from), gait (the path of
    its gait file, relative to out), or ``reachable: false`` for a step the legs cannot
    reach; and the power-law fit of the optimal step length against speed.
    """
    from .plots import atlas_figures

    biped = Biped.from_urdf(urdf, tolerances)
    keys = [(t, s) for s in steps for t in periods]
    families = _families(cells, keys)
    rows = []
    for key in keys:
        pt = cells.get(key)
        row: dict[str, Any] = {"period": key[0], "step_length": key[1], "speed": key[1] / key[0]}
        if pt is None:
            rows.append(row | {"reachable": False})
            continue
        if pt.start == "failed":
            rows.append(row | {"reachable": True, "success": False, "message": pt.info.message})
            continue
        problem = GaitProblem(biped, pt.options)
        x = problem.x_from_knots(pt.knots)
        gait = Gait.from_solution(problem, x, pt.info, urdf)
        path = gait.write(out / "runs" / cell_name(*key) / "gait.json")
        rows.append(
            row
            | {
                "reachable": True,
                "J": pt.J,
                "J_per_distance": pt.J / key[1],
                "mechanical_work": problem.mechanical_work(x),
                "cost_of_transport": problem.cost_of_transport(x),
                "objective": pt.objective,
                "success": pt.success,
                "iterations": pt.info.iterations,
                "start": pt.start,
                "family": families[key],
                "gait": str(path.relative_to(out)),
            }
        )
    t_arr, s_arr = np.array(periods, dtype=float), np.array(steps, dtype=float)
    fits = {}
    for name in ("J_per_distance", "cost_of_transport"):
        cost = _grid(rows, name, t_arr, s_arr)
        v, s = np.zeros(0), np.zeros(0)
        if min(len(t_arr), len(s_arr)) > 1:
            v, s = optimal_steps(t_arr, s_arr, cost)
        fit: dict[str, Any] = {"speeds": list(map(float, v)), "steps": list(map(float, s))}
        if len(v) >= 3:
            fit |= power_law_fit(v, s)
        if len(v) >= 4:
            fit["curved"] = curvature_fit(v, s)
        fits[name] = fit
    doc = {
        "format": FORMAT,
        "urdf": urdf,
        "problem": _key(base),
        "periods": list(map(float, periods)),
        "step_lengths": list(map(float, steps)),
        "cells": rows,
        "optimal_step_length": fits,
    }
    path = write_json(out / "atlas.json", doc)
    if min(len(t_arr), len(s_arr)) > 1:
        atlas_figures(doc, out, biped.name)
    return path


def _grid(
    rows: list[dict[str, Any]], name: str, periods: np.ndarray, steps: np.ndarray
) -> np.ndarray:
    """A cell value on the (period, step) grid, NaN where the cell is unreachable or did
    not converge."""
    out = np.full((len(periods), len(steps)), np.nan)
    for r in rows:
        if r.get("success"):
            out[list(periods).index(r["period"]), list(steps).index(r["step_length"])] = r[name]
    return out


# -- command line ------------------------------------------------------------------------


def _steps(text: str) -> list[float]:
    """``--step-length``: as ``--period``'s grid, in metres."""
    try:
        return parse_periods(text)
    except InputError as exc:
        raise InputError(
            str(exc)
            .replace("--period", "--step-length")
            .replace("periods", "step lengths")
            .replace("seconds", "metres")
        ) from None


@command("pinbiped.atlas")
def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry: 0 every cell converged, 1 not, 2 bad input, 130 interrupted."""
    import os

    from .optimize import _parser, _robot_source, model_and_options
    from .sweep import parse_locks

    args = _parser(atlas=True).parse_args(argv)
    try:
        periods, steps = parse_periods(args.period), _steps(args.step_length)
        if len(periods) * len(steps) > MAX_CELLS:
            raise InputError(
                f"{len(periods) * len(steps)} cells, over the {MAX_CELLS} an atlas takes"
            )
        locks = parse_locks(args.lock_knee)
        if len(locks) != 1:
            raise InputError("--lock-knee: one knee lock per atlas")
        check_output_dir(args.out)
        restarts = 0 if args.restarts is None else args.restarts
        cores = os.cpu_count() or 1
        workers = cores if args.workers is None else args.workers
        if restarts < 0 or workers < 1 or args.max_iterations < 1:
            raise InputError("--restarts must be >= 0, --workers and --max-iterations >= 1")
        if workers > cores:
            raise InputError(f"--workers {workers}: more than this machine's {cores} cores")
        urdf, generated, _, base = model_and_options(args, periods[0], locks[0], steps[0])
    except PinbipedError as exc:
        return report("pinbiped.atlas", exc)
    try:
        with _robot_source(urdf, generated) as source:
            cells = run_atlas(
                source,
                base,
                periods,
                steps,
                args.out,
                restarts,
                workers,
                args.dask,
                args.quiet,
                args.max_iterations,
                tolerances(args),
            )
        path = write_atlas(urdf, base, periods, steps, cells, args.out, tolerances(args))
    except KeyboardInterrupt:
        print(
            "pinbiped.atlas: interrupted; the finished cells are kept in DIR/cells (run the "
            "same command again to resume)",
            file=sys.stderr,
        )
        return 130
    except PinbipedError as exc:
        return report("pinbiped.atlas", exc)
    solved = [pt for pt in cells.values() if pt is not None]
    failed = [pt for pt in solved if not pt.success]
    if not args.quiet:
        unreachable = len(cells) - len(solved)
        print(
            f"{len(solved)} cells solved ({len(failed)} not converged, {unreachable} out of "
            f"reach); wrote {path}, atlas_maps.png, atlas_power_law.png and {len(solved)} "
            "gait files"
        )
        doc = load_json(read_input(path, "atlas"), str(path))
        for name, fit in doc["optimal_step_length"].items():
            if "b" in fit:
                print(
                    f"optimal step length by {name}: step = {fit['a']:.4g} v^{fit['b']:.3f} "
                    f"(95 % interval of the exponent {fit['b_low']:.3f} to {fit['b_high']:.3f}, "
                    f"{fit['points']} speeds {min(fit['speeds']):.3g}-{max(fit['speeds']):.3g} m/s)"
                )
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
