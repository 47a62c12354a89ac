"""Passive dynamic walking: models, the limit-cycle document and ``python -m pinbiped.passive``.

``python -m pinbiped.passive`` finds the period-one passive gait of a biped on
a downhill slope: the post-impact state y* with P(y*) = y*, where P is the
step-to-step map of the hybrid simulation (:class:`pinbiped.walker.Walker`
with zero torque: swing by ``pin.aba``, touchdown by an event, the impact QP
with rigid locked knees, foot exchange). Newton's method on F(y) = P(y) - y in
the section coordinates (the joint state just after impact less the locked
knees' rates, and with both knees locked their angles too) uses the
Jacobian from the variational equations and the saltation matrix
(:mod:`pinbiped.saltation`); the return map's eigenvalues are computed both
from that Jacobian and by central finite differences of the full step map.

Built-in models: the compass gait of Goswami, Thuilot & Espiau (1996, 1998)
and the simplest walking model of Garcia, Chatterjee, Ruina & Coleman (1998)
as the limit of small foot-to-hip mass ratio beta (``--model compass`` or
``--model simplest --beta B``); or any 4-link URDF (``--urdf``) or reduced
example-robot-data robot (``--robot``). It writes ``DIR/passive.json``
(format ``pinbiped.passive/1``), ``DIR/passive.png`` (the limit cycle in the
phase plane) and, for a built-in model or a robot, its URDF ``DIR/NAME.urdf``.
Exit status 0 with a cycle, 1 when none is found from the guess, 2 on bad
input (one line, nothing written).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .cli import Parser, check_output_dir, command, report, tolerances
from .errors import InputError, PinbipedError, SolverError
from .files import load_json, read_input, replacing, write_json, write_text
from .model import N_LINKS, Biped
from .problem import LOCK_MODES, MAX_SLOPE
from .robots import ROBOTS, TRUNK_OPTIONS, robot_table
from .shooting import (
    PassiveCycle,
    checked_guess,
    default_guesses,
    find_cycle,
    find_cycles,
    passive_walker,
)
from .urdf import LegTable, Segment, biped_urdf
from .walker import CLEARANCE_MODES, Walker, state_at

__all__ = [
    "FORMAT",
    "MODELS",
    "compass_gait_table",
    "cycle_document",
    "cycle_samples",
    "main",
    "simplest_walker_table",
]

#: The ``format`` of ``passive.json``.
FORMAT = "pinbiped.passive/1"
#: The passive walkers of ``python -m pinbiped.passive --model``.
MODELS = ("compass", "simplest")
DEFAULT_SLOPE = {"compass": np.radians(3.0), "simplest": 0.009}  # rad
TINY_MASS = 1e-6  # kg: links a point-mass model has none on (the model class needs m > 0)
TINY_INERTIA = 1e-8  # kg m^2: the same for moments of inertia
N_SAMPLES = 101


def compass_gait_table(
    hip_mass: float = 10.0, leg_mass: float = 5.0, a: float = 0.5, b: float = 0.5
) -> LegTable:
    """The compass gait of Goswami et al. as a 4-link table (defaults: their nominal robot).

    Legs of length a + b [m] with a point mass ``leg_mass`` [kg] at a from the
    toe and ``hip_mass`` [kg] at the hip. The leg mass sits on the shank
    (toe -> knee, a + 0.4 b long, so its mass is 0.4 b below the knee); the
    thigh (0.6 b) carries TINY_MASS at the hip, taken off the hip mass so
    that the masses are exact. Every link has TINY_INERTIA about its centre
    of mass where the point-mass model has none: each leg's inertia about its
    centre of mass is 2e-8 kg m^2 instead of 0 (1.6e-8 of m a^2 for the nominal
    robot). Knees locked ("both") make the legs rigid.
    """
    shank = Segment(a + 0.4 * b, leg_mass, 0.4 * b, TINY_INERTIA)
    thigh = Segment(0.6 * b, TINY_MASS, 0.0, TINY_INERTIA)
    return LegTable("compass_gait", thigh, shank, hip_mass - 2 * TINY_MASS)


def simplest_walker_table(beta: float = 1e-4, leg: float = 1.0) -> LegTable:
    """Garcia et al.'s simplest walking model with foot-to-hip mass ratio beta [-].

    Legs of length ``leg`` [m], a 1 kg point foot at each toe, a hip mass of
    1/beta kg; the paper's model is the limit beta -> 0 (here beta > 0: every
    link needs a mass). The knee is at mid-leg; the thigh carries TINY_MASS
    at the hip (taken off the hip mass) and every link has beta l^2 kg m^2
    about its centre of mass (beta of the foot's m l^2): both departures from
    the paper's model vanish with beta, and the mass matrix's condition number
    grows only as 1/beta^2.
    """
    if not (np.isfinite(beta) and 0 < beta <= 0.1):
        raise InputError(f"beta (foot-to-hip mass ratio) must be in (0, 0.1], got {beta}")
    inertia = beta * leg**2
    thigh = Segment(0.5 * leg, TINY_MASS, 0.0, inertia)
    shank = Segment(0.5 * leg, 1.0, 0.5 * leg, inertia)
    return LegTable(f"simplest_walker_beta{beta:g}", thigh, shank, 1.0 / beta - 2 * TINY_MASS)


def cycle_samples(walker: Walker, cycle: PassiveCycle, n: int = N_SAMPLES) -> dict[str, Any]:
    """θ, θ' at n times over the step of the cycle [s, rad, rad/s], and the toe path [m]."""
    sols, _ = walker.swing(walker.joint_state(cycle.state), dense=True)
    t = np.linspace(0.0, cycle.period, n)
    y = np.array([state_at(sols, ti) for ti in t])
    biped = walker.biped
    theta = y[:, :N_LINKS] @ biped.S.T + biped.theta_offset
    return {
        "t": t.tolist(),
        "theta": theta.tolist(),
        "dtheta": (y[:, N_LINKS:] @ biped.S.T).tolist(),
        "toe": [biped.toe(th).tolist() for th in theta],
    }


def _pairs(values: np.ndarray) -> list[list[float]]:
    return [[float(v.real), float(v.imag)] for v in values]


def cycle_document(
    walker: Walker,
    cycle: PassiveCycle,
    model: dict[str, Any],
    guesses: list[np.ndarray],
    others: Sequence[PassiveCycle] = (),
) -> dict[str, Any]:
    """The contents of ``passive.json``: the cycle, and in brief the others found."""
    biped = walker.biped
    leg = sum(link.length for link in biped.links[:2])
    gravity = float(np.linalg.norm(biped.model.gravity.linear))
    return {
        "format": FORMAT,
        "model": model
        | {
            "links": [
                {
                    "name": link.name,
                    "length": link.length,
                    "mass": link.mass,
                    "com_from_upper_joint": link.com_from_upper_joint,
                    "inertia": link.inertia,
                }
                for link in biped.links
            ],
            "total_mass": biped.total_mass,
            "leg_length": leg,
            "gravity": gravity,
        },
        "slope": walker.slope,
        "slope_deg": float(np.degrees(walker.slope)),
        "lock_knee": walker.lock_knee,
        "clearance": walker.clearance,
        "guesses": [
            {"theta": g[:N_LINKS].tolist(), "dtheta": g[N_LINKS:].tolist()} for g in guesses
        ],
        "fixed_point": {
            "theta": cycle.state[:N_LINKS].tolist(),
            "dtheta": cycle.state[N_LINKS:].tolist(),
        },
        "before_impact": {
            "theta": cycle.before[:N_LINKS].tolist(),
            "dtheta": cycle.before[N_LINKS:].tolist(),
        },
        "period": cycle.period,
        "period_dimensionless": cycle.period * np.sqrt(gravity / leg),
        "step_length": cycle.step_length,
        "speed": cycle.step_length / cycle.period,
        "impact": {
            "impulse": cycle.impulse.tolist(),
            "kinetic_energy_loss": cycle.kinetic_energy_loss,
        },
        "residual": cycle.residual,
        "newton": {"iterations": cycle.iterations, "residuals": list(cycle.history)},
        "return_map": {
            "section": list(cycle.section),
            "section_description": "joint state (q, q') just after impact (Pinocchio joint "
            "coordinates, new stance leg first); locked knees' rates left out, and with both "
            "knees locked their angles too",
            "eigenvalues": _pairs(cycle.eigenvalues),
            "spectral_radius": cycle.spectral_radius,
            "stable": cycle.spectral_radius < 1.0,
            "method": "variational equations along the swing (Pinocchio analytic derivatives), "
            "saltation matrix at touchdown, exact impact-map Jacobian",
            "jacobian": cycle.jacobian.tolist(),
            "eigenvalues_finite_difference": _pairs(cycle.eigenvalues_fd),
            "finite_difference_step": cycle.fd_step,
            "jacobian_finite_difference": cycle.jacobian_fd.tolist(),
            "eigenvalue_agreement": cycle.eigenvalue_agreement,
        },
        "samples": cycle_samples(walker, cycle),
        "other_cycles": [
            {
                "fixed_point": {
                    "theta": c.state[:N_LINKS].tolist(),
                    "dtheta": c.state[N_LINKS:].tolist(),
                },
                "period": c.period,
                "step_length": c.step_length,
                "eigenvalues": _pairs(c.eigenvalues),
                "spectral_radius": c.spectral_radius,
            }
            for c in others
        ],
    }


# -- command line -----------------------------------------------------------------------


def _parser() -> argparse.ArgumentParser:
    p = Parser(
        "python -m pinbiped.passive",
        "Find the passive (zero-torque) walking cycles of a biped down a slope by Newton "
        "shooting, with their stability (return-map eigenvalues); writes passive.json and "
        "passive.png.",
        done="a cycle found",
        failed="no cycle from the guess",
    )
    src = p.add_mutually_exclusive_group()
    src.add_argument("--model", choices=MODELS, help="a built-in model (default: compass)")
    src.add_argument("--urdf", type=Path, help="a 4-link biped URDF")
    src.add_argument(
        "--robot", choices=ROBOTS, help="an example-robot-data robot (pinbiped.robots)"
    )
    p.add_tolerances()
    p.add_argument(
        "--trunk",
        choices=TRUNK_OPTIONS,
        help="with --robot: drop the trunk (the default) or lump it at the hip",
    )
    p.add_argument(
        "--beta", type=float, default=1e-4, help="--model simplest: foot-to-hip mass ratio (1e-4)"
    )
    p.add_argument(
        "--slope",
        type=float,
        help="slope, positive downhill [deg] (3; 0.009 rad for --model simplest)",
    )
    p.add_argument("--lock-knee", choices=LOCK_MODES, default="both", help="knee locks (both)")
    p.add_argument(
        "--clearance",
        choices=CLEARANCE_MODES,
        default="off",
        help="toe scuffing: off (ignored, the compass-gait convention), ahead (counts once "
        "the toe is ahead of the stance foot), on (any scuff is a fall) (off)",
    )
    p.add_argument(
        "--guess",
        help="post-impact θ1..θ4,θ1'..θ4' [rad, rad/s], comma-separated (write --guess=-0.2,... "
        "when the first is negative), or a passive.json to start from its fixed point "
        "(default: Newton from the 6 best of a grid of symmetric guesses, the most stable "
        "cycle kept)",
    )
    p.add_argument("--tol", type=float, default=1e-10, help="fixed-point tolerance (1e-10)")
    p.add_argument("--max-iterations", type=int, default=30, help="Newton iterations (30)")
    p.add_argument("--out", type=Path, default=Path("results"), help="output folder (results/)")
    p.add_argument("--quiet", action="store_true", help="print nothing")
    return p


def _guess(text: str) -> np.ndarray:
    """8 comma-separated numbers, or the fixed point of a passive.json."""
    try:
        values = np.array([float(v) for v in text.split(",")])
    except ValueError:
        doc = load_json(read_input(text, "--guess"), f"--guess {text}")
        try:
            fixed = doc["fixed_point"]
            values = np.array(fixed["theta"] + fixed["dtheta"], dtype=float)
        except (ValueError, KeyError, TypeError) as exc:
            raise InputError(
                f"--guess {text!r}: neither 8 comma-separated numbers nor a readable "
                f"passive.json ({type(exc).__name__})"
            ) from None
    if values.shape != (2 * N_LINKS,) or not np.all(np.isfinite(values)):
        raise InputError(f"--guess {text!r}: expected 8 finite numbers (θ1..θ4, θ1'..θ4')")
    return values


def _model(args: argparse.Namespace) -> tuple[Biped, dict[str, Any], str | None, float]:
    """The biped, its description for passive.json, its URDF text to write, the default slope."""
    if args.urdf is not None:
        biped = Biped.from_urdf(args.urdf, tolerances(args))
        if not args.quiet:
            for adjustment in biped.adjustments:
                print(adjustment)
        described: dict[str, Any] = {
            "name": biped.name,
            "urdf": str(args.urdf),
            "tolerances": biped.tolerances.as_dict(),
            "adjustments": [a.as_dict() for a in biped.adjustments],
        }
        return biped, described, None, np.radians(3.0)
    if args.robot is not None:
        trunk = args.trunk or "drop"
        table = robot_table(args.robot, trunk=trunk)
        source = f"example-robot-data {args.robot}, trunk {trunk} (pinbiped.robots)"
        return _table_model(table, source, np.radians(3.0))
    name = args.model or "compass"
    if name == "compass":
        table = compass_gait_table()
        source = (
            "compass gait of Goswami, Thuilot & Espiau (1996): a = b = 0.5 m, m = 5 kg, M_H = 10 kg"
        )
    else:
        table = simplest_walker_table(args.beta)
        source = (
            f"simplest walking model of Garcia et al. (1998) at foot-to-hip mass ratio "
            f"{args.beta:g}: l = 1 m, feet 1 kg, hip {1 / args.beta:g} kg"
        )
    return _table_model(table, source, DEFAULT_SLOPE[name])


def _table_model(
    table: LegTable, source: str, slope: float
) -> tuple[Biped, dict[str, Any], str, float]:
    xml = biped_urdf(table)
    biped = Biped(xml, source=f"{table.name}.urdf")
    return biped, {"name": table.name, "urdf": f"{table.name}.urdf", "source": source}, xml, slope


@command("pinbiped.passive")
def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry: 0 cycle found, 1 none from the guess, 2 bad input."""
    args = _parser().parse_args(argv)
    try:
        if args.model is None and args.robot is None and args.urdf is None:
            args.model = "compass"
        if args.slope is not None and not (
            np.isfinite(args.slope) and abs(np.radians(args.slope)) <= MAX_SLOPE
        ):
            raise InputError(
                f"--slope must be within ±{np.degrees(MAX_SLOPE):g}°, got {args.slope}"
            )
        if not (np.isfinite(args.tol) and args.tol > 0):
            raise InputError(f"--tol must be a positive number, got {args.tol}")
        if args.max_iterations < 1:
            raise InputError(
                f"--max-iterations must be a positive integer, got {args.max_iterations}"
            )
        if args.trunk is not None and args.robot is None:
            raise InputError("--trunk is for --robot's models")
        guess = None if args.guess is None else _guess(args.guess)
        check_output_dir(args.out)
        biped, model, xml, default_slope = _model(args)
        slope = default_slope if args.slope is None else float(np.radians(args.slope))
        walker = passive_walker(biped, slope, args.lock_knee, args.clearance)
        if guess is not None:
            checked_guess(walker, guess)
    except PinbipedError as exc:
        return report("pinbiped.passive", exc)
    try:
        if guess is None:
            starts = default_guesses(walker)
            cycles = find_cycles(walker, starts, tol=args.tol, max_iter=args.max_iterations)
        else:
            starts = [guess]
            cycles = [find_cycle(walker, guess, tol=args.tol, max_iter=args.max_iterations)]
    except SolverError as exc:
        print(f"pinbiped.passive: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("pinbiped.passive: interrupted; nothing written", file=sys.stderr)
        return 130
    from .plots import passive_phase_figure

    doc = cycle_document(walker, cycles[0], model, starts, cycles[1:])
    written = [args.out / "passive.json", args.out / "passive.png"]
    try:
        with replacing(written[0]) as tmp:  # renamed once the figure and URDF are written
            write_json(tmp, doc)
            passive_phase_figure([doc], written[1])
            if xml is not None:
                written.append(write_text(args.out / model["urdf"], xml))
    except PinbipedError as exc:
        return report("pinbiped.passive", exc)
    if not args.quiet:
        print(_summary(doc, written))
    return 0


def _summary(doc: dict[str, Any], written: list[Path]) -> str:
    rm = doc["return_map"]
    fixed = doc["fixed_point"]
    eig = ", ".join(f"{re:.6g}{im:+.6g}j" if im else f"{re:.6g}" for re, im in rm["eigenvalues"])
    return "\n".join(
        [
            f"model {doc['model']['name']}: slope {doc['slope_deg']:.6g} deg "
            f"({doc['slope']:.6g} rad), knee lock {doc['lock_knee']}, "
            f"clearance {doc['clearance']}",
            f"passive cycle: period {doc['period']:.10g} s, step length "
            f"{doc['step_length']:.10g} m, speed {doc['speed']:.6g} m/s",
            f"Newton: {doc['newton']['iterations']} iterations, fixed-point residual "
            f"{doc['residual']:.1e}",
            "just after impact: θ = ("
            + ", ".join(f"{v:.10g}" for v in fixed["theta"])
            + ") rad, θ' = ("
            + ", ".join(f"{v:.10g}" for v in fixed["dtheta"])
            + ") rad/s",
            f"return map eigenvalues ({', '.join(rm['section'])}): {eig}",
            f"spectral radius {rm['spectral_radius']:.10g} "
            f"({'stable' if rm['stable'] else 'unstable'}); finite differences agree to "
            f"{rm['eigenvalue_agreement']:.1e}",
        ]
        + [
            f"also found: period {c['period']:.6g} s, step {c['step_length']:.6g} m, "
            f"spectral radius {c['spectral_radius']:.6g}"
            for c in doc["other_cycles"]
        ]
        + ["wrote " + ", ".join(str(p) for p in written)]
    )


if __name__ == "__main__":
    raise SystemExit(main())
