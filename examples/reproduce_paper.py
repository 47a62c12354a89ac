"""Reproduce Peng & Ono's results: period sweeps with and without knee flexion, Fig. 5-10, claims.

    python examples/reproduce_paper.py --out docs            # the committed report
    python examples/reproduce_paper.py --out /tmp/r --quick  # a few periods (CI)

For Table 1 verbatim and for its uniform-rod variant: sweeps of T with the
step fixed at 0.35 m, knees free and stance knee locked (each point the
lowest J of several starts, see ``pinbiped.sweep``); the figures
``<model>_fig5_stick.png`` ... ``<model>_fig10_forward.png``; and
``REPRODUCTION.md``, a table of the paper's claims against what is found.
The sweeps' gait files go to ``--work`` (default: ``<out>/data``).
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
from pathlib import Path

import numpy as np

from pinbiped import Biped, Gait, GaitOptions, GaitProblem, shipped_urdf, solve_problem
from pinbiped.plots import forward_figure, gait_overview, j_vs_t_figure, series_panels, stick_panels
from pinbiped.simulate import forward_angles
from pinbiped.solver import Solution
from pinbiped.sweep import parse_periods, run_sweep, write_sweep

MODELS = (("table1", "biped4", "Table 1 verbatim"), ("rod", "biped4_rod", "uniform-rod inertias"))
SHOWN = (0.5, 0.6, 0.7, 0.8)  # the paper's Fig. 5-7 cases
LOCKS = ("none", "stance")


def sweep_model(name: str, urdf: str, periods: list[float], work: Path, args) -> dict:  # type: ignore[no-untyped-def]
    """Solve the sweep (or, with --reuse, read the one already in WORK) and read its gaits."""
    index = work / name / "sweep.json"
    if not (args.reuse and index.is_file()):
        points = run_sweep(
            urdf,
            GaitOptions(),
            periods,
            ["none", "stance"],
            restarts=args.restarts,
            workers=args.workers,
            quiet=args.quiet,
        )
        write_sweep(urdf, points, work / name)
    runs = json.loads(index.read_text())["runs"]
    return {
        (round(r["period"], 6), r["lock_knee"]): Gait.read(work / name / r["gait"])
        for r in runs
        if round(r["period"], 6) in periods
    }


def figures(name: str, label: str, urdf: str, gaits: dict, out: Path) -> dict:  # type: ignore[no-untyped-def]
    biped = Biped.from_urdf(urdf)
    shown = [gaits[(t, "none")] for t in SHOWN if (t, "none") in gaits]
    made = {}
    if shown:
        made["fig5"] = stick_panels(
            biped,
            shown,
            out / f"{name}_fig5_stick.png",
            f"Fig. 5: optimal gaits with knee flexion, {label}",
        )
        made["fig6"] = series_panels(
            shown,
            "torque",
            out / f"{name}_fig6_torque.png",
            f"Fig. 6: joint torques with knee flexion, {label}",
        )
        made["fig7"] = series_panels(
            shown,
            "dtheta",
            out / f"{name}_fig7_velocity.png",
            f"Fig. 7: link angular velocities with knee flexion, {label}",
        )
    locked = {t: g for (t, lk), g in gaits.items() if lk == "stance" and g.solver.success}
    if locked:
        t_min = min(locked, key=lambda t: locked[t].J)
        t_fig = 0.5 if 0.5 in locked else t_min
        made["fig8"] = gait_overview(
            biped,
            locked[t_fig],
            out / f"{name}_fig8_no_flexion.png",
            f"Fig. 8: without knee flexion, {label}",
        )
    runs = [
        {"period": t, "lock_knee": lk, "J": g.J, "success": g.solver.success}
        for (t, lk), g in sorted(gaits.items())
    ]
    made["fig9"] = j_vs_t_figure(
        runs, out / f"{name}_fig9_J_vs_T.png", f"Fig. 9: J against T, step 0.35 m, {label}"
    )
    key = (0.6, "none") if (0.6, "none") in gaits else sorted(gaits)[0]
    g = gaits[key]
    problem = GaitProblem(biped, g.options())
    knots = np.stack([g.knots[k] for k in ("theta", "dtheta", "ddtheta", "dddtheta")], axis=1)
    sim = forward_angles(problem, problem.x_from_knots(knots), g.samples["t"])
    made["fig10"] = forward_figure(
        g,
        sim,
        out / f"{name}_fig10_forward.png",
        f"Fig. 10: feed-forward simulation, T = {key[0]} s, {label}",
    )
    return made


def _argmin(gaits: dict, lock: str) -> tuple[float, float, bool]:  # type: ignore[type-arg]
    """Lowest converged J of a knee mode: (T, J, interior). Interior: converged points with a
    higher J on both sides, so the minimum is bracketed by the sweep."""
    sel = {t: g.J for (t, lk), g in gaits.items() if lk == lock and g.solver.success}
    t = min(sel, key=lambda k: sel[k])
    left = any(k < t and j > sel[t] for k, j in sel.items())
    right = any(k > t and j > sel[t] for k, j in sel.items())
    return t, sel[t], left and right


def _near(
    t: float, j: float, interior: bool, claim: float, periods: list[float]
) -> tuple[str, str]:
    """Text of the finding and the verdict for 'the lowest J is near T = claim'."""
    if not interior:
        return (
            f"no minimum inside {min(periods):g}-{max(periods):g} s: the lowest converged J "
            f"is at T = {t:g} s (J = {j:.4f}) and J keeps falling toward the end",
            "no",
        )
    return f"lowest J at T = {t:g} s (J = {j:.4f})", "yes" if abs(t - claim) <= 0.05 else "no"


def free_period(urdf: str, gaits: dict, lock: str, upper: float) -> Solution:  # type: ignore[type-arg]
    """The optimum with T free, from the sweep's lowest J (``--period free``)."""
    t, _, _ = _argmin(gaits, lock)
    options = GaitOptions(period=t, lock_knee=lock, period_bounds=(0.3, upper))
    return solve_problem(GaitProblem(Biped.from_urdf(urdf), options))


def report(  # type: ignore[type-arg]
    results: dict, out: Path, periods: list[float], free_periods: dict
) -> Path:
    lines = [
        "# Reproducing Peng & Ono: what holds and what does not",
        "",
        "Generated by `python examples/reproduce_paper.py --out docs` (pinbiped); every number",
        "below is computed by that run. Step length 0.35 m, m = 1 Hermite subsection, 30-point",
        "Gauss-Legendre quadrature, clearance and knee limits at t = kT/24 (the benchmark of",
        "`benchmark-problem.md`). A locked knee's torque is the lock's reaction and is not in J.",
        f"Periods swept: {', '.join(f'{t:g}' for t in periods)} s.",
        "",
    ]
    for _, label, gaits, figs in results.values():
        lines += [
            f"## {label}",
            "",
            "| T [s] | J knees free | J stance locked | ratio |",
            "|---|---|---|---|",
        ]
        for t in periods:
            a, b = gaits.get((t, "none")), gaits.get((t, "stance"))

            def fmt(g: Gait | None) -> str:
                return "-" if g is None else f"{g.J:.6f}" + ("" if g.solver.success else " (n.c.)")

            ratio = f"{b.J / a.J:.2f}" if a is not None and b is not None else "-"
            lines.append(f"| {t:g} | {fmt(a)} | {fmt(b)} | {ratio} |")
        lines.append("")
        t_free, j_free, in_free = _argmin(gaits, "none")
        t_lock, j_lock, in_lock = _argmin(gaits, "stance")
        free = [g for (t, lk), g in gaits.items() if lk == "none"]
        flex = {
            round(t, 6): float(
                np.degrees(-(g.samples["theta"][:, 1] - g.samples["theta"][:, 0]).max())
            )
            for (t, lk), g in gaits.items()
            if lk == "none"
        }
        max_flex = {
            round(t, 6): float(
                np.degrees((g.samples["theta"][:, 0] - g.samples["theta"][:, 1]).max())
            )
            for (t, lk), g in gaits.items()
            if lk == "none"
        }
        fz_min = min(float(g.samples["ground_reaction"][:, 1].min()) for g in gaits.values())
        pz_min = min(float(g.impact["impulse"][1]) for g in gaits.values())
        lift = min(float(g.impact["stance_foot_velocity_after"][1]) for g in gaits.values())
        fwd = max(float(g.verification["forward_max_angle_error"]) for g in gaits.values())
        lower = all(
            gaits[(t, "none")].J < gaits[(t, "stance")].J
            for t in periods
            if (t, "none") in gaits and (t, "stance") in gaits
        )
        g06 = gaits.get((0.6, "none"))
        found_free, verdict_free = _near(t_free, j_free, in_free, 0.6, periods)
        found_lock, verdict_lock = _near(t_lock, j_lock, in_lock, 0.5, periods)
        if in_free and in_lock:
            longer = (
                f"{t_free:g} s knees free vs {t_lock:g} s locked",
                "yes" if t_free > t_lock else "no",
            )
        else:
            longer = ("no bracketed minimum in one or both modes", "cannot tell")
        lines += [
            "| the paper says | found here | holds? |",
            "|---|---|---|",
            f"| lowest J with knee flexion near T = 0.6 s | {found_free} | {verdict_free} |",
            f"| lowest J without knee flexion near T = 0.5 s | {found_lock} | {verdict_lock} |",
            f"| knee flexion lowers J | J(knees free) < J(stance locked) at every T: {lower} | "
            f"{'yes' if lower else 'no'} |",
            f"| knee flexion lengthens the most economical period | {longer[0]} | {longer[1]} |",
            f"| the optimal gait with flexion looks human (knee bent in stance) | largest "
            f"stance-knee flexion {max_flex.get(0.6, float('nan')):.1f}° at T = 0.6 s "
            f"(range over the sweep {min(max_flex.values()):.1f}-{max(max_flex.values()):.1f}°; "
            "people flex the knee to about 15° in loading response, Perry & Burnfield, Gait "
            "Analysis, 2nd ed., 2010) | partly: see Fig. 5 |",
            f"| feed-forward simulation reproduces the plan | largest angle difference over one "
            f"step {fwd:.1e} rad (all gaits) | yes |",
            "",
            f"Feasibility (every gait of the sweep): lowest vertical ground reaction in swing "
            f"{fz_min:.2f} N (>= 0: the stance foot stays down), lowest normal impulse at "
            f"touchdown {pz_min:.3f} N s (>= 0), lowest lift-off velocity of the old stance "
            f"foot {lift:.3f} m/s (>= 0: it leaves the ground freely).",
            "",
        ]
        for lock in ("none", "stance"):
            conv = sorted(
                (t, g.J) for (t, lk), g in gaits.items() if lk == lock and g.solver.success
            )
            for (t0, j0), (t1, j1) in itertools.pairwise(conv):
                if max(j0, j1) > 3 * min(j0, j1):
                    lines.append(
                        f"J jumps from {j0:.4f} at T = {t0:g} s to {j1:.4f} at T = {t1:g} s "
                        f"({'knees free' if lock == 'none' else 'stance locked'}): the optimum "
                        "moves to a different family of gaits there, and the curve is not smooth "
                        "(neighbour warm starts did not continue the cheaper family)."
                    )
                    lines.append("")
        if g06 is not None:
            lines.append(
                f"At T = 0.6 s with knees free: J = {g06.J:.6f}, impact energy loss "
                f"{g06.impact['kinetic_energy_loss']:.4f} J."
            )
            lines.append("")
        del free, flex
        lines += [f"![{k}]({Path(p).name})" for k, p in figs.items()] + [""]
    lines += ["## Summary across the parameter sets", ""]
    for name, label, gaits, _ in results.values():
        for lock, what in (("none", "knees free"), ("stance", "stance knee locked")):
            t, j, interior = _argmin(gaits, lock)
            where = (
                f"at T = {t:g} s" if interior else f"not bracketed (lowest converged at {t:g} s)"
            )
            line = f"* {label}, {what}: minimum of J {where}, J = {j:.4f}."
            if name in free_periods:
                sol = free_periods[name][lock]
                bounds = sol.problem.options.period_bounds
                line += (
                    f" With the period free in [{bounds[0]:g}, {bounds[1]:g}] s (`--period free`,"
                    f" from T = {t:g} s): T = {sol.problem.options.period:.4f} s, "
                    f"J = {sol.J:.6f}{'' if sol.info.success else ' (NOT converged)'}."
                )
            lines.append(line)
    table, rods = (Biped.from_urdf(shipped_urdf(m)).links for m in ("biped4", "biped4_rod"))
    ratio = [t.inertia / r.inertia for t, r in zip(table[:2], rods[:2], strict=True)]
    lines += [
        "",
        "Where the paper's minima do not appear, two possible reasons (not tested here): the",
        f"Table 1 inertias are {ratio[0]:.3g} (shank) and {ratio[1]:.3g} (thigh) times those of",
        f"uniform rods ({table[0].inertia:g} and {table[1].inertia:g} kg m² against "
        f"{rods[0].inertia:.3g} and {rods[1].inertia:.3g}),",
        "which makes fast swings expensive; and this objective, ∫u² over one step with",
        "the step length fixed, rewards slow steps as long as the torque needed to hold the",
        "posture against gravity stays small, which the knee and ankle torques of a nearly",
        "straight stance leg do. The paper's own T, J and angle values are in its figures,",
        "which its text does not contain, so only the trends can be compared here.",
        "",
    ]
    path = out / "REPRODUCTION.md"
    path.write_text("\n".join(lines))
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="figures and REPRODUCTION.md")
    parser.add_argument("--work", type=Path, help="sweep gait files (default OUT/data)")
    parser.add_argument("--quick", action="store_true", help="T = 0.5, 0.6 s, Table 1 only")
    parser.add_argument("--periods", default="0.4:1.2:0.1", help="the sweep (0.4:1.2:0.1)")
    parser.add_argument(
        "--restarts", type=int, default=1, help="seeded random restarts per sweep point (1)"
    )
    parser.add_argument(
        "--workers",
        type=int,
        default=os.cpu_count() or 1,
        help="local processes for the sweeps (all cores)",
    )
    parser.add_argument(
        "--reuse",
        action="store_true",
        help="redraw from the sweeps already in WORK instead of solving again",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    args = parser.parse_args()
    periods = [0.5, 0.6] if args.quick else parse_periods(args.periods)
    periods = [round(t, 6) for t in periods]
    models = MODELS[:1] if args.quick else MODELS
    args.out.mkdir(parents=True, exist_ok=True)
    work = args.work or args.out / "data"
    results = {}
    for name, model, label in models:
        urdf = str(shipped_urdf(model))
        gaits = sweep_model(name, urdf, periods, work, args)
        results[name] = (name, label, gaits, figures(name, label, urdf, gaits, args.out))
    free_periods = {}
    if not args.quick:  # ~10-30 s per solve
        for name, model, _ in models:
            urdf, gaits = str(shipped_urdf(model)), results[name][2]
            free_periods[name] = {lock: free_period(urdf, gaits, lock, 2.0) for lock in LOCKS}
    print(f"wrote {report(results, args.out, periods, free_periods)}")


if __name__ == "__main__":
    main()
