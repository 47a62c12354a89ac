"""Everything around the solve: the CLI's wall time, the forward-dynamics check, a sweep's writing.

    python benchmarks/bench_overhead.py [--runs N] [--only cli|confirm|sweep]

* ``cli``: ``python -m pinbiped.optimize --quiet`` N times (wall time, min /
  median / max; the machine may be shared), and which heavy optional
  packages (yourdfpy, trimesh, networkx, matplotlib, meshcat) it imported
  (``-X importtime``): none should be.
* ``confirm``: :func:`pinbiped.simulate.confirm_plan` per model (Table 1 knees
  free and stance knee locked, uniform rods, the human at T = 0.55 s and step
  0.6 m, Bolt): the range of N runs, with the values it reports.
* ``sweep``: the sweep of ``--period 0.5:0.8:0.1 --workers 2``: the solves
  (``run_sweep``) against what ``write_sweep`` adds per point (the gait file
  with its verification) and once (the J-vs-T figure, matplotlib's import
  included).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING

from bench_solve import cpu  # this script's folder is on sys.path

if TYPE_CHECKING:
    from pinbiped import GaitProblem

HEAVY = ("yourdfpy", "trimesh", "networkx", "matplotlib", "meshcat")


def _median_range(values: list[float]) -> str:
    return f"{statistics.median(values):.2f} s (min {min(values):.2f}, max {max(values):.2f})"


def bench_cli(runs: int) -> None:
    """Wall time of the default command, and the heavy packages it imports."""
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "pinbiped.optimize", "--out", out, "--quiet"]
        walls = []
        for _ in range(runs):
            start = time.perf_counter()
            subprocess.run(cmd, check=True)
            walls.append(time.perf_counter() - start)
        trace = subprocess.run(
            [sys.executable, "-X", "importtime", *cmd[1:]],
            check=True,
            capture_output=True,
            text=True,
        ).stderr
    imported = {line.split("|")[-1].strip().split(".")[0] for line in trace.splitlines()}
    heavy = sorted(imported & set(HEAVY)) or ["none"]
    print(f"time of python -m pinbiped.optimize, wall: {_median_range(walls)} over {runs} runs")
    print(f"heavy optional packages it imports: {', '.join(heavy)}")


def _confirm_cases() -> list[tuple[str, GaitProblem]]:
    from pinbiped import Biped, GaitOptions, GaitProblem, shipped_urdf
    from pinbiped.robots import robot_table
    from pinbiped.urdf import biped_urdf

    table1 = Biped.from_urdf(shipped_urdf())
    return [
        ("Table 1", GaitProblem(table1, GaitOptions())),
        ("Table 1, stance knee locked", GaitProblem(table1, GaitOptions(lock_knee="stance"))),
        ("uniform rods", GaitProblem(Biped.from_urdf(shipped_urdf("biped4_rod")), GaitOptions())),
        (
            "human, T 0.55 s, step 0.6 m",
            GaitProblem(
                Biped(biped_urdf(robot_table("human", "drop")), "human"),
                GaitOptions(period=0.55, step_length=0.6),
            ),
        ),
        (
            "bolt",
            GaitProblem(Biped(biped_urdf(robot_table("bolt", "drop")), "bolt"), GaitOptions()),
        ),
    ]


def bench_confirm(runs: int) -> None:
    """confirm_plan per model (each solved first): its time's range over ``runs``."""
    from pinbiped import solve_problem
    from pinbiped.simulate import confirm_plan

    print("| model | confirm_plan [s] | max angle error [rad] | touchdown error [s] |")
    print("|---|---|---|---|")
    for label, problem in _confirm_cases():
        sol = solve_problem(problem)
        secs, v = [], {}
        for _ in range(runs):
            start = time.perf_counter()
            v = confirm_plan(sol.problem, sol.x)
            secs.append(time.perf_counter() - start)
        td = v["touchdown_time_error"]
        print(
            f"| {label} | {min(secs):.3f}-{max(secs):.3f} | {v['forward_max_angle_error']:.6e} | "
            f"{'none' if td is None else f'{td:.6e}'} |",
            flush=True,
        )


def bench_sweep() -> None:
    """The sweep's solves against the writing that follows them, per point and once."""
    from pinbiped import Biped, Gait, GaitOptions, GaitProblem, shipped_urdf
    from pinbiped.plots import j_vs_t_figure
    from pinbiped.simulate import confirm_plan
    from pinbiped.sweep import run_sweep

    urdf = str(shipped_urdf())
    start = time.perf_counter()
    points = run_sweep(urdf, GaitOptions(), [0.5, 0.6, 0.7, 0.8], ["none"], workers=2, quiet=True)
    solves = time.perf_counter() - start
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        start = time.perf_counter()
        biped = Biped.from_urdf(urdf)
        for pt in points:  # as write_sweep does, point by point
            problem = GaitProblem(biped, pt.options)
            x = problem.x_from_knots(pt.knots)
            gait = Gait.from_solution(problem, x, pt.info, urdf)
            gait.verification = confirm_plan(problem, x)
            gait.write(out / pt.name / "gait.json")
        per_point = (time.perf_counter() - start) / len(points)
        start = time.perf_counter()
        runs = [
            {"period": p.options.period, "lock_knee": p.options.lock_knee, "J": p.J}
            | {"success": p.success}
            for p in points
        ]
        j_vs_t_figure(runs, out / "J_vs_T.png")
        figure = time.perf_counter() - start
    n = len(points)
    print(
        f"time of a sweep of {n} points on 2 workers: solves {solves:.2f} s "
        f"({solves / n:.2f} s per point); per point, the gait file with its verification "
        f"{per_point:.3f} s; once, the J-vs-T figure {figure:.2f} s (matplotlib's import "
        "included)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="timed runs of each part (5)")
    parser.add_argument(
        "--only",
        choices=("cli", "confirm", "sweep"),
        help="one part: the whole CLI run, the forward-dynamics check, or a sweep's writing",
    )
    args = parser.parse_args()
    print(f"# {cpu()}, {len(os.sched_getaffinity(0))} cores, python {platform.python_version()}")
    if args.only in (None, "cli"):
        bench_cli(args.runs)
    if args.only in (None, "confirm"):
        bench_confirm(args.runs)
    if args.only in (None, "sweep"):
        bench_sweep()


if __name__ == "__main__":
    main()
