"""Where trust-constr's iterations go: accepted steps, rejected steps, barrier updates.

    python benchmarks/bench_steps.py [--workers N] [--only SUBSTRING] [--restarts K]

The solves from one start of ``bench_options.py`` (no extra masses, no free torque, the
torque objective at a fixed period on one subsection), each the CLI's default solve in
a fresh worker process, with every trust-constr run's callback watched. trust-constr
counts an iteration each time it calls the callback: after an accepted step (x
moved), after a rejected one (x unchanged, the trust radius cut), and once at the start
of each run and of each barrier subproblem (the barrier parameter changed; no step).
``--restarts 0`` solves them with no run started again where it crawls
(``pinbiped.solver.RESTARTS``; default: the solver's own). Prints one row per case and the
totals; exits 1 if the callbacks seen do not add up to
the solve's iteration count (something was not watched).
"""

from __future__ import annotations

import pinbiped  # noqa: F401  (before NumPy: one BLAS thread, as the CLI and the tests run)

# isort: split
import argparse
import multiprocessing
from collections import Counter
from functools import partial
from typing import Any

import numpy as np
from bench_options import _biped, _one_start, cases  # this script's folder is on sys.path
from bench_solve import cpu

from pinbiped.solver import RESTARTS

KINDS = ("accepted", "rejected", "after_barrier", "barrier", "start")
# How the projected CG of an accepted step's tangential part ended (SciPy's stop_cond;
# "slacks": it ended on a slack's fraction-to-the-boundary bound, a step cut short there):
_CG = {4: "newton", 2: "radius", 3: "curvature", 1: "cg_limit", 0: "slacks"}
_LAST_CG: dict[str, int] = {}
LATE_BARRIER = 1e-5  # the path below it: the barrier subproblems trust-constr crawls on


def _watch_cg() -> None:
    """Record how each tangential step's projected CG ended (``_LAST_CG``): a wrapper on
    SciPy's private ``projected_cg`` as trust-constr's SQP calls it (diagnosis only)."""
    from scipy.optimize._trustregion_constr import equality_constrained_sqp as sqp

    inner = sqp.projected_cg

    def projected_cg(*args: Any, **kwargs: Any) -> Any:
        x, info = inner(*args, **kwargs)
        lb = np.asarray(args[6] if len(args) > 6 else kwargs["lb"])
        finite = np.isfinite(lb)
        low = x[finite] <= lb[finite] + 1e-12 * np.maximum(1.0, np.abs(lb[finite]))
        _LAST_CG["stop"] = 0 if low.any() else int(info["stop_cond"])
        return x, info

    sqp.projected_cg = projected_cg


def _watched(
    minimize: Any, counts: Counter[str], radii: list[float], paths: list[dict[str, float]]
) -> Any:
    """``minimize`` with each trust-constr callback's iteration classified into ``counts``
    (``after_barrier``: a rejection before the first accepted step of a barrier
    subproblem, whose trust radius trust-constr enlarged 5x), counted by the decade of its
    barrier parameter (``mu-6``: [1e-6, 1e-5); ``polish``: a run on a guessed active set,
    without one), each rejected step's trust radius appended to ``radii``, and for each
    run, in the order they start, its objective (as the run scales it) where the barrier
    parameter first falls below ``LATE_BARRIER`` and at its end appended to ``paths``."""

    def run(*args: Any, **kwargs: Any) -> Any:
        inner = kwargs["callback"]
        last: dict[str, Any] = {}
        path: dict[str, float] = {}
        paths.append(path)

        def callback(intermediate_result: Any) -> bool:  # the name SciPy passes it by
            state = intermediate_result
            x, mu = np.array(state.x, copy=True), state.get("barrier_parameter")
            if not last:
                kind = "start"
            elif mu != last["mu"]:
                kind = "barrier"
            elif np.array_equal(x, last["x"]):
                kind = "after_barrier" if last["fresh"] else "rejected"
                radii.append(float(last["radius"]))
            else:
                kind = "accepted"
                counts[_CG[_LAST_CG["stop"]]] += 1
            counts[kind] += 1
            counts["polish" if mu is None else f"mu{int(np.floor(np.log10(mu)))}"] += 1
            fresh = kind in ("barrier", "after_barrier") or (kind == "start" and mu is not None)
            last.update(x=x, mu=mu, radius=state.tr_radius, fresh=fresh)
            if mu is not None and mu < LATE_BARRIER:
                path.setdefault("late", float(state.fun))
            path["end"] = float(state.fun)
            return bool(inner(state))

        kwargs["callback"] = callback
        counts["runs"] += 1
        return minimize(*args, **kwargs)

    return run


def steps(case: tuple[str, str, dict[str, Any]], restarts: int) -> dict[str, Any]:
    """Solve one case in this process with its trust-constr runs watched, with
    ``pinbiped.solver.RESTARTS`` set to ``restarts``."""
    from pinbiped import GaitOptions, GaitProblem, solver

    name, model, fields = case
    solver.RESTARTS = restarts  # type: ignore[misc]
    counts: Counter[str] = Counter()
    radii: list[float] = []
    paths: list[dict[str, float]] = []
    watched = _watched(solver.minimize, counts, radii, paths)
    solver.minimize = watched  # type: ignore[attr-defined]
    _watch_cg()
    sol = solver.solve_problem(GaitProblem(_biped(model), GaitOptions(**fields)), workers=1)
    return {
        "case": name,
        "iterations": sol.info.iterations,
        "success": sol.info.success,
        "radii": radii,
        # the first run's J where the barrier parameter fell below LATE_BARRIER, over its end
        "late": paths[0]["late"] / paths[0]["end"] if "late" in paths[0] else None,
        "counts": dict(counts),
    }


def _seen(r: dict[str, Any]) -> int:
    """The iterations the callbacks saw."""
    return sum(r["counts"].get(k, 0) for k in KINDS)


def _row(r: dict[str, Any]) -> str:
    c = {k: r["counts"].get(k, 0) for k in (*KINDS, "runs", "polish")}
    cut = "" if _seen(r) == r["iterations"] else f" (the callbacks saw {_seen(r)})"
    return (
        f"| {r['case']} | {r['iterations']}{cut} | {c['accepted']} | "
        f"{c['rejected'] + c['after_barrier']} | {c['after_barrier']} | {c['barrier']} | "
        f"{c['polish']} | {c['runs']} | {r['success']} |"
    )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--workers", type=int, default=2, help="processes solving the cases (2)")
    p.add_argument("--only", default="", help="cases whose name contains this")
    p.add_argument(
        "--restarts",
        type=int,
        default=RESTARTS,
        help=f"runs started again where they crawl, at most (the solver's own: {RESTARTS})",
    )
    args = p.parse_args(argv)
    from pinbiped import GaitOptions, GaitProblem

    todo = [
        c
        for c in cases()
        if args.only in c[0] and _one_start(GaitProblem(_biped(c[1]), GaitOptions(**c[2])))
    ]
    print(f"# {cpu()}, {multiprocessing.cpu_count()} cores, {len(todo)} cases")
    print(
        "| case | iterations | accepted | rejected | of them right after a barrier update "
        "| barrier updates | in polishes | trust-constr runs | converged |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    rows = []
    with multiprocessing.get_context("spawn").Pool(args.workers, maxtasksperchild=1) as pool:
        for row in pool.imap(partial(steps, restarts=args.restarts), todo):
            rows.append(row)
            print(_row(row), flush=True)
    total: Counter[str] = Counter()
    for r in rows:
        total.update(r["counts"])
    its = sum(r["iterations"] for r in rows)
    rejected = total["rejected"] + total["after_barrier"]
    radii = np.concatenate([r["radii"] for r in rows]) if rejected else np.zeros(1)

    def share(n: int) -> str:
        return f"{n} ({100.0 * n / its:.0f} %)"

    print(
        f"\niterations: {its} in {len(rows)} cases, each run started again where it crawls at "
        f"most {args.restarts} times; accepted steps {share(total['accepted'])}, "
        f"rejected {share(rejected)[:-1]}; {total['after_barrier']} of them right after a "
        f"barrier update), barrier updates {share(total['barrier'])}, the first of each of "
        f"{total['runs']} trust-constr runs {share(total['start'])}"
    )
    decades = sorted((k for k in total if k.startswith("mu")), key=lambda k: -int(k[2:]))
    parts = [f"1e{k[2:]} {share(total[k])}" for k in decades]
    print(
        f"iterations by barrier parameter (decade from): {', '.join(parts)}; the polishes "
        f"(runs on a guessed active set) {share(total['polish'])}"
    )
    late = np.array([r["late"] for r in rows if r["late"] is not None])
    where = (
        f"median {np.median(late):.3f}, 90th percentile {np.percentile(late, 90):.3f}, "
        f"max {late.max():.3f}"
        if len(late)
        else "none"
    )
    print(
        f"J of each solve's first run where its barrier parameter falls below "
        f"{LATE_BARRIER:.0e}, over its J at the end of that run: {where} "
        f"({len(late)} of {len(rows)} runs go below it)"
    )
    print(
        f"accepted steps by their tangential CG: converged (a Newton step inside the trust "
        f"region) {total['newton']}, stopped at the trust radius {total['radius']}, cut "
        f"short at a slack's fraction-to-the-boundary bound {total['slacks']}, on negative "
        f"curvature {total['curvature']}, at its iteration limit {total['cg_limit']}"
    )
    print(
        f"trust radius of the rejected steps (whitened variables): median "
        f"{np.median(radii):.2g}, 10-90th percentile {np.percentile(radii, 10):.2g}-"
        f"{np.percentile(radii, 90):.2g}"
    )
    unseen = [r["case"] for r in rows if _seen(r) != r["iterations"]]
    if unseen:
        print(f"iterations the callbacks did not see: {', '.join(unseen)}")
    return 1 if unseen else 0


if __name__ == "__main__":
    raise SystemExit(main())
