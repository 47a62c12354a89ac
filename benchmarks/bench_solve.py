"""Solver timings on the benchmark cases.

Usage: ``python benchmarks/bench_solve.py [--runs N] [--baseline [--baseline-runs M]]
[--profile]``.

Prints, for T in {0.5, 0.6, 0.7, 0.8} s and knees free / stance knee locked,
J, iterations and the range of the trust-constr wall time over N runs.
``--baseline`` also times trust-constr with scipy's defaults ('2-point'
Jacobians, BFGS Hessians) on the same problem (range of M runs; the ratio of
the medians).
``--profile`` solves the cases once more under cProfile and says where the
time goes: in pinbiped's callbacks (objective, constraints and their
derivatives) or in trust-constr itself.
"""

from __future__ import annotations

import argparse
import cProfile
import os
import platform
import pstats
import statistics
import time
import warnings

import numpy as np
from scipy.optimize import BFGS, LinearConstraint, NonlinearConstraint, minimize

from pinbiped import Biped, GaitOptions, GaitProblem, shipped_urdf, solve_problem


def baseline(problem: GaitProblem, maxiter: int) -> tuple[float, int, float, float]:
    """trust-constr with finite differences and BFGS: the set-up this package replaces."""
    a, b = problem.knee_flexion()
    cons = [
        NonlinearConstraint(problem.equality, 0, 0, jac="2-point", hess=BFGS()),
        NonlinearConstraint(problem.clearance, 0, np.inf, jac="2-point", hess=BFGS()),
        LinearConstraint(a, -np.inf, b),
    ]
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = minimize(
            problem.objective,
            problem.initial_guess(),
            jac="2-point",
            hess=BFGS(),
            method="trust-constr",
            constraints=cons,
            options={"maxiter": maxiter},
        )
    return time.perf_counter() - start, res.nit, res.fun, res.constr_violation


def benchmark_problems(biped: Biped) -> list[GaitProblem]:
    """T in {0.5, 0.6, 0.7, 0.8} s x {knees free, stance knee locked}, in that order."""
    return [
        GaitProblem(biped, GaitOptions(period=period, lock_knee=lock))
        for period in (0.5, 0.6, 0.7, 0.8)
        for lock in ("none", "stance")
    ]


CALLBACKS = {"objective", "gradient", "hessian", "fun", "jac", "hess"}  # solver._Scaled's


def profile(problems: list[GaitProblem]) -> None:
    """One solve of each problem under cProfile: iterations, time per iteration, the split."""
    profiler = cProfile.Profile()
    profiler.enable()
    sols = [solve_problem(p) for p in problems]
    profiler.disable()
    stats = pstats.Stats(profiler)
    entries = stats.stats  # type: ignore[attr-defined]
    total = sum(tottime for _, _, tottime, _, _ in entries.values())
    callbacks = sum(
        cumtime
        for (path, _, name), (_, _, _, cumtime, _) in entries.items()
        if path.endswith("solver.py") and name in CALLBACKS
    )
    its = sum(s.info.iterations for s in sols)
    print(
        f"\n# cProfile: {its} iterations in {total:.2f} s, {1e3 * total / its:.1f} ms each; "
        f"{100 * callbacks / total:.0f} % in pinbiped's callbacks, the rest in trust-constr"
    )
    stats.sort_stats("cumulative").print_stats(15)


def cpu() -> str:
    """The processor's model name where Linux tells it, else the architecture."""
    try:
        with open("/proc/cpuinfo") as f:
            names = [line.split(":", 1)[1].strip() for line in f if line.startswith("model name")]
    except OSError:
        names = []
    return names[0] if names else platform.machine()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="timed runs per problem (5)")
    parser.add_argument(
        "--baseline", action="store_true", help="also time trust-constr with scipy's defaults"
    )
    parser.add_argument(
        "--baseline-maxiter", type=int, default=3000, help="the baseline's iteration limit (3000)"
    )
    parser.add_argument(
        "--baseline-runs", type=int, default=2, help="timed baseline runs per problem (2)"
    )
    parser.add_argument(
        "--profile",
        action="store_true",
        help="solve the cases once more under cProfile: time in the callbacks vs trust-constr",
    )
    args = parser.parse_args()
    biped = Biped.from_urdf(shipped_urdf())
    print(
        f"# {cpu()}, {len(os.sched_getaffinity(0))} cores, python {platform.python_version()}, "
        f"solver seconds: the range of {args.runs} runs (the ratio uses their median)"
    )
    knees = {"none": "free", "stance": "stance locked"}
    print("| T [s] | knees | J [N² m² s] | iterations | solver [s] |")
    print("|---|---|---|---|---|")
    problems = benchmark_problems(biped)
    medians = []
    for problem in problems:
        period, lock = problem.options.period, problem.options.lock_knee
        sols = [solve_problem(problem) for _ in range(args.runs)]
        times = [s.info.seconds for s in sols]
        medians.append(statistics.median(times))
        s = sols[0]
        print(
            f"| {period} | {knees[lock]} | {s.J:.8f} | {s.info.iterations} | "
            f"{min(times):.2f}-{max(times):.2f} |",
            flush=True,
        )
    if args.baseline:
        print()
        print("| T [s] | knees | baseline [s] | baseline iterations | baseline J | ratio |")
        print("|---|---|---|---|---|---|")
        for problem, secs in zip(problems, medians, strict=True):
            runs = [baseline(problem, args.baseline_maxiter) for _ in range(args.baseline_runs)]
            times = [r[0] for r in runs]
            _, bit, bj, _ = runs[0]
            its = f"{bit} (limit)" if bit >= args.baseline_maxiter else str(bit)
            print(
                f"| {problem.options.period} | {knees[problem.options.lock_knee]} | "
                f"{min(times):.1f}-{max(times):.1f} | {its} | {bj:.6f} | "
                f"{statistics.median(times) / secs:.0f} |",
                flush=True,
            )
    if args.profile:
        profile(problems)


if __name__ == "__main__":
    main()
