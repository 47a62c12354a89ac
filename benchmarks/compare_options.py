"""Two runs of bench_options.py compared: did a solver change help, case by case?

    python benchmarks/bench_options.py --json before.json      # on the old code
    python benchmarks/bench_options.py --json after.json       # on the new code
    python benchmarks/compare_options.py before.json after.json [--rtol 1e-6] [--all]

Prints the cases whose minimised objective moved by more than ``--rtol`` relative
(higher: a worse local optimum; lower: a better one) or whose iteration count changed
by more than 100 (``--all``: every case), then one summary line: the iterations in
all, their median, how many cases took over 150, and how many ended higher and lower.
Iteration counts follow the path, which rounding changes (the README's "Performance"):
compare runs made on one machine with the same BLAS kernels.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path
from typing import Any

BIG_CHANGE = 100  # iterations: a change this large is listed


def compare(
    before: list[dict[str, Any]], after: list[dict[str, Any]], rtol: float = 1e-6
) -> tuple[list[tuple[str, int, int, float]], dict[str, float]]:
    """Per common case (name, iterations before, after, relative change of the minimised
    objective), and the summary: iterations and medians before and after, cases over 150,
    and the numbers ending higher and lower by more than ``rtol``."""
    old = {r["case"]: r for r in before if "error" not in r}
    new = {r["case"]: r for r in after if "error" not in r}
    rows = []
    for case in (c for c in old if c in new):
        a, b = old[case], new[case]
        change = (b["objective"] - a["objective"]) / abs(a["objective"])
        rows.append((case, int(a["iterations"]), int(b["iterations"]), change))
    if not rows:
        raise ValueError("the two runs have no case in common")
    summary = {
        "cases": len(rows),
        "iterations_before": sum(r[1] for r in rows),
        "iterations_after": sum(r[2] for r in rows),
        "median_before": statistics.median(r[1] for r in rows),
        "median_after": statistics.median(r[2] for r in rows),
        "over150_before": sum(r[1] > 150 for r in rows),
        "over150_after": sum(r[2] > 150 for r in rows),
        "higher": sum(r[3] > rtol for r in rows),
        "lower": sum(r[3] < -rtol for r in rows),
    }
    return rows, summary


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("before", help="bench_options.py --json of the old code")
    p.add_argument("after", help="bench_options.py --json of the new code")
    p.add_argument("--rtol", type=float, default=1e-6, help="relative change of J that counts")
    p.add_argument("--all", action="store_true", help="list every case")
    args = p.parse_args(argv)
    try:
        runs = [json.loads(Path(path).read_text()) for path in (args.before, args.after)]
    except (OSError, ValueError) as exc:
        print(f"compare_options.py: error: {exc}", file=sys.stderr)
        return 2
    try:
        rows, s = compare(*runs, rtol=args.rtol)
    except (KeyError, TypeError, ValueError) as exc:
        print(
            f"compare_options.py: error: not two bench_options.py --json runs ({exc})",
            file=sys.stderr,
        )
        return 2
    print("| case | iterations before | after | objective, relative change |")
    print("|---|---|---|---|")
    for case, a, b, change in rows:
        mark = " (higher)" if change > args.rtol else " (lower)" if change < -args.rtol else ""
        if args.all or mark or abs(b - a) > BIG_CHANGE:
            print(f"| {case} | {a} | {b} | {change:+.2e}{mark} |")
    print(
        f"\n{s['cases']} cases: iterations {s['iterations_before']} -> {s['iterations_after']}, "
        f"median {s['median_before']:g} -> {s['median_after']:g}, over 150 "
        f"{s['over150_before']} -> {s['over150_after']}; objective higher on {s['higher']}, "
        f"lower on {s['lower']} (rtol {args.rtol:g})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
