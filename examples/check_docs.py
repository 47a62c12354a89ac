"""The numbers README.md and docs/ quote from runs, checked against fresh runs or rewritten.

    python examples/check_docs.py --check           # exit 1 listing every number that is off
    python examples/check_docs.py --write           # rewrite them from fresh runs
    python examples/check_docs.py --check --only human,bolt
    python examples/check_docs.py --check --tables  # also the benchmarks' tables (1-2 hours)
    python examples/check_docs.py --write --tables --seconds --only peer,peer-summary

Four kinds of quotes are covered (``reproduction``: docs/REPRODUCTION.md, which
``examples/reproduce_paper.py`` writes whole, compared line by line with a fresh
run as an output block is):

* output blocks: a fenced block starting with ``$ python -m pinbiped...`` is the
  command's output. The fresh output must match it line by line, its text
  exactly and each number to a relative 1e-6 (absolute 1e-7 for the numbers at
  rounding level: violations, residuals); solver seconds are not compared
  (they depend on the machine).
* numbers in the prose: each :class:`Quote` is a template of the doc's text
  with fields (``J = {J:.7f}``) filled by a computation here; a number agrees
  if it prints the same or lies within the quote's relative tolerance (0 for
  counts: iterations are deterministic).

* benchmark tables (with ``--tables``): a block between ``<!-- table: NAME -->``
  and ``<!-- /table -->`` is the table that a script in ``benchmarks/`` prints
  with the same header, or its summary lines (from the one with the same
  ``key:`` to the next blank line); every cell and line must agree as in an
  output block, except the columns of seconds and the numbers of the summary
  lines starting with ``time``, which are not compared.

Times are not checked (they depend on the machine and its load): the docs quote
them as measured, with the machine named.
"""

from __future__ import annotations

import pinbiped  # noqa: F401  (before NumPy: one BLAS thread, as the CLI and the tests run)

# isort: split
import argparse
import functools
import json
import os
import re
import subprocess
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from string import Formatter

import numpy as np

from pinbiped import Biped, GaitOptions, GaitProblem, shipped_urdf, solve_problem
from pinbiped.adjustments import Tolerances
from pinbiped.robots import robot_table, robots_dir
from pinbiped.simulate import confirm_plan
from pinbiped.solver import solve_best
from pinbiped.urdf import biped_urdf

ROOT = Path(__file__).resolve().parents[1]
NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:e[-+]?\d+)?"
BLOCK_RTOL, BLOCK_ATOL = 1e-6, 1e-7
SECONDS = re.compile(r"(\d+ iterations, )(" + NUMBER + r")( s)")  # solver time: not compared


@dataclass(frozen=True)
class Quote:
    """Text of ``doc`` with ``{field:format}`` placeholders for computed numbers."""

    doc: str
    template: str
    rtol: float = 1e-6
    atol: float = 0.0  # for numbers at rounding level (residuals, errors ~1e-11)


@dataclass(frozen=True)
class Source:
    """A computation and the quotes it fills."""

    name: str
    compute: Callable[[], dict[str, float]]
    quotes: tuple[Quote, ...]


@dataclass(frozen=True)
class Block:
    """A command whose output ``doc`` shows in a fenced block, run in a scratch folder."""

    name: str
    doc: str
    command: str


# -- computations -----------------------------------------------------------------------


def _solve(biped: Biped, **options: object) -> tuple[GaitProblem, object]:
    problem = GaitProblem(biped, GaitOptions(**options))  # type: ignore[arg-type]
    return problem, solve_problem(problem)


def _table1() -> Biped:
    return Biped.from_urdf(shipped_urdf())


def segments() -> dict[str, float]:
    biped = _table1()
    return {f"J{m}": _solve(biped, segments=m)[1].J for m in (1, 2, 4)}  # type: ignore[attr-defined]


def free_period() -> dict[str, float]:
    out: dict[str, float] = {}
    for key, model in (("t", "biped4"), ("r", "biped4_rod")):
        biped = Biped.from_urdf(shipped_urdf(model))
        _, sol = _solve(biped, period_bounds=(0.3, 1.5))
        out |= {f"{key}T": sol.problem.options.period, f"{key}J": sol.J}  # type: ignore[attr-defined]
        out[f"{key}its"] = sol.info.iterations  # type: ignore[attr-defined]
    out["rJ08"] = _solve(Biped.from_urdf(shipped_urdf("biped4_rod")), period=0.8)[1].J  # type: ignore[attr-defined]
    return out


def work() -> dict[str, float]:
    biped, out = _table1(), {}
    for key, options in (
        ("w", {"objective": "work"}),
        ("c", {"objective": "cot"}),
        ("s", {"objective": "work", "lock_knee": "stance"}),
        ("s0", {"lock_knee": "stance"}),
    ):
        problem, sol = _solve(biped, **options)
        out |= {f"{key}obj": problem.objective(sol.x), f"{key}J": sol.J}  # type: ignore[attr-defined]
        out[f"{key}work"] = sol.gait(str(shipped_urdf())).problem.get("mechanical_work", np.nan)  # type: ignore[attr-defined]
        out[f"{key}its"] = sol.info.iterations  # type: ignore[attr-defined]
    out["J0"] = _solve(biped)[1].J  # type: ignore[attr-defined]
    return out


def free_torque() -> dict[str, float]:
    """The rods with a free stance-ankle torque: the default solve against the guess's."""
    problem, sol = _solve(Biped.from_urdf(shipped_urdf("biped4_rod")), weights=(0, 1, 1, 1))
    guess = solve_problem(problem, problem.initial_guess())
    return {"zratio": guess.J / sol.J}  # type: ignore[attr-defined]


def restarts() -> dict[str, float]:
    """Five starts (``solve_best``'s default and 4 more) at T = 0.5, 0.6 s x free, stance:
    how many converge, end below the default's J, agree with it (to 1e-9) and how far, and
    how far above it the others end."""
    biped = _table1()
    change: list[float] = []  # relative change of J from the default's
    converged = cases = 0
    for period in (0.5, 0.6):
        for lock in ("none", "stance"):
            problem = GaitProblem(biped, GaitOptions(period=period, lock_knee=lock))
            _, report = solve_best(problem, str(shipped_urdf()), restarts=4)
            converged += sum(ok for _, _, ok in report)
            cases += 1
            j0 = report[0][1]
            change += [(j - j0) / j0 for _, j, _ in report[1:]]
    same = [abs(c) for c in change if abs(c) <= 1e-9]
    others = [c for c in change if abs(c) > 1e-9]
    return {
        "converged": converged,
        "below": sum(c < -1e-9 for c in change),
        "agree": cases + len(same),  # each case's default start agrees with itself
        "worst": max(same),
        "others": len(others),
        "higher": 100 * max(others, default=0.0),
    }


def free_restarts() -> dict[str, float]:
    """Table 1, period free in 0.3-1.2 s: the default start, the initial guess, ``--restarts 2``."""
    problem = GaitProblem(_table1(), GaitOptions(period_bounds=(0.3, 1.2)))
    default = solve_problem(problem)
    guess = solve_problem(problem, problem.initial_guess())
    best, _ = solve_best(problem, str(shipped_urdf()), restarts=2)
    return {
        "dJ": default.J,
        "dT": default.problem.options.period,
        "gJ": guess.J,
        "gT": guess.problem.options.period,
        "rJ": best.J,
        "rT": best.problem.options.period,
    }


def rounded_pi() -> dict[str, float]:
    """The shipped URDF with π rounded: the hip axis' tilt, and J (knees free) against exact."""
    xml = Path(shipped_urdf()).read_text()
    out: dict[str, float] = {}
    for digits, pi in ((6, "3.14159"), (5, "3.1416"), (4, "3.142")):
        rounded = xml.replace("3.141592653589793", pi)
        biped = Biped(rounded, tolerances=Tolerances(axis=1e-2))
        out[f"a{digits}"] = biped.adjustments[0].amount
    exact = _solve(Biped(xml))[1].J  # type: ignore[attr-defined]
    six = _solve(Biped(xml.replace("3.141592653589793", "3.14159")))[1].J  # type: ignore[attr-defined]
    out["bound"] = 10.0 ** np.ceil(np.log10(max(abs(six - exact) / exact, 1e-16)))
    return out


def _lowest_toe(problem: GaitProblem, x: np.ndarray, samples: int = 2001) -> float:
    """The plan's lowest swing-toe height above the (level) ground inside the step [m]."""
    t = np.linspace(0.0, problem.options.period, samples)[1:-1]
    q = problem.joint_trajectory(t, x)
    return min(float(problem.biped.toe(problem.biped.to_absolute(qi))[1]) for qi in q)


def benchmark() -> dict[str, float]:
    """README's "Results on the benchmark": J and iterations, Table 1 and the rods."""
    out: dict[str, float] = {}
    biped = _table1()
    dips = []
    for period in (0.5, 0.6, 0.7, 0.8):
        for lock in ("none", "stance"):
            problem, sol = _solve(biped, period=period, lock_knee=lock)
            if lock == "stance":
                dips.append(-_lowest_toe(problem, sol.x))  # type: ignore[attr-defined]
            key = f"{round(10 * period)}{lock}"  # no "." in a field name
            out[f"J{key}"] = sol.J  # type: ignore[attr-defined]
            out[f"its{key}"] = sol.info.iterations  # type: ignore[attr-defined]
    rods = Biped.from_urdf(shipped_urdf("biped4_rod"))
    for lock in ("none", "stance"):
        problem, sol = _solve(rods, lock_knee=lock)
        out[f"rJ{lock}"], out[f"rits{lock}"] = sol.J, sol.info.iterations  # type: ignore[attr-defined]
        if lock == "none":
            dips.append(-_lowest_toe(problem, sol.x))  # type: ignore[attr-defined]
    out["dip_um"] = 1e6 * max(dips)
    return out


def compass() -> dict[str, float]:
    """docs/PASSIVE.md's "The passive gait as an optimiser input"."""
    from pinbiped.passive import compass_gait_table
    from pinbiped.shooting import find_cycle, passive_walker, symmetric_guess

    biped, slope = Biped(biped_urdf(compass_gait_table())), float(np.radians(3.0))
    walker = passive_walker(biped, slope)
    cycle = find_cycle(walker, symmetric_guess(walker, 0.22, 1.0))
    common = {"slope": slope, "lock_knee": "both", "clearance": False}
    common["step_length"] = cycle.step_length
    out: dict[str, float] = {}
    for m in (1, 2, 4, 8):
        _, sol = _solve(biped, period=cycle.period, segments=m, **common)
        start = sol.problem.knots(sol.x)[0]  # type: ignore[attr-defined]
        out[f"J{m}"] = sol.J  # type: ignore[attr-defined]
        out[f"e{m}"] = float(np.abs(start[1] - cycle.state[4:]).max())
        out[f"its{m}"] = sol.info.iterations  # type: ignore[attr-defined]
    for m in (4, 1):
        _, sol = _solve(biped, period=0.6, period_bounds=(0.4, 1.2), segments=m, **common)
        out[f"T{m}"], out[f"TJ{m}"] = sol.problem.options.period, sol.J  # type: ignore[attr-defined]
        out[f"Tits{m}"] = sol.info.iterations  # type: ignore[attr-defined]
    fixed = [out[f"its{m}"] for m in (1, 2, 4, 8)]
    out["imin"], out["imax"] = min(fixed), max(fixed)
    out["Tshoot"] = cycle.period
    out["Trel"] = abs(out["T4"] - cycle.period) / cycle.period
    return out


def compass_cycle() -> dict[str, float]:
    """docs/PASSIVE.md's compass gait: ``python -m pinbiped.passive --model compass`` (its
    passive.json), in the literature's convention at g = 9.8, and the clearance modes."""
    from pinbiped.passive import compass_gait_table
    from pinbiped.shooting import passive_walker

    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "pinbiped.passive", "--model", "compass", "--out", "c"]
        subprocess.run([*cmd, "--quiet"], cwd=tmp, check=True, timeout=600)
        doc = json.loads((Path(tmp) / "c" / "passive.json").read_text())
    theta, dtheta = (np.array(doc["fixed_point"][k]) for k in ("theta", "dtheta"))
    rate = np.sqrt(9.8 / 9.81)  # a passive gait of point masses rescales its time with g
    eig = [complex(*e) for e in doc["return_map"]["eigenvalues"]]
    other = sorted((abs(complex(*e)) for e in doc["other_cycles"][0]["eigenvalues"]), reverse=True)
    out = {
        "ths": -theta[0],
        "thns": -(theta[2] - np.pi),
        "dths": -dtheta[0] * rate,
        "dthns": -dtheta[2] * rate,
        "T": doc["period"],
        "T98": doc["period"] / rate,
        "step": doc["step_length"],
        "speed": doc["speed"],
        "loss": doc["impact"]["kinetic_energy_loss"],
        "re": eig[0].real,
        "im": abs(eig[0].imag),
        "third": eig[2].real,
        "rho": doc["return_map"]["spectral_radius"],
        "fd": doc["return_map"]["eigenvalue_agreement"],
        "T2": doc["other_cycles"][0]["period"],
        "step2": doc["other_cycles"][0]["step_length"],
        "e21": other[0],
        "e22": other[1],
        "e23": other[2],
    }
    biped, slope = Biped(biped_urdf(compass_gait_table())), doc["slope"]
    for mode in ("on", "off"):
        walker = passive_walker(biped, slope, "both", mode)
        step = walker.step(walker.joint_state(np.concatenate([theta, dtheta])), samples=201)
        if mode == "on":
            out["fall"] = step.duration
        else:
            toes = np.array([biped.toe(th) for th in step.theta])
            out["sink_mm"] = -1e3 * float(np.min(toes[:, 1] + np.tan(slope) * toes[:, 0]))
    return out


BETAS = ("1e-2", "1e-3", "1e-4", "1e-5", "1e-6")


def simplest() -> dict[str, float]:
    """docs/PASSIVE.md's simplest-walker tables: ``python -m pinbiped.passive --model simplest
    --beta B`` per β, in the variables of Garcia et al. (θ = γ - θ1, θ' = -θ1'/sqrt(g),
    τ = T sqrt(g/l), l = 1 m), against the β = 0 reference of tests/test_passive.py."""
    sys.path.insert(0, str(ROOT))
    try:
        from tests.test_passive import garcia_reference
    finally:
        sys.path.pop(0)
    fixed0, tau0, eig0 = garcia_reference()
    lam0 = eig0[np.argmax(eig0.imag)]
    g = 9.81
    out: dict[str, float] = {"th0": fixed0[0], "dth0": fixed0[1], "tau0": tau0}
    out |= {"re0": lam0.real, "im0": lam0.imag}
    with tempfile.TemporaryDirectory() as tmp:
        for b in BETAS:
            cmd = [sys.executable, "-m", "pinbiped.passive", "--model", "simplest"]
            subprocess.run([*cmd, "--beta", b, "--out", b, "--quiet"], cwd=tmp, check=True)
            doc = json.loads((Path(tmp) / b / "passive.json").read_text())
            gamma, fixed, rm = doc["slope"], doc["fixed_point"], doc["return_map"]
            k = b.replace("-", "m")  # a field name: 1em4
            out[f"th{k}"] = gamma - fixed["theta"][0]
            out[f"dth{k}"] = -fixed["dtheta"][0] / np.sqrt(g)
            out[f"tau{k}"] = doc["period_dimensionless"]
            lam = max((complex(*e) for e in rm["eigenvalues"]), key=lambda e: e.imag)
            out[f"re{k}"], out[f"im{k}"] = lam.real, lam.imag
            out[f"dist{k}"] = abs(lam - lam0)
            out[f"fd{k}"] = rm["eigenvalue_agreement"]
            short = doc["other_cycles"][0]
            out[f"sth{k}"] = gamma - short["fixed_point"]["theta"][0]
            out[f"sdth{k}"] = -short["fixed_point"]["dtheta"][0] / np.sqrt(g)
            out[f"stau{k}"] = short["period"] * np.sqrt(g)
            big = sorted((abs(complex(*e)) for e in short["eigenvalues"]), reverse=True)
            out[f"se1{k}"], out[f"se2{k}"] = big[0], big[1]
            sizes = sorted(abs(complex(*e)) for e in rm["eigenvalues"])
            out[f"zero{k}"], out[f"cube{k}"] = sizes[0], sizes[1]
            if b == "1e-4":
                out |= {"T4": doc["period"], "step4": doc["step_length"]}
                out |= {"rho4": rm["spectral_radius"]}
    garcia_theta, garcia_rate = 0.20031090049483, -0.19983247291764  # [4], quoted in the doc
    out["gth"] = abs(out["th1em6"] - garcia_theta)
    out["gdth"] = abs(out["dth1em6"] - garcia_rate)
    out["gre"] = abs(out["re0"] - -0.19120868949940)  # [4]'s eigenvalue, quoted in the doc
    out["gim"] = abs(out["im0"] - 0.55633363687106)
    out["zero"] = max(out[f"zero{b.replace('-', 'm')}"] for b in BETAS)
    out["fd_big"] = max(out[f"fd{b.replace('-', 'm')}"] for b in BETAS[:3])
    out["fd_small"] = max(out[f"fd{b.replace('-', 'm')}"] for b in BETAS[3:])
    return out


def _simplest_quotes() -> tuple[Quote, ...]:
    rows = [
        Quote(
            "docs/PASSIVE.md",
            f"| {b} | {{th{k}:.8f}} | {{dth{k}:.8f}} | {{tau{k}:.6f}} | {{re{k}:.6f}} ± "
            f"{{im{k}:.6f}}i | {{dist{k}:.1e}} | {{fd{k}:.1e}} |",
        )
        for b in BETAS
        for k in [b.replace("-", "m")]
    ]
    rows += [
        Quote(
            "docs/PASSIVE.md",
            f"| {b} | {{sth{k}:.8f}} | {{sdth{k}:.8f}} | {{stau{k}:.6f}} | {{se1{k}:.5f}}, "
            f"{{se2{k}:.5f}}, 0, 0 |",
        )
        for b in ("1e-4", "1e-6")
        for k in [b.replace("-", "m")]
    ]
    rows += [
        Quote(
            "docs/PASSIVE.md",
            "| β = 0, Garcia's equations integrated here | {th0:.8f} | {dth0:.8f} | {tau0:.6f} | "
            "{re0:.6f} ± {im0:.6f}i | | |",
        ),
        Quote("docs/PASSIVE.md", "One eigenvalue is zero (to {zero:.0e}: the touchdown surface)"),
        Quote(
            "docs/PASSIVE.md",
            "At β = 1e-6 the fixed point matches Garcia et al.'s to {gth:.1e} and\n  {gdth:.0e}",
        ),
        Quote(
            "docs/PASSIVE.md",
            "those differ by {gre:.1e} (real part) and\n  {gim:.1e} (imaginary part)",
        ),
        Quote("docs/PASSIVE.md", "differs from the {se11em6:.4f} here"),
        Quote(
            "docs/PASSIVE.md",
            "vanishes as β³ ({cube1em2:.1e}, {cube1em3:.1e}, {cube1em4:.1e} at β = 1e-2, 1e-3, "
            "1e-4)",
        ),
        Quote(
            "docs/PASSIVE.md",
            "The two linearisations agree to {fd_big:.1e} for β ≥ 1e-4 and only to "
            "{fd_small:.0e} below",
        ),
        Quote(
            "docs/PASSIVE.md",
            "period\n{T4:.4f} s (τ = {tau1em4:.4f}), step {step4:.4f} m, spectral radius "
            "{rho4:.4f}.",
        ),
    ]
    return tuple(rows)


def _robot(
    robot: str, trunk: str, restarts: int = 0, guess: bool = False, **options: object
) -> dict[str, float]:
    """The default solve of a reduced robot; with ``restarts``, how many of the starts of
    ``solve_best`` end at the best J (to 1e-8) and that J; with ``guess``, the J of the solve
    from the initial guess alone."""
    table = robot_table(robot, trunk)
    urdf = Path(tempfile.mkdtemp()) / f"{table.name}.urdf"
    urdf.write_text(biped_urdf(table))
    biped = Biped.from_urdf(urdf)
    problem, sol = _solve(biped, **options)
    v = confirm_plan(problem, sol.x)  # type: ignore[attr-defined]
    out: dict[str, float] = {}
    if restarts:
        best, report = solve_best(problem, str(urdf), restarts)
        out["best"] = best.J
        out["found"] = sum(ok and abs(j - best.objective) <= 1e-8 * j for _, j, ok in report)
        out["starts"] = len(report)
    if guess:
        out["guess"] = solve_problem(problem, problem.initial_guess()).J
    return out | {
        "leg": table.thigh.length + table.shank.length,
        "legs_kg": 2 * (table.thigh.mass + table.shank.mass),
        "J": sol.J,  # type: ignore[attr-defined]
        "its": sol.info.iterations,  # type: ignore[attr-defined]
        "hip": table.hip_mass,
        "dip_mm": -1e3 * _lowest_toe(problem, sol.x),  # type: ignore[attr-defined]
        "late": v["touchdown_time_error"] or np.nan,
        "early": -(v["touchdown_time_error"] or np.nan),
        "drift": v["forward_max_angle_error"],
        "low_mm": 1e3 * v["forward_min_toe_height"],
    }


def human() -> dict[str, float]:
    drop = _robot("human", "drop", restarts=8, period=0.55, step_length=0.6)
    lump = _robot("human", "lump", restarts=2, guess=True, period=0.55, step_length=0.6)
    return {f"d{k}": v for k, v in drop.items()} | {f"l{k}": v for k, v in lump.items()}


def bolt() -> dict[str, float]:
    drop, lump = _robot("bolt", "drop"), _robot("bolt", "lump")
    return {f"d{k}": v for k, v in drop.items()} | {f"l{k}": v for k, v in lump.items()}


def _simulate(where: Path, *args: str) -> dict:  # type: ignore[type-arg]
    """walk.json of ``python -m pinbiped.simulate results/gait.json ARGS`` in ``where``."""
    cmd = [sys.executable, "-m", "pinbiped.simulate", "results/gait.json", *args, "--quiet"]
    subprocess.run([*cmd, "--out", "walk"], cwd=where, timeout=600, check=False)
    return json.loads((where / "walk" / "walk.json").read_text())  # type: ignore[no-any-return]


_KERNEL_SOLVE = (
    "from pinbiped import Biped, GaitOptions, GaitProblem, shipped_urdf, solve_problem;"
    "p = GaitProblem(Biped.from_urdf(shipped_urdf('biped4_rod')), GaitOptions(period=0.65));"
    "s = solve_problem(p, p.initial_guess()); print(s.info.iterations, s.J.hex())"
)


def kernels() -> dict[str, float]:
    """README's BLAS kernels: the rods at 0.65 s from the guess with each of three kernels
    (fresh processes; ``OPENBLAS_CORETYPE`` set, as pinbiped leaves a set one): iterations,
    and the largest relative difference of J."""
    counts, costs = {}, []
    for kernel in ("Haswell", "Sandybridge", "Prescott"):
        env = {**os.environ, "OPENBLAS_CORETYPE": kernel}
        done = subprocess.run(
            [sys.executable, "-c", _KERNEL_SOLVE], env=env, capture_output=True, text=True,
            timeout=600, check=True,
        )  # fmt: skip
        iterations, cost = done.stdout.split()[-2:]
        counts[kernel.lower()] = float(iterations)
        costs.append(float.fromhex(cost))
    return counts | {"spread": (max(costs) - min(costs)) / min(costs)}


def walks() -> dict[str, float]:
    """README's "Walking many steps": the benchmark gait walked open loop and with feedback."""
    with tempfile.TemporaryDirectory() as tmp:
        where = Path(tmp)
        cmd = [sys.executable, "-m", "pinbiped.optimize", "--quiet"]
        subprocess.run(cmd, cwd=where, timeout=600, check=True)
        ff = _simulate(where, "--steps", "50", "--control", "feedforward")
        fb = _simulate(
            where, "--steps", "50", "--control", "feedback", "--perturb", "0.2,-0.1,0.1,0.3"
        )
    return {
        "ff_radius": ff["return_map"]["spectral_radius"],
        "ff_fell": ff["fell"]["step"],
        "ff_steps": ff["steps_completed"],
        "ff_distance": ff["distance_walked"],
        "fb_steps": fb["steps_completed"],
        "fb_cycle": fb["steps"][-1]["distance_to_cycle"],
        "fb_radius": fb["return_map"]["spectral_radius"],
    }


SOURCES = (
    Source(
        "segments",
        segments,
        (Quote("README.md", "Table 1: J = {J1:.7f}, {J2:.7f}, {J4:.7f} for M = 1, 2, 4"),),
    ),
    Source(
        "free",
        free_period,
        (
            Quote("README.md", "knees free: T = {tT:.4f} s, J = {tJ:.6f} ({tits:d} iterations)"),
            Quote(
                "README.md",
                "rods: T = {rT:.4f} s, J = {rJ:.7f} (below J(0.8 s) = {rJ08:.4f}; {rits:d} "
                "iterations)",
            ),
        ),
    ),
    Source(
        "work",
        work,
        (
            Quote("README.md", "work {wobj:.7f} J ({wits:d} iterations; J of"),
            Quote("README.md", "(`mechanical work = {wwork:.10f} J\n  (minimised)`)"),
            Quote("README.md", "Eq. (7) {wJ:.3f} against {J0:.3f} for the torque optimum)"),
            Quote("README.md", "cost of transport\n  {cobj:.8f} ({cits:d} iterations)"),
            Quote(
                "README.md",
                "work {sobj:.7f} J ({sits:d}\n  iterations; J {sJ:.3f} against {s0J:.3f})",
            ),
        ),
    ),
    Source(
        "free-torque",
        free_torque,
        (
            Quote(
                "README.md",
                "the rods' J with weights 0 1 1 1 is {zratio:.1f} times below the guess's",
            ),
        ),
    ),
    Source(
        "human",
        human,
        (
            Quote(
                "README.md", "toe dips {ddip_mm:.2f} mm below the ground between the check times"
            ),
            Quote("README.md", "simulation touches down {dearly:.2f} s early"),
            Quote("README.md", "With the trunk lumped ({lhip:.1f} kg at the hip) J = {lJ:.6f}"),
            Quote("README.md", "({lits:d} iterations, the continuation below included)"),
            Quote("README.md", "`--restarts 8` finds it from {dfound:d} of {dstarts:d} starts"),
            Quote("README.md", "from the initial guess alone the solve ends at\nJ = {lguess:.6f}"),
            Quote("README.md", "`--restarts 2` finds J = {lbest:.6f}"),
        ),
    ),
    Source(
        "bolt",
        bolt,
        (
            Quote("README.md", "converges to J = {dJ:.8f}\n({dits:d} iterations;"),
            Quote("README.md", "Bolt (legs {dleg:.2f} m long,\n{dlegs_kg:.2f} kg together)"),
            Quote("README.md", "touches down at T to {dlate:.0e} s)", atol=1e-9),
            Quote(
                "README.md",
                "the trunk lumped to J = {lJ:.8f} ({lits:d} iterations; the forward simulation\n"
                "drifts to {ldrift:.1e} rad and touches down {llate:.1e} s late, the swing toe "
                "staying\n{llow_mm:.2f} mm above the ground before)",
            ),
        ),
    ),
)

_KNEES = {"none": "free", "stance": "stance locked"}
_TABLE = [
    Quote("README.md", f"| {p / 10} | {_KNEES[lock]} | {{J{p}{lock}:.8f}} | {{its{p}{lock}:d}} |")
    for p in (5, 6, 7, 8)
    for lock in ("none", "stance")
]
_RODS = Quote(
    "README.md",
    "J = {rJnone:.8f} with knees free ({ritsnone:d}\niterations), J = "
    "{rJstance:.8f} with the stance knee locked ({ritsstance:d} iterations)",
)
SOURCES += (
    Source("simplest", simplest, _simplest_quotes()),
    Source(
        "rounded-pi",
        rounded_pi,
        (
            Quote(
                "README.md",
                '`rpy="3.14159 0 3.14159"` for the hip tilts its axis by {a6:.1e} rad and π\n'
                "written `3.1416` by {a5:.1e} rad",
            ),
            Quote("README.md", "axis turned onto the common axis ({a6:.1e} rad)`"),
            Quote("README.md", "refuses `3.142` ({a4:.1e} rad)"),
            Quote("README.md", "to the same J (within {bound:.0e} relative for π to 6 digits"),
        ),
    ),
    Source(
        "free-restarts",
        free_restarts,
        (
            Quote(
                "README.md",
                "free in 0.3-1.2 s ends at J = {dJ:.6f}\n(T = {dT:.4f} s), as `--restarts 2` does "
                "(J = {rJ:.6f}, T = {rT:.4f} s); from the\ninitial guess alone it ends at "
                "J = {gJ:.6f} (T = {gT:.4f} s)",
            ),
        ),
    ),
    Source(
        "restarts",
        restarts,
        (
            Quote(
                "README.md",
                "knees free and stance knee locked: all {converged:d} converge, {below:d} below\n"
                "the default start's J; {agree:d} agree with it to {worst:.0e} relative or better, "
                "and\n{others:d} ends {higher:.1f} % higher (another local optimum).",
            ),
        ),
    ),
)
_DIP = Quote("README.md", "dips up to {dip_um:.0f} µm below it", rtol=0.05)
SOURCES += (
    Source(
        "compass",
        compass,
        (
            Quote("docs/PASSIVE.md", "| 1 | {J1:.4f} | {e1:.1e} |", rtol=0.0),
            Quote("docs/PASSIVE.md", "| 2 | {J2:.3g} | {e2:.1e} |", rtol=0.0),
            Quote("docs/PASSIVE.md", "| 4 | {J4:.3g} | {e4:.0e} |", rtol=0.0),
            Quote("docs/PASSIVE.md", "| 8 | {J8:.3g} | {e8:.1e} |", rtol=0.0, atol=1e-10),
            Quote(
                "docs/PASSIVE.md",
                "it finds T = {T4:.8f} s against the shooting period {Tshoot:.10f} s\n"
                "(within {Trel:.0e} relative)",
                rtol=0.0,
                atol=3e-8,
            ),
            Quote("docs/PASSIVE.md", "with one segment, T = {T1:.4f} s (J = {TJ1:.3f})"),
            Quote(
                "docs/PASSIVE.md",
                "{imin:d}-{imax:d} iterations at a fixed period and {Tits4:d} with the period free",
            ),
        ),
    ),
    Source(
        "compass-cycle",
        compass_cycle,
        (
            Quote(
                "docs/PASSIVE.md",
                "| here, g = 9.8 | {ths:.6f} | {thns:.6f} | {dths:.6f} | {dthns:.6f} |",
            ),
            Quote(
                "docs/PASSIVE.md",
                "- period {T:.4f} s ({T98:.4f} s at g = 9.8), step length {step:.4f} m along the\n"
                "  slope, {speed:.3f} m/s; the impact loses {loss:.6f} J a step",
            ),
            Quote(
                "docs/PASSIVE.md",
                "eigenvalues (section q1, q3, q1', q3'): {re:.6f} ± {im:.6f}i,\n"
                "  {third:.6f} and 0",
            ),
            Quote("docs/PASSIVE.md", "spectral radius {rho:.4f}:\n  **stable**"),
            Quote("docs/PASSIVE.md", "the finite-difference eigenvalues agree to {fd:.1e};"),
            Quote(
                "docs/PASSIVE.md",
                "gait: period {T2:.4f} s, step {step2:.4f} m,\n"
                "  eigenvalues {e21:.4f}, {e22:.4f}, {e23:.4f}, 0.",
            ),
            Quote("docs/PASSIVE.md", "the toe sinks {sink_mm:.1f} mm\nbelow the slope"),
            Quote("docs/PASSIVE.md", "`on` ends that step at\n{fall:.2f} s as a fall"),
        ),
    ),
    Source("benchmark", benchmark, (*_TABLE, _RODS, _DIP)),
    Source(
        "kernels",
        kernels,
        (
            Quote(
                "README.md",
                "the rods at 0.65 s from the\ninitial guess take {haswell:d} iterations with "
                "the Haswell kernels, {sandybridge:d} with\nSandybridge's, {prescott:d} with "
                "Prescott's, J the same to {spread:.0e})",
            ),
        ),
    ),
    Source(
        "walk",
        walks,
        (
            Quote("README.md", "return-map spectral radius\n  {ff_radius:.1f};"),
            Quote(
                "README.md",
                "falls in step {ff_fell:d}\n  (toe scuff), {ff_steps:d} steps, {ff_distance:.2f} m",
            ),
            Quote(
                "README.md",
                "feedback: {fb_steps:d} of 50 steps from the perturbed start, back on the planned "
                "cycle\n  to {fb_cycle:.0e} after the last impact, spectral radius {fb_radius:.1e}",
            ),
        ),
    ),
)

BLOCKS = (
    Block("default", "README.md", "python -m pinbiped.optimize"),
    Block(
        "human",
        "README.md",
        "python -m pinbiped.optimize --robot human --period 0.55 --step-length 0.6 "
        "--out results/human",
    ),
    Block(
        "passive",
        "docs/PASSIVE.md",
        "python -m pinbiped.passive --model compass --out results/passive_compass",
    ),
)


@dataclass(frozen=True)
class Table:
    """A table (or a summary line) that ``command``, run from the repository root, prints."""

    name: str
    doc: str
    command: str


TABLES = (
    Table("benchmark", "README.md", "python benchmarks/bench_solve.py --runs 5"),
    Table("baseline", "README.md", "python benchmarks/bench_solve.py --runs 1 --baseline"),
    Table("ablation", "README.md", "python benchmarks/bench_ablation.py"),
    Table("ablation-hard", "README.md", "python benchmarks/bench_ablation.py --hard"),
    Table("peer", "README.md", "python benchmarks/bench_peer.py"),
    Table("peer-summary", "README.md", "python benchmarks/bench_peer.py"),
    Table("options", "README.md", "python benchmarks/bench_options.py"),
    Table("steps-once", "README.md", "python benchmarks/bench_steps.py --restarts 0"),
    Table("steps", "README.md", "python benchmarks/bench_steps.py"),
    Table("starts", "README.md", "python benchmarks/bench_starts.py"),
    Table("restarts-lower", "README.md", "python benchmarks/bench_restarts.py"),
    Table("restarts-summary", "README.md", "python benchmarks/bench_restarts.py"),
    Table(
        "paths-lower",
        "README.md",
        "python benchmarks/bench_restarts.py --restarts 0 --row-scales 3,10",
    ),
    Table(
        "paths-summary",
        "README.md",
        "python benchmarks/bench_restarts.py --restarts 0 --row-scales 3,10",
    ),
    Table("overhead", "README.md", "python benchmarks/bench_overhead.py --runs 5"),
    Table("overhead-confirm", "README.md", "python benchmarks/bench_overhead.py --runs 5"),
    Table("physical", "README.md", "python benchmarks/bench_physical.py"),
    Table("atlas", "README.md", "python benchmarks/bench_atlas.py"),
)


@dataclass(frozen=True)
class Snippet:
    """Text between ``<!-- snippet: NAME -->`` and ``<!-- /snippet -->`` that ``compute``
    returns (compared line by line as an output block)."""

    name: str
    doc: str
    compute: Callable[[], str]


def _talos() -> str:
    """The Talos reduction of README's "Your robot's URDF"."""
    from pinbiped.robots import load_robot, reduce_robot
    from pinbiped.urdf import describe

    model = load_robot(robots_dir() / "talos_data" / "robots" / "talos_reduced.urdf")
    legs = [[f"leg_{side}_{k}_joint" for k in (3, 4, 5)] for side in ("left", "right")]
    table = reduce_robot(model, legs[0], legs[1], "lump", name="talos_lump")
    return "```\n" + describe(table) + "\n```\n"


SNIPPETS = (Snippet("talos", "README.md", _talos),)


def _marked(doc: str, kind: str, name: str) -> tuple[int, int] | None:
    """Start and end of the text between ``<!-- KIND: NAME -->`` and ``<!-- /KIND -->``."""
    head = f"<!-- {kind}: {name} -->\n"
    start = doc.find(head)
    if start < 0:
        return None
    body = start + len(head)
    return body, doc.index(f"<!-- /{kind} -->", body)


def _differing_lines(where: str, old: str, new: str) -> list[str]:
    """The lines of ``old`` and ``new`` that do not agree as output lines (and a line count
    that differs), each named with ``where``."""
    old_lines, new_lines = old.splitlines(), new.splitlines()
    problems = [
        f"{where}: doc {a!r}\n    now {b!r}"
        for a, b in zip(old_lines, new_lines, strict=False)
        if not _lines_agree(a, b)
    ]
    if len(old_lines) != len(new_lines):
        problems.append(f"{where}: {len(old_lines)} lines in the doc, {len(new_lines)} now")
    return problems


def check_snippet(doc: str, snippet: Snippet) -> tuple[str, list[str]]:
    """The doc with the snippet rewritten, and the lines that differ."""
    span = _marked(doc, "snippet", snippet.name)
    if span is None:
        return doc, [f"{snippet.doc}: no <!-- snippet: {snippet.name} --> block"]
    body, end = span
    new = snippet.compute()
    problems = _differing_lines(f"{snippet.doc} [{snippet.name}]", doc[body:end], new)
    return (doc[:body] + new + doc[end:] if problems else doc), problems


REPRODUCTION = "docs/REPRODUCTION.md"  # written whole by examples/reproduce_paper.py
_SECONDS_HEADER = re.compile(r"\[s\]|^s |seconds|\bratio\b")  # time columns, not compared


def _pick(output: str, first: str) -> str:
    """The table of ``output`` whose header is ``first``, or the summary lines from the one
    starting as ``first`` does (``key:``) to the next blank line."""
    lines = output.splitlines()
    if first.startswith("|"):
        if first not in lines:
            return ""
        start = lines.index(first)
        more = lambda line: line.startswith("|")  # noqa: E731
    else:
        key = first.split(":")[0] + ":"
        start = next((k for k, line in enumerate(lines) if line.startswith(key)), len(lines))
        more = lambda line: bool(line.strip()) and not line.startswith(("|", "#"))  # noqa: E731
    end = start
    while end < len(lines) and more(lines[end]):
        end += 1
    return "\n".join(lines[start:end])


def _summary_agrees(old: str, new: str) -> bool:
    """Summary lines agree as output lines do; a ``time ...:`` line only in its words."""
    if old.startswith("time ") and new.startswith("time "):
        return re.sub(NUMBER, "#", old) == re.sub(NUMBER, "#", new)
    return _lines_agree(old, new)


def _cells_agree(header: str, old: str, new: str) -> bool:
    names = [c.strip() for c in header.strip("|").split("|")]
    a, b = old.strip("|").split("|"), new.strip("|").split("|")
    if len(a) != len(b):
        return False
    return all(
        _SECONDS_HEADER.search(name) or _lines_agree(x.strip(), y.strip())
        for name, x, y in zip(names, a, b, strict=False)
    )


@functools.cache
def _benchmark_output(command: str) -> str:
    """What ``command`` prints (run once per check, however many blocks quote it)."""
    argv = command.split()
    argv[0] = sys.executable
    return subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, timeout=7200).stdout


def check_table(doc: str, table: Table, force: bool = False) -> tuple[str, list[str]]:
    """The doc with the table block rewritten from a fresh run, and the rows that differ.

    A block whose rows all agree keeps the doc's run (its seconds), unless ``force``: when
    another block of the same command changed, so that a table and its summary lines are
    always of one run.
    """
    span = _marked(doc, "table", table.name)
    if span is None:
        return doc, [f"{table.doc}: no <!-- table: {table.name} --> block"]
    body, end = span
    old = doc[body:end].rstrip("\n")
    new = _pick(_benchmark_output(table.command), old.splitlines()[0])
    if not new:
        return doc, [f"{table.doc} [{table.name}]: `{table.command}` printed no such table"]
    old_rows, new_rows = old.splitlines(), new.splitlines()
    problems = [
        f"{table.doc} [{table.name}]: doc {a!r}\n    now {b!r}"
        for a, b in zip(old_rows, new_rows, strict=False)
        if not (a == b or (a.startswith("|") and _cells_agree(old_rows[0], a, b)))
        and not (not a.startswith("|") and _summary_agrees(a, b))
    ]
    if len(old_rows) != len(new_rows):
        problems.append(f"{table.doc} [{table.name}]: {len(old_rows)} rows, {len(new_rows)} now")
    if not problems and not force:  # keep the doc's run (its seconds): every other cell agrees
        return doc, []
    return doc[:body] + new + "\n" + doc[end:], problems


# -- quotes -----------------------------------------------------------------------------


def _pattern(template: str) -> tuple[re.Pattern[str], list[tuple[str, str]]]:
    """A regex matching the template with any numbers in its fields; the (name, format)s."""
    parts, fields = [], []
    for literal, name, spec, _ in Formatter().parse(template):
        parts.append(re.escape(literal))
        if name is not None:
            parts.append(f"({NUMBER})")
            fields.append((name, spec or ""))
    return re.compile("".join(parts)), fields


def _agrees(text: str, value: float, spec: str, rtol: float, atol: float = 0.0) -> bool:
    """The doc's number prints as the fresh value does, or is within ``rtol`` (relative)
    or ``atol`` (absolute) of it."""
    if float(format(value, spec)) == float(text):
        return True
    return abs(float(text) - value) <= max(rtol * abs(value), atol)


def check_quote(doc: str, quote: Quote, values: dict[str, float]) -> tuple[str, list[str]]:
    """The doc with the quote rewritten from ``values``, and what disagreed."""
    pattern, fields = _pattern(quote.template)
    found = pattern.search(doc)
    if found is None:
        return doc, [f"{quote.doc}: text not found: {quote.template!r}"]
    problems, edits = [], []
    for k, (name, spec) in enumerate(fields):
        value = values[name]
        value = int(value) if spec.endswith("d") else value
        if not _agrees(found.group(k + 1), value, spec, quote.rtol, quote.atol):
            problems.append(
                f"{quote.doc}: {name} is {found.group(k + 1)} in the doc, {format(value, spec)} "
                f"now (in {found.group(0)!r})"
            )
            edits.append((found.span(k + 1), format(value, spec)))
    for (start, end), text in reversed(edits):  # only the numbers that differ are rewritten
        doc = doc[:start] + text + doc[end:]
    return doc, problems


# -- output blocks ----------------------------------------------------------------------


def run_block(block: Block, where: Path) -> str:
    """The command's stdout, run in ``where`` (so relative output paths read as in the doc)."""
    argv = block.command.split()
    argv[0] = sys.executable
    proc = subprocess.run(argv, cwd=where, capture_output=True, text=True, timeout=600)
    return proc.stdout


def _lines_agree(old: str, new: str) -> bool:
    old, new = SECONDS.sub(r"\1\3", old), SECONDS.sub(r"\1\3", new)
    if re.split(NUMBER, old) != re.split(NUMBER, new):
        return False
    for a, b in zip(re.findall(NUMBER, old), re.findall(NUMBER, new), strict=True):
        x, y = float(a), float(b)
        if abs(x - y) > BLOCK_RTOL * max(abs(x), abs(y)) + BLOCK_ATOL:
            return False
    return True


def check_block(doc: str, block: Block, output: str) -> tuple[str, list[str]]:
    """The doc with the block's output replaced, and the lines that disagreed."""
    head = f"```\n$ {block.command}\n"
    start = doc.find(head)
    if start < 0:
        return doc, [f"{block.doc}: no output block of `{block.command}`"]
    body = start + len(head)
    end = doc.index("```", body)
    problems = _differing_lines(f"{block.doc} [{block.name}]", doc[body:end], output)
    if not problems:  # keep the doc's run (its solver seconds) when the numbers agree
        return doc, []
    return doc[:body] + output + doc[end:], problems


def check_generated(doc: str, name: str) -> tuple[str, list[str]]:
    """docs/REPRODUCTION.md against a fresh ``examples/reproduce_paper.py`` run, line by line
    as an output block; the fresh text if they differ."""
    with tempfile.TemporaryDirectory() as tmp:
        argv = [sys.executable, str(ROOT / "examples" / "reproduce_paper.py"), "--out", tmp]
        subprocess.run([*argv, "--quiet"], cwd=tmp, capture_output=True, timeout=1800, check=True)
        new = (Path(tmp) / "REPRODUCTION.md").read_text()
    problems = _differing_lines(name, doc, new)
    return (new if problems else doc), problems


# -- command line -----------------------------------------------------------------------


def names() -> list[str]:
    """The names ``--only`` takes: each source, block and snippet, and ``reproduction`` (the
    tables' with ``--tables``)."""
    quoted = [*SOURCES, *BLOCKS, *SNIPPETS]
    return list(dict.fromkeys([*(q.name for q in quoted), "reproduction"]))  # "human": both


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--check", action="store_true", help="compare; exit 1 on a difference")
    mode.add_argument("--write", action="store_true", help="rewrite the docs from fresh runs")
    parser.add_argument("--only", help="comma-separated names of sources and blocks to run")
    parser.add_argument(
        "--tables",
        action="store_true",
        help="also rerun the benchmarks' tables (over an hour on 2 cores)",
    )
    parser.add_argument(
        "--seconds",
        action="store_true",
        help="with --write --tables: rewrite a table whose seconds alone differ too (after a "
        "change in what its seconds time)",
    )
    args = parser.parse_args(argv)
    only = None if args.only is None else set(args.only.split(","))
    unknown = sorted((only or set()) - {*names(), *(t.name for t in TABLES)})
    if unknown:
        print(f"check_docs.py: error: no source, block or table named {', '.join(unknown)}")
        return 2
    docs: dict[str, str] = {}
    problems: list[str] = []

    def doc(name: str) -> str:
        return docs.setdefault(name, (ROOT / name).read_text())

    for source in SOURCES:
        if only is None or source.name in only:
            values = source.compute()
            for quote in source.quotes:
                docs[quote.doc], found = check_quote(doc(quote.doc), quote, values)
                problems += found
    with tempfile.TemporaryDirectory() as tmp:
        for block in BLOCKS:
            if only is None or block.name in only:
                docs[block.doc], found = check_block(
                    doc(block.doc), block, run_block(block, Path(tmp))
                )
                problems += found
    for snippet in SNIPPETS:
        if only is None or snippet.name in only:
            docs[snippet.doc], found = check_snippet(doc(snippet.doc), snippet)
            problems += found
    if only is None or "reproduction" in only:
        docs[REPRODUCTION], found = check_generated(doc(REPRODUCTION), REPRODUCTION)
        problems += found
    tables = [t for t in TABLES if args.tables and (only is None or t.name in only)]
    kept = []  # the blocks that keep the doc's run
    for table in tables:
        docs[table.doc], found = check_table(doc(table.doc), table, force=args.seconds)
        problems += found
        if not found:
            kept.append(table)
    changed = {t.command for t in tables if t not in kept}
    for table in kept:  # one run's blocks together: a table's rows and its summary
        if table.command in changed:
            docs[table.doc], _ = check_table(doc(table.doc), table, force=True)
    if args.write:
        for name, text in docs.items():
            (ROOT / name).write_text(text)
        print(f"rewrote {', '.join(docs)}; {len(problems)} quote(s) changed")
        return 0
    for p in problems:
        print(p)
    print(f"{len(problems)} difference(s)" if problems else "the docs agree with fresh runs")
    return 1 if problems else 0


if __name__ == "__main__":
    raise SystemExit(main())
