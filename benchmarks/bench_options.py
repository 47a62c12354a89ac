"""The solver off the benchmark: iterations, J and status over the options the CLI offers.

    python benchmarks/bench_options.py [--workers N] [--only SUBSTRING] [--json FILE]

One default solve (the CLI's: default start, default iteration limit) per
case, each case in a fresh worker process. The cases vary one thing at a
time around each model (shipped Table 1 and uniform rods, a 5 kg hip mass,
example-robot-data's human and Bolt with the trunk dropped or lumped):
periods 0.4-1.3 s, step lengths 0.2-0.7 of the leg length, slopes ±10°,
1-4 segments, weights with zeros, every knee lock, a free period, the three
objectives. Prints one row per case, the iteration statistics (overall,
of the solves from one start, per model, per objective) and which cases were solved with the
ground rows (``GaitOptions.ground_rows``); exits 1 if a case does not converge. Two runs' ``--json``
(before and after a solver change) are compared case by case by compare_options.py.
"""

from __future__ import annotations

import pinbiped  # noqa: F401  (before NumPy: one BLAS thread, as the CLI and the tests run)

# isort: split
import argparse
import json
import multiprocessing
import sys
import time
from dataclasses import replace
from typing import Any

import numpy as np
from bench_solve import cpu  # this script's folder is on sys.path

MODELS = ("table1", "rod", "hip5", "human", "human_lump", "bolt", "bolt_lump")


def _biped(model: str) -> Any:
    from pinbiped import Biped, shipped_urdf
    from pinbiped.urdf import PRESETS, biped_urdf

    if model == "table1":
        return Biped.from_urdf(shipped_urdf())
    if model == "rod":
        return Biped.from_urdf(shipped_urdf("biped4_rod"))
    if model == "hip5":
        return Biped(biped_urdf(replace(PRESETS["table1"], name="hip5", hip_mass=5.0)), "hip5")
    from pinbiped.robots import robot_table

    name, _, trunk = model.partition("_")
    return Biped(biped_urdf(robot_table(name, "lump" if trunk else "drop")), model)


def cases() -> list[tuple[str, str, dict[str, Any]]]:
    """(name, model, GaitOptions fields) of every case."""
    out: list[tuple[str, str, dict[str, Any]]] = []
    for model in MODELS:
        leg = {"table1": 0.9, "rod": 0.9, "hip5": 0.9, "human": 0.9555, "bolt": 0.4}[
            model.split("_")[0]
        ]
        step = 0.6 if model.startswith("human") else round(0.35 * leg / 0.9, 3)
        base: dict[str, Any] = {"step_length": step, "period": 0.6}
        if model.startswith("bolt"):
            base["period"] = 0.4
        out.append((f"{model} default", model, base))
        for lock in ("stance", "both"):
            extra = {"clearance": False} if lock == "both" else {}
            out.append((f"{model} lock {lock}", model, {**base, "lock_knee": lock, **extra}))
        for period in (0.4, 0.8, 1.0, 1.3):
            if period != base["period"]:
                out.append((f"{model} T {period}", model, {**base, "period": period}))
        for frac in (0.2, 0.5, 0.7):
            out.append((f"{model} step {frac}L", model, {**base, "step_length": frac * leg}))
        for slope in (-10.0, 10.0):
            out.append((f"{model} slope {slope:g}", model, {**base, "slope": np.radians(slope)}))
        for m in (2, 4):
            out.append((f"{model} segments {m}", model, {**base, "segments": m}))
        for w in ((1.0, 1.0, 1.0, 0.0), (0.0, 1.0, 1.0, 1.0), (1.0, 2.0, 1.0, 0.5)):
            out.append((f"{model} weights {w}", model, {**base, "weights": w}))
        t0 = base["period"]
        out.append((f"{model} free", model, {**base, "period_bounds": (0.5 * t0, 2.0 * t0)}))
        for objective in ("work", "cot"):
            out.append((f"{model} {objective}", model, {**base, "objective": objective}))
            out.append(
                (
                    f"{model} {objective} stance",
                    model,
                    {**base, "objective": objective, "lock_knee": "stance"},
                )
            )
    return out


def run(case: tuple[str, str, dict[str, Any]]) -> dict[str, Any]:
    """Solve one case; the row printed and stored."""
    from pinbiped import GaitOptions, GaitProblem, PinbipedError
    from pinbiped.solver import solve_problem

    name, model, fields = case
    start = time.perf_counter()
    try:
        problem = GaitProblem(_biped(model), GaitOptions(**fields))
        sol = solve_problem(problem)
    except PinbipedError as exc:
        return {"case": name, "error": str(exc)}
    return {
        "case": name,
        "model": model,
        "objective_name": fields.get("objective", "torque"),
        "J": sol.J,
        "objective": float(sol.problem.objective(sol.x)),
        "iterations": sol.info.iterations,
        "solver_s": sol.info.seconds,
        "wall_s": time.perf_counter() - start,
        "success": sol.info.success,
        "status": sol.info.status,
        "violation": sol.info.constraint_violation,
        "ground_rows": sol.problem.options.ground_rows,
        "lowest_point": sol.problem.lowest_ground_point(sol.x)[1],
        "one_start": _one_start(problem),
    }


def _one_start(problem: Any) -> bool:
    """Whether the default solve is one solve from the initial guess: no extra masses, no
    free torque (their other starts), the torque objective at a fixed period on one
    subsection with the clearance at the check times (the others start from a simpler
    problem's optimum, solved first and counted)."""
    from pinbiped.continuous import needed

    opt = problem.options
    return not (
        problem.biped.extra_links
        or opt.free_joints.any()
        or opt.objective != "torque"
        or opt.period_bounds is not None
        or opt.segments > 1
        or needed(problem)
    )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--workers", type=int, default=2, help="processes solving the cases (2)")
    p.add_argument("--only", default="", help="cases whose name contains this")
    p.add_argument("--json", help="write the rows to this file")
    args = p.parse_args(argv)
    todo = [c for c in cases() if args.only in c[0]]
    print(f"# {cpu()}, {multiprocessing.cpu_count()} cores, {len(todo)} cases")
    print("| case | J | objective | iterations | solver s | converged |")
    print("|---|---|---|---|---|---|")
    rows = []
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(args.workers, maxtasksperchild=1) as pool:
        for row in pool.imap(run, todo):
            rows.append(row)
            if "error" in row:
                print(f"| {row['case']} | refused: {row['error']} | | | | |", flush=True)
                continue
            print(
                f"| {row['case']} | {row['J']:.10g} | {row['objective']:.10g} | "
                f"{row['iterations']} | {row['solver_s']:.2f} | {row['success']} |",
                flush=True,
            )
    solved = [r for r in rows if "error" not in r]
    its = np.array([r["iterations"] for r in solved])
    failed = [r["case"] for r in solved if not r["success"]]
    print(
        f"\niterations: median {np.median(its):.0f}, 90th percentile "
        f"{np.percentile(its, 90):.0f}, max {its.max()} ({solved[int(its.argmax())]['case']}); "
        f"over 150: {int((its > 150).sum())} of {len(its)}; not converged: {failed or 'none'}"
    )
    single = [r for r in solved if r["one_start"]]
    if single:
        one = np.array([r["iterations"] for r in single])
        print(
            f"iterations of the solves from one start (no extra masses, no free torque, the "
            f"torque objective at a fixed period on one subsection, the clearance at the check "
            f"times): median {np.median(one):.0f},"
            f" max {one.max()} ({single[int(one.argmax())]['case']}); over 150: "
            f"{int((one > 150).sum())} of {len(one)}"
        )
    for key, what in (("model", "model"), ("objective_name", "objective")):
        groups: dict[str, list[int]] = {}
        for r in solved:
            groups.setdefault(r[key], []).append(r["iterations"])
        parts = [f"{k} {np.median(v):.0f} ({max(v)})" for k, v in groups.items()]
        print(f"iterations per {what}, median (max): {', '.join(parts)}")
    grounded = [r["case"] for r in solved if r["ground_rows"]]
    print(
        f"gaits solved with the ground rows (a knee or the hip below the ground without them, or "
        f"on it from a crouched guess): "
        f"{', '.join(grounded) or 'none'} ({len(grounded)} of {len(solved)}); the lowest knee or "
        f"hip of any gait: {_height(min(r['lowest_point'] for r in solved))}"
    )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)
    return 1 if failed else 0


def _height(low: float) -> str:
    """A height over the ground [m] in words: on it within the solver's constraint tolerance."""
    from pinbiped.solver import CONSTRAINT_TOL

    if abs(low) <= CONSTRAINT_TOL:
        return f"on the ground (a ground row holds it there, to {CONSTRAINT_TOL:g} m)"
    return f"{abs(low):.3g} m {'above' if low > 0 else 'below'} the ground"


if __name__ == "__main__":
    sys.exit(main())
