"""Does the default solve reach the lowest objective a multi-start finds? Multi-modal cases.

    python benchmarks/bench_starts.py [--restarts K] [--workers N] [--only SUBSTRING]

For each case (the lumped human at several periods and step lengths, a 5 kg hip mass, the
lumped Bolt, the uniform rods and Table 1 at long periods; and cases of
benchmarks/bench_options.py where ``--restarts 4`` once found a lower optimum than the
default: a free stance ankle torque, weights 0 1 1 1, and the mechanical work; the
human's weights 1 1 1 0, where a crouch without the ground rows found a lower one; and
those where benchmarks/bench_restarts.py found a lower one, by random restarts or by the
inequality rows scaled), in a
fresh worker process: the
default solve (the CLI's: default start, default iteration limit), the solve from the
initial guess alone
(``solve_problem(problem, problem.initial_guess())``), ``solve_best`` with K more starts
(the CLI's ``--restarts K``: the default with the inequality rows scaled by each of
``PATH_SCALES``, then seeded random ones), and, with both knees free, the guess crouched
to each of ``CROUCHES`` of its hip height (``problem.initial_guess(height)``; other
heights than the default solve's own crouched starts, 0.9 and 0.7, which it tries where a
joint torque is free, with the ground rows and at most ``CROUCH_BUDGET`` iterations; these
are solved as any start is): the lowest objective of them all is the lowest known.
Prints one row per case (the minimised objective, J for the torque, and iterations of each)
and how many cases each reaches the lowest known on (within 1e-7 relative); exits 1 if the
default misses one.
"""

from __future__ import annotations

import pinbiped  # noqa: F401  (before NumPy: one BLAS thread, as the CLI and the tests run)

# isort: split
import argparse
import multiprocessing
import sys
from typing import Any

import numpy as np
from bench_options import _biped  # this script's folder is on sys.path
from bench_solve import cpu

CASES: dict[str, tuple[str, dict[str, Any]]] = {
    **{
        f"human_lump T {t:g}": ("human_lump", {"period": t, "step_length": 0.6})
        for t in (0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.8)
    },
    "human_lump step 0.5": ("human_lump", {"period": 0.6, "step_length": 0.5}),
    "human_lump step 0.7": ("human_lump", {"period": 0.6, "step_length": 0.7}),
    **{f"hip5 T {t:g}": ("hip5", {"period": t, "step_length": 0.35}) for t in (0.8, 1.0, 1.3)},
    **{
        f"bolt_lump T {t:g}": ("bolt_lump", {"period": t, "step_length": 0.156}) for t in (0.4, 1.0)
    },
    **{f"rod T {t:g}": ("rod", {"period": t, "step_length": 0.35}) for t in (1.0, 1.15, 1.3)},
    "table1 T 1.3": ("table1", {"period": 1.3, "step_length": 0.35}),
    "bolt_lump T 0.8": ("bolt_lump", {"period": 0.8, "step_length": 0.156}),
    **{
        f"{model} weights 0 1 1 1": (model, {**fields, "weights": (0.0, 1.0, 1.0, 1.0)})
        for model, fields in (
            ("rod", {"period": 0.6, "step_length": 0.35}),
            ("hip5", {"period": 0.6, "step_length": 0.35}),
            ("human_lump", {"period": 0.6, "step_length": 0.6}),
            ("bolt_lump", {"period": 0.4, "step_length": 0.156}),
        )
    },
    "human weights 1 1 1 0": (
        "human",
        {"period": 0.6, "step_length": 0.6, "weights": (1, 1, 1, 0)},
    ),
    "table1 work": ("table1", {"period": 0.6, "step_length": 0.35, "objective": "work"}),
    "human_lump work": ("human_lump", {"period": 0.6, "step_length": 0.6, "objective": "work"}),
    # Where benchmarks/bench_restarts.py found a restart lower than the default (the lumped
    # human's 4 subsections before they started from 2): those cases of bench_options.py.
    "human_lump segments 4": ("human_lump", {"period": 0.6, "step_length": 0.6, "segments": 4}),
    "bolt_lump T 1.3": ("bolt_lump", {"period": 1.3, "step_length": 0.156}),
    "rod cot": ("rod", {"period": 0.6, "step_length": 0.35, "objective": "cot"}),
    **{
        f"{model} {objective}": (
            model,
            {"period": 0.4, "step_length": 0.156, "objective": objective},
        )
        for model in ("bolt", "bolt_lump")
        for objective in ("work", "cot")
    },
    # Where the default with the inequality rows scaled by 3 or 10 went lower than the
    # default (bench_restarts.py --row-scales 3,10; those above, and these of bench_options.py).
    "hip5 step 0.7L": ("hip5", {"period": 0.6, "step_length": 0.7 * 0.9}),
    "human T 0.4": ("human", {"period": 0.4, "step_length": 0.6}),
    **{
        f"human {objective}": ("human", {"period": 0.6, "step_length": 0.6, "objective": objective})
        for objective in ("work", "cot")
    },
    "human_lump step 0.5L": ("human_lump", {"period": 0.6, "step_length": 0.5 * 0.9555}),
    "bolt slope 10": ("bolt", {"period": 0.4, "step_length": 0.156, "slope": np.radians(10.0)}),
}
SAME = 1e-7  # relative: the same optimum
CROUCHES = (0.95, 0.85, 0.8)  # hip heights of the crouched starts, of the straight-legged


def run(job: tuple[str, int]) -> dict[str, Any]:
    """The three solves of one case."""
    import tempfile
    from pathlib import Path

    from pinbiped import GaitOptions, GaitProblem
    from pinbiped.solver import solve_best, solve_problem

    name, restarts = job
    model, fields = CASES[name]
    biped = _biped(model)
    problem = GaitProblem(biped, GaitOptions(**fields))
    default = solve_problem(problem)
    guess = solve_problem(problem, problem.initial_guess())
    with tempfile.TemporaryDirectory() as tmp:  # solve_best takes the model's URDF path
        urdf = Path(tmp) / f"{model}.urdf"
        urdf.write_text(biped.urdf_xml)
        best, _ = solve_best(problem, str(urdf), restarts)
    crouched = [
        solve_problem(problem, problem.initial_guess(h))
        for h in (CROUCHES if problem.options.lock_knee == "none" else ())
    ]
    solved = [s for s in (default, guess, best, *crouched) if s.info.success]
    lowest = min(s.objective for s in solved) if solved else float("nan")
    converged = [s for s in crouched if s.info.success]
    low = min(converged, key=lambda s: s.objective) if converged else None
    return {
        "case": name,
        "lowest": lowest,
        **{
            key: (s.objective, s.info.iterations, s.info.success)
            for key, s in (("default", default), ("guess", guess), ("restarts", best))
        },
        "crouched": None if low is None else low.objective,
    }


def _reaches(entry: tuple[float, int, bool], lowest: float) -> bool:
    return entry[2] and entry[0] <= lowest * (1 + SAME)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--restarts", type=int, default=4, help="more starts of solve_best (4)")
    p.add_argument("--workers", type=int, default=2, help="processes solving the cases (2)")
    p.add_argument("--only", default="", help="cases whose name contains this")
    args = p.parse_args(argv)
    todo = [(name, args.restarts) for name in CASES if args.only in name]
    print(f"# {cpu()}, {multiprocessing.cpu_count()} cores, {len(todo)} cases")
    heights = "/".join(f"{h:g}" for h in CROUCHES)
    print(
        f"| case | lowest | default (its) | guess (its) | --restarts {args.restarts} | "
        f"crouched {heights} (lowest) |"
    )
    print("|---|---|---|---|---|---|")
    rows = []
    with multiprocessing.get_context("spawn").Pool(args.workers, maxtasksperchild=1) as pool:
        for row in pool.imap(run, todo):
            rows.append(row)
            cells = []
            for key in ("default", "guess"):
                j, its, ok = row[key]
                mark = "" if _reaches(row[key], row["lowest"]) else " (higher)"
                cells.append(f"{j:.10g} ({its}){mark}" if ok else f"not converged ({its})")
            crouched = "-" if row["crouched"] is None else f"{row['crouched']:.10g}"
            print(
                f"| {row['case']} | {row['lowest']:.10g} | {cells[0]} | {cells[1]} | "
                f"{row['restarts'][0]:.10g} | {crouched} |",
                flush=True,
            )
    counts = {
        k: sum(_reaches(r[k], r["lowest"]) for r in rows) for k in ("default", "guess", "restarts")
    }
    its = {k: sum(r[k][1] for r in rows) for k in ("default", "guess")}
    print(
        f"\nlowest objective reached: default {counts['default']} of {len(rows)} ({its['default']} "
        f"iterations in all), initial guess alone {counts['guess']} ({its['guess']}), "
        f"--restarts {args.restarts} {counts['restarts']}"
    )
    return 0 if counts["default"] == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
