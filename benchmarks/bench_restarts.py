"""Do other starts find a lower optimum than the default? Every case of bench_options.py.

    python benchmarks/bench_restarts.py [--restarts K] [--row-scales K,...] [--workers N]
        [--only SUBSTRING]

For each case of benchmarks/bench_options.py, in a fresh worker process: the default
solve and one solve from each of K seeded random starts (``GaitProblem.random_starts``, the
starts of the CLI's ``--restarts K``), and with ``--row-scales`` the default solve again
with each of those ``GaitOptions.row_scale`` (the CLI's ``--row-scale``: the same problem
on another interior-point path). Prints a row for each case where one of them converged
lower than the default (by more than ``SAME`` relative), then how many; exits 1 if any did.
benchmarks/bench_starts.py holds those cases (and others) for the comparison with
crouched guesses and the initial guess alone.
"""

from __future__ import annotations

import pinbiped  # noqa: F401  (before NumPy: one BLAS thread, as the CLI and the tests run)

# isort: split
import argparse
import multiprocessing
import sys
from dataclasses import replace
from typing import Any

from bench_options import _biped, cases  # this script's folder is on sys.path
from bench_solve import cpu

SAME = 1e-7  # relative: the same optimum (as benchmarks/bench_starts.py)


def run(job: tuple[tuple[str, str, dict[str, Any]], int, tuple[float, ...]]) -> dict[str, Any]:
    """The default, the restarts and the row-scaled defaults of one case: (objective,
    converged) each."""
    from pinbiped import GaitOptions, GaitProblem, PinbipedError
    from pinbiped.solver import solve_problem

    (name, model, fields), restarts, scales = job
    try:
        problem = GaitProblem(_biped(model), GaitOptions(**fields))
    except PinbipedError as exc:
        return {"case": name, "error": str(exc)}
    solved = [solve_problem(problem, x0) for x0 in [None, *problem.random_starts(restarts)]]
    for k in scales:
        solved.append(
            solve_problem(GaitProblem(problem.biped, replace(problem.options, row_scale=k)))
        )
    return {
        "case": name,
        "solves": [(s.objective, s.info.success) for s in solved],
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--restarts", type=int, default=4, help="random restarts per case (4)")
    p.add_argument(
        "--row-scales",
        type=lambda text: tuple(float(k) for k in text.split(",")),
        default=(),
        metavar="K,...",
        help="the default solved again with each of these row scales (none)",
    )
    p.add_argument("--workers", type=int, default=2, help="processes solving the cases (2)")
    p.add_argument("--only", default="", help="cases whose name contains this")
    args = p.parse_args(argv)
    todo = [(c, args.restarts, args.row_scales) for c in cases() if args.only in c[0]]
    scales = ", ".join(f"{k:g}" for k in args.row_scales)
    # (header, kind, summary) of each sort of other start: the restarts unless only row
    # scales are asked, and the row scales if any
    sorts = [
        (f"--restarts {args.restarts}", "restarts", f"a random restart ({args.restarts} each)")
    ] * bool(args.restarts or not scales)
    sorts += [
        (f"--row-scale {scales}", "row scales", f"the default with another row scale ({scales})")
    ] * bool(scales)
    kind = sorts[0][1] if len(sorts) == 1 else "others"
    print(f"# {cpu()}, {multiprocessing.cpu_count()} cores, {len(todo)} cases")
    print(f"| case | default | lowest of {' and '.join(h for h, _, _ in sorts)} | {kind} lower |")
    print("|---|---|---|---|")
    lower: list[str] = []
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(args.workers, maxtasksperchild=1) as pool:
        for row in pool.imap(run, todo):
            if "error" in row:
                continue  # refused by GaitOptions, as bench_options.py reports
            (default, ok), *others = row["solves"]
            found = [j for j, converged in others if converged]
            better = [j for j in found if not ok or j < default * (1 - SAME)]
            if better:
                lower.append(row["case"])
                print(
                    f"| {row['case']} | {default:.10g}{'' if ok else ' (not converged)'} | "
                    f"{min(found):.10g} | {len(better)} of {len(others)} |",
                    flush=True,
                )
    print(
        f"\ncases where {' or '.join(w for _, _, w in sorts)} converged lower than the default: "
        f"{len(lower)} of {len(todo)}"
    )
    return 1 if lower else 0


if __name__ == "__main__":
    sys.exit(main())
