"""What each ingredient of the solver buys, on the benchmark cases.

Usage: ``python benchmarks/bench_ablation.py [--hard] [--runs N]`` (``--hard``: weights
1 1 1 0, the uniform rods at T = 0.65 s and the human model at T = 0.55 s, step 0.6 m
instead).

Solves T in {0.5, 0.6, 0.7, 0.8} s x {knees free, stance knee locked}, each from
the initial guess (one solve, not a default solve's other starts), as shipped, then
with one ingredient switched off at a time (by patching the solver module's
settings, so this measures exactly the shipped code path otherwise), and prints
the iterations per case, their total, the slowest solve's seconds (the range over
N runs) and the largest change of J against the shipped solve.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
from bench_solve import benchmark_problems  # this script's folder is on sys.path
from scipy.optimize import BFGS

from pinbiped import Biped, GaitProblem, shipped_urdf, solve_problem, solver


@contextlib.contextmanager
def patched(target: Any, name: str, value: Any) -> Iterator[None]:
    """``target.name = value`` for the duration of a block."""
    old = getattr(target, name)
    setattr(target, name, value)
    try:
        yield
    finally:
        setattr(target, name, old)


def unwhitened() -> contextlib.AbstractContextManager[None]:
    """Variables x = x0 + y: the scaling P the identity."""
    init = solver._Scaled.__init__

    def identity(self: Any, problem: Any, cons: Any, x0: np.ndarray, floor: float) -> None:
        init(self, problem, cons, x0, floor)
        self.P = np.eye(len(x0))

    return patched(solver._Scaled, "__init__", identity)


@contextlib.contextmanager
def unpolished() -> Iterator[None]:
    """No hand-over to a polish, nor a polish where a run stalls: one interior point to the end."""
    with patched(solver, "POLISH_BARRIER", 0.0), patched(solver, "STALL_BARRIER", 0.0):
        yield


def gauss_newton() -> contextlib.AbstractContextManager[None]:
    """J's Gauss-Newton Hessian instead of the exact one (no RNEA curvature)."""
    return patched(GaitProblem, "hessian", GaitProblem.gauss_newton_hessian)


def bfgs_hessian() -> contextlib.AbstractContextManager[None]:
    """scipy's BFGS approximation instead of the exact Hessian of J."""
    minimize = solver.minimize

    def with_bfgs(*args: Any, **kwargs: Any) -> Any:
        return minimize(*args, **{**kwargs, "hess": BFGS()})

    return patched(solver, "minimize", with_bfgs)


VARIANTS: dict[str, Callable[[], contextlib.AbstractContextManager[None]]] = {
    "as shipped": contextlib.nullcontext,
    "no active-set polish (barrier to 1e-10)": unpolished,
    "trust-constr's default start (1e-1, 1)": lambda: patched(
        solver, "RUNS", ((True, 1e-8, 300, (0.1, 1.0)), *solver.RUNS[1:])
    ),
    "no whitening of the variables": unwhitened,
    "Gauss-Newton instead of the exact Hessian": gauss_newton,
    "BFGS instead of the exact Hessian": bfgs_hessian,
}


def hard_problems() -> list[GaitProblem]:
    """Off the benchmark: weights with a zero, the rods at 0.65 s, the human model."""
    from pinbiped import GaitOptions
    from pinbiped.robots import robot_table
    from pinbiped.urdf import biped_urdf

    table1, rods = (Biped.from_urdf(shipped_urdf(n)) for n in ("biped4", "biped4_rod"))
    human = Biped(biped_urdf(robot_table("human")), "human")
    return [
        GaitProblem(table1, GaitOptions(weights=(1.0, 1.0, 1.0, 0.0))),
        GaitProblem(rods, GaitOptions(period=0.65)),
        GaitProblem(human, GaitOptions(period=0.55, step_length=0.6)),
    ]


def main() -> None:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hard", action="store_true", help="the cases off the benchmark")
    parser.add_argument(
        "--runs", type=int, default=3, help="runs per variant: the slowest case's time range (3)"
    )
    args = parser.parse_args()
    hard, runs = args.hard, max(1, args.runs)
    problems = hard_problems() if hard else benchmark_problems(Biped.from_urdf(shipped_urdf()))
    print("| variant | iterations per case | total | slowest [s] | max dJ/J | converged |")
    print("|---|---|---|---|---|---|")
    shipped: list[float] = []
    for label, variant in VARIANTS.items():
        slowest = []
        with variant():
            for _ in range(runs):
                # One solve from the initial guess: a run's ingredients, not the other
                # starts of a default solve (a zero weight's raised weights).
                sols = [solve_problem(p, p.initial_guess()) for p in problems]
                slowest.append(max(s.info.seconds for s in sols))
        shipped = shipped or [s.J for s in sols]
        its = [s.info.iterations for s in sols]
        change = max(abs(s.J - j) / j for s, j in zip(sols, shipped, strict=True))
        print(
            f"| {label} | {', '.join(map(str, its))} | {sum(its)} | "
            f"{min(slowest):.2f}-{max(slowest):.2f} | {change:.0e} | "
            f"{sum(s.info.success for s in sols)}/{len(sols)} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
