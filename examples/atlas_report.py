"""docs/ATLAS.md: the predicted step length-speed relation of each model and objective.

python examples/atlas_report.py --out docs [--grid N] [--models M,...] [--objectives O,...]
    [--pairs MODEL:OBJECTIVE,...] [--reuse]

Runs ``python -m pinbiped.atlas`` for each model (Table 1, uniform rods, the human
model with the trunk dropped and lumped) and objective on an N x N grid of periods
and step lengths (12), into ``results/atlas/<model>_<objective>``; fits the optimal
step length against speed (the least minimised objective per distance along each
iso-speed line) and writes ``OUT/ATLAS.md`` with the fits beside the human relation,
and the Table 1 torque atlas' figures as ``OUT/atlas_table1_maps.png`` and
``OUT/atlas_table1_power_law.png``. ``--reuse`` reads an atlas an earlier run left in
--results when it holds the same grid (else that atlas runs again).
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
HUMAN_EXPONENT = 0.42  # Grieve (1968), as reproduced by Kuo (2001)
MODELS = {
    # name: (optimize's model options, periods [s], step lengths [m])
    # Periods from 0.2 s and steps from 0.1 m: on a grid from 0.4 s and 0.2-0.3 m the least
    # cost per distance of the human and rod models lay at its short edge at every speed
    # (the human model's least at 0.8 m/s is near T = 0.37 s, step 0.3 m).
    # Table 1's least lay at T = 1.3 s at 18 speeds of that grid; its J rises beyond (at a
    # 0.35 m step: 0.030 at 1.3 s, 0.147 at 1.6 s, 0.434 at 2 s), so 1.7 s brackets it.
    "table1": ([], (0.2, 1.7), (0.1, 0.6)),
    "rod": (["--urdf", "urdf/biped4_rod.urdf"], (0.2, 1.3), (0.1, 0.6)),
    "human_drop": (["--robot", "human"], (0.2, 1.3), (0.1, 0.6)),
    "human_lump": (["--robot", "human", "--trunk", "lump"], (0.2, 1.3), (0.1, 0.6)),
}
OBJECTIVES = ("torque", "work", "cot")
# The cost whose least along an iso-speed line is the model's choice of step length:
# the minimised objective per distance (the work per distance is m g times the CoT).
COST = {"torque": "J_per_distance", "work": "cost_of_transport", "cot": "cost_of_transport"}


def _grid(lo: float, hi: float, n: int) -> str:
    step = (hi - lo) / (n - 1)
    return f"{lo:g}:{hi + step / 2:.6g}:{step:.6g}"


def run(
    model: str, objective: str, n: int, workers: int, reuse: bool, results: Path
) -> tuple[dict, float]:
    """The atlas (and its wall seconds): run, or with ``reuse`` read from an earlier run."""
    options, periods, steps = MODELS[model]
    out = results / f"{model}_{objective}"
    timing = out / "wall_seconds.txt"
    if reuse and (out / "atlas.json").is_file() and timing.is_file():
        doc = json.loads((out / "atlas.json").read_text())
        if _same_grid(doc, periods, steps, n):
            return doc, float(timing.read_text())
        print(f"{out}: an atlas of another grid; running this one", flush=True)
    cmd = [
        sys.executable, "-m", "pinbiped.atlas", *options, "--objective", objective,
        "--period", _grid(*periods, n), "--step-length", _grid(*steps, n),
        "--workers", str(workers), "--out", str(out), "--quiet",
    ]  # fmt: skip
    start = time.perf_counter()
    done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    if done.returncode not in (0, 1) or not (out / "atlas.json").is_file():
        # exit 1 is an atlas with cells not converged; without atlas.json it is a failure
        raise SystemExit(f"{' '.join(cmd)}: exit {done.returncode}: {done.stderr.strip()}")
    timing.write_text(f"{seconds:.1f}\n")
    return json.loads((out / "atlas.json").read_text()), seconds


def _agreement(docs: dict) -> str:
    """How often a model's work and cost-of-transport atlases end on the same optimum."""
    parts = []
    for (model, objective), work in docs.items():
        cot = docs.get((model, "cot"))
        if objective != "work" or cot is None:
            continue
        pairs = [
            (a["cost_of_transport"], b["cost_of_transport"])
            for a, b in zip(work["cells"], cot["cells"], strict=True)
            if a.get("success") and b.get("success")
        ]
        if not pairs:
            continue
        rel = [abs(a - b) / max(abs(b), np.finfo(float).tiny) for a, b in pairs]
        same = sum(r <= 1e-8 for r in rel)
        parts.append(
            f"{model}: the same cost of transport (to 1e-8) in {same} of {len(pairs)} cells "
            f"converged in both, at most {100 * max(rel):.2g} % apart"
        )
    return "; ".join(parts) + "." if parts else ""


def _same_grid(doc: dict, periods: tuple, steps: tuple, n: int) -> bool:
    """Whether an atlas.json holds the n x n grid over these periods and step lengths (to
    the 1e-4 of its cell names; the grid string rounds the step to 6 digits)."""
    want = [np.linspace(*periods, n), np.linspace(*steps, n)]
    have = [np.array(doc["periods"]), np.array(doc["step_lengths"])]
    pairs = zip(want, have, strict=True)
    return all(a.shape == b.shape and np.allclose(a, b, atol=1e-4) for a, b in pairs)


def _row(model: str, objective: str, doc: dict) -> tuple[str, str]:
    cells = [c for c in doc["cells"] if c.get("reachable", True)]
    ok = sum(bool(c.get("success")) for c in cells)
    fit = doc["optimal_step_length"][COST[objective]]
    edges = _edges(doc, COST[objective])
    ends = [
        f"{word} at {edges.count(end)} speed{'s' * (edges.count(end) != 1)}"
        for end, word in (("short", "shortest steps"), ("long", "longest"))
        if edges.count(end)
    ]
    at_edge = f"; the least is at the grid's {', its '.join(ends)}" if ends else ""
    if "b" not in fit:
        return (
            f"| {model} | {objective} | - | - | - | - | - | - | {ok}/{len(cells)} |",
            f"{model}, {objective}: no speed has its least cost inside the grid{at_edge}.",
        )
    speeds = f"{min(fit['speeds']):.2f}-{max(fit['speeds']):.2f}"
    curved = fit.get("curved")
    bend = (
        (
            f"{curved['c']:.3f} [{curved['c_low']:.3f}, {curved['c_high']:.3f}] | "
            f"{curved['b_local_low']:.2f} to {curved['b_local_high']:.2f}"
        )
        if curved
        else "- | -"
    )
    row = (
        f"| {model} | {objective} | {fit['b']:.3f} [{fit['b_low']:.3f}, {fit['b_high']:.3f}] | "
        f"{fit['a']:.3f} | {fit['r2']:.3f} | {bend} | {speeds} ({fit['points']}) | "
        f"{ok}/{len(cells)} |"
    )
    if fit["b_low"] <= HUMAN_EXPONENT <= fit["b_high"]:
        verdict = f"the human exponent {HUMAN_EXPONENT} is inside its 95 % interval"
    elif fit["b_low"] > HUMAN_EXPONENT:
        verdict = f"it lengthens its steps faster with speed than people do ({HUMAN_EXPONENT})"
    else:
        verdict = f"it lengthens its steps more slowly with speed than people do ({HUMAN_EXPONENT})"
    middle = float(np.sqrt(min(fit["speeds"]) * max(fit["speeds"])))
    step = fit["a"] * middle ** fit["b"]
    line = (
        f"{model}, {objective}: step = {fit['a']:.3f} v^{fit['b']:.3f} over {speeds} m/s "
        f"(at {middle:.2f} m/s a step of {step:.2f} m in {step / middle:.2f} s); "
        f"{verdict}{at_edge}."
    )
    return row, line


def _edges(doc: dict, cost_name: str) -> list[str]:
    """Per iso-speed line whose least cost is at an end of the grid: which end."""
    from pinbiped.atlas import _grid, optimal_steps

    periods, steps = np.array(doc["periods"]), np.array(doc["step_lengths"])
    edges: list[str] = []
    optimal_steps(periods, steps, _grid(doc["cells"], cost_name, periods, steps), edges=edges)
    return edges


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="folder of ATLAS.md")
    parser.add_argument("--grid", type=int, default=12, help="periods and step lengths (12)")
    parser.add_argument("--models", default=",".join(MODELS))
    parser.add_argument("--objectives", default=",".join(OBJECTIVES))
    parser.add_argument(
        "--pairs", help="MODEL:OBJECTIVE,... instead of every model with every objective"
    )
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument(
        "--results", type=Path, default=ROOT / "results" / "atlas", help="the atlases' folder"
    )
    parser.add_argument(
        "--reuse",
        action="store_true",
        help="use the atlases of an earlier run in --results that hold the same grid",
    )
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    rows, lines, docs = [], [], {}
    pairs = (
        [tuple(p.split(":")) for p in args.pairs.split(",")]
        if args.pairs
        else [(m, o) for m in args.models.split(",") for o in args.objectives.split(",")]
    )
    for model, objective in pairs:
        doc, _ = run(model, objective, args.grid, args.workers, args.reuse, args.results)
        docs[model, objective] = doc
        row, line = _row(model, objective, doc)
        rows.append(row)
        lines.append(line)
        print(line, flush=True)
        if (model, objective) == ("table1", "torque"):
            out = args.results / "table1_torque"
            for name in ("maps", "power_law"):
                shutil.copy(out / f"atlas_{name}.png", args.out / f"atlas_table1_{name}.png")
    text = TEMPLATE.format(
        argv=" ".join(sys.argv[1:]),
        reused=(
            ", from the atlases that earlier runs of it (the same grid) left in --results"
            if args.reuse
            else ""
        ),
        grid=args.grid,
        header=HEADER,
        rows="\n".join(rows),
        lines="\n".join(f"- {line}" for line in lines),
        human=HUMAN_EXPONENT,
        objectives=", ".join(f"{m} {o}" for m, o in pairs),
        agree=_agreement(docs),
    )
    (args.out / "ATLAS.md").write_text(text, encoding="utf-8")
    print(f"wrote {args.out / 'ATLAS.md'}")


COLUMNS = (
    "model", "objective", "exponent b [95 %]", "a [m]", "R²", "curvature c [95 %]",
    "local exponent, slow to fast", "speeds [m/s] (points)", "converged",
)  # fmt: skip
HEADER = f"| {' | '.join(COLUMNS)} |\n|{'---|' * len(COLUMNS)}"

TEMPLATE = """# The gait atlas: which step length the models choose at each speed

Generated by `python examples/atlas_report.py {argv}`{reused} (each atlas by
`python -m pinbiped.atlas`, see the README's "Gait atlas"). For each model and objective an
atlas of {grid} x {grid} periods and step lengths; at each walking speed v the step length of
least cost along the iso-speed line step = v T (the minimised objective per distance: J per
distance for the torque objective, the cost of transport for work and cost of transport),
where that least is inside the grid; then the power law step = a v^b fitted in log-log, with
the 95 % interval of b (Student's t), R² and the speeds it covers (and how many). Whether the
relation bends: the fit ln step = ln a + b ln v + c (ln v)² gives the curvature c (95 %
interval; c < 0 is an exponent that falls as the speed rises) and the local exponent
d ln step / d ln v = b + 2 c ln v at the slowest and the fastest of those speeds.

{header}
{rows}

Atlases in this run: {objectives}. (The time an atlas takes: the README's "Gait atlas".)

{lines}

## People and other models

- **People.** Step length ∝ v^{human}: Grieve (1968), "Gait patterns and the speed of
  walking", Biomedical Engineering 3:119-122, as Kuo's group quotes it ("the human preferred
  step length relationship s = v^0.42 (Grieve, 1968)", Carlisle & Kuo 2023, eLife,
  doi 10.7554/eLife.81939; we could not read Grieve's paper itself); equivalently step
  frequency ∝ v^0.58 (Grieve & Gear 1966, as quoted in Eur. J. Appl. Physiol.,
  doi 10.1007/s00421-003-0906-3). Kuo's group has since used an exponent of 0.54 (from
  Collins & Kuo 2013, in their DynLoco code), and a treadmill study found step length
  about proportional to the square root of speed (J-STAGE, ahs1983 3(4):291): the human
  exponent is 0.42-0.54 depending on the data.
- **Kuo (2001)**, "A simple model of bipedal walking predicts the preferred speed-step length
  relationship", J. Biomech. Eng. 123:264-269 (abstract): a powered passive-dynamic walker
  whose cost is a push-off at toe-off plus a cost of forcing the swing leg; a force divided
  by its duration predicts the human relation much better than the mechanical work of
  swinging the leg.
- **Trajectory-optimised bipeds.** Hardt et al. (TU Darmstadt, a 2000 Heidelberg
  report, sim.informatik.tu-darmstadt.de/publ/download/2000-heidelberg; minimum-energy
  periodic gaits of a biped without feet, by optimal control): "the optimal size of the step
  increases with increasing average forward velocity; all cases yield a roughly linear
  relationship" (exponent 1), and their globally optimal walk, at 12 m/min (0.2 m/s), has
  "a much smaller step size of 0.1m than the 0.75m witnessed in humans".
- **This model** has no impulsive push-off (the touchdown is a passive, perfectly inelastic
  collision; the stance ankle's torque u1 acts only during the swing), no foot (a point
  contact), and its cost is the integral of the squared joint torques (or the joints'
  absolute work). An exponent near 0.42-0.54 is agreement with people; one near 1, with the
  other optimised bipeds. Likely reasons: a cost of squared torques penalises the fast,
  large swing that long steps at high speed need, as Kuo's force/time cost does; and without
  a push-off the energy the collision takes, which grows steeply with step length (at a
  fixed step frequency the collision work rate grows as step length⁴: Donelan, Kram & Kuo
  2002, J. Exp. Biol. 205:3717), is put back by the joints during the swing. The fit's R²,
  the curvature c and the points of `atlas_table1_power_law.png` show how well a single
  power law describes the model's choice over the speeds the grid covers, and where the
  grid's edges (not the model) end it.
- **Where it agrees and where it does not.** The exponent is the shape of the relation;
  its scale is another matter. Compare the step and period quoted for each model above, at
  the middle of its speed range, with people's (Hardt et al.'s 0.75 m): the human models
  take short steps at a high step rate, as Hardt et al.'s optimised biped did. Without a
  push-off every step's collision costs energy that grows steeply with step length, so the
  optimum trades longer steps for more of them; Table 1's legs, with ten times the rods'
  inertias, swing slowly instead: their least lies near the legs' own swing period (the
  period quoted above), which is why their grid reaches 1.7 s. People push off with the
  trailing leg just before the collision, which makes the collision's loss smaller (the
  mechanism of Kuo 2001's model and of Donelan, Kram & Kuo 2002's measurements): a model
  without it can match the exponent and still not the step length.
- **Work and cost of transport.** Per cell the two objectives differ by a constant factor,
  m g times the distance, so they are one problem with the same optima; the solver's path
  still differs slightly between the two, and where the problem is multi-modal it may end
  on another optimum. {agree}

![Table 1, torque objective: J per distance and CoT over speed and step](atlas_table1_maps.png)

![Table 1, torque objective: optimal step length against speed](atlas_table1_power_law.png)
"""


if __name__ == "__main__":
    main()
