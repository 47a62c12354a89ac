"""What each ingredient of the solver buys, on the benchmark cases.

Usage: ``python benchmarks/bench_ablation.py``.

Solves T in {0.5, 0.6, 0.7, 0.8} s x {knees free, stance knee locked} as
shipped, then with one ingredient switched off at a time (by patching the
solver module's settings, so this measures exactly the shipped code path
otherwise), and prints the iterations per case, their total, the slowest
solve and the largest change of J against the shipped solve.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
from bench_solve import benchmark_problems  # this script's folder is on sys.path
from scipy.optimize import BFGS

from pinbiped import Biped, shipped_urdf, solve_problem, solver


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


def bfgs_hessian() -> contextlib.AbstractContextManager[None]:
    """scipy's BFGS approximation instead of the Gauss-Newton Hessian of J."""
    minimize = solver.minimize

    def with_bfgs(*args: Any, **kwargs: Any) -> Any:
        return minimize(*args, **{**kwargs, "hess": BFGS()})

    return patched(solver, "minimize", with_bfgs)


VARIANTS: dict[str, Callable[[], contextlib.AbstractContextManager[None]]] = {
    "as shipped": contextlib.nullcontext,
    "no active-set polish (barrier to 1e-10)": lambda: patched(solver, "POLISH_BARRIER", 0.0),
    "trust-constr's default start (1e-1, 1)": lambda: patched(
        solver, "RUNS", ((True, 1e-8, 150, (0.1, 1.0)), *solver.RUNS[1:])
    ),
    "no whitening of the variables": unwhitened,
    "BFGS instead of Gauss-Newton": bfgs_hessian,
}


def main() -> None:
    problems = benchmark_problems(Biped.from_urdf(shipped_urdf()))
    print("| variant | iterations per case | total | slowest [s] | max dJ/J | converged |")
    print("|---|---|---|---|---|---|")
    shipped: list[float] = []
    for label, variant in VARIANTS.items():
        with variant():
            sols = [solve_problem(p) for p in problems]
        shipped = shipped or [s.J for s in sols]
        its = [s.info.iterations for s in sols]
        change = max(abs(s.J - j) / j for s, j in zip(sols, shipped, strict=True))
        print(
            f"| {label} | {', '.join(map(str, its))} | {sum(its)} | "
            f"{max(s.info.seconds for s in sols):.2f} | {change:.0e} | "
            f"{sum(s.info.success for s in sols)}/8 |",
            flush=True,
        )


if __name__ == "__main__":
    main()
