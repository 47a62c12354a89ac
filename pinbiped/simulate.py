"""Forward simulation of a planned gait: the paper's Fig. 10 check, and walking many steps.

``confirm_plan`` integrates the planned step with the planned torques fed
forward (``gait.json`` ``verification``). ``python -m pinbiped.simulate
GAIT_JSON --steps N --control feedforward|feedback|passive --out DIR`` walks
N steps with real touchdown events and impacts and writes ``DIR/walk.json``
(and ``DIR/walk.png``), with the linearised step-to-step return map.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from .cli import (
    Parser,
    check_output_dir,
    command,
    html_path,
    report,
)
from .control import CONTROLS, ComputedTorque, Controller, FeedForward, Passive, Plan
from .errors import InputError, PinbipedError, SolverError
from .files import replacing, write_json
from .gait import Gait
from .model import N_LINKS, Biped
from .problem import MAX_RATE, GaitProblem, locked_joints, locked_pairs
from .walker import CLEARANCE_MODES, Step, Walker, return_map, swing_dynamics

__all__ = [
    "confirm_plan",
    "controller",
    "forward_angles",
    "load_plan",
    "main",
    "perturbed_start",
    "plan_clearance",
    "section_coordinates",
    "stability",
    "walk",
    "walk_document",
    "walker_for",
]

_RTOL, _ATOL = 1e-11, 1e-12


def _replay(
    problem: GaitProblem, x: np.ndarray, touchdown: bool = True
) -> tuple[Any, float | None]:
    """The planned step integrated with its torques fed forward.

    Returns the dense solution (joint state) over [0, T] and, if asked for,
    the first time the swing toe comes down to the ground that counts
    (:func:`_counts`), None if it does not by 1.5 T. The integration ends
    there, or at T if that is later: past T the plan's torque is its Hermite
    polynomial extrapolated, and the motion soon runs wild (a Bolt gait took
    17 000 steps of ~4 µs in (1.1 T, 1.5 T] after 70 in [0, 1.1 T]: 80 s).
    """
    opt = problem.options
    plan = Plan(problem, x)
    rhs = swing_dynamics(problem.biped, FeedForward(plan), locked_joints(opt.lock_knee))
    end = 1.5 * opt.period

    def run(t0: float, y0: np.ndarray, events: list[Any], dense: bool = False) -> Any:
        return solve_ivp(
            rhs, (t0, end), y0, "DOP853", rtol=_RTOL, atol=_ATOL, dense_output=dense, events=events
        )

    def at_period(t: float, y: np.ndarray) -> float:
        return t - opt.period

    at_period.terminal = True  # type: ignore[attr-defined]
    # [0, T], in the steps of one integration to 1.5 T, with the touchdowns on the way.
    step = run(0.0, plan.initial_state(), [_toe_event(problem, -1.0, False), at_period], True)
    if not touchdown:
        return step.sol, None
    for t, y in zip(step.t_events[0], step.y_events[0], strict=True):
        if _counts(problem, t, y):
            return step.sol, float(t)
    # Later, phase by phase (as the walker's clearance "off"): until the toe comes
    # down to the ground; if that does not count, until it is out again; and so on.
    down, rise = _toe_event(problem, -1.0, True), _toe_event(problem, 1.0, True)
    t0, y = float(step.t[-1]), step.y[:, -1]
    event = rise if _toe_height(problem, y) < 0.0 else down
    while True:
        sim = run(t0, y, [event])
        if sim.status != 1:  # 1.5 T reached
            return step.sol, None
        t0, y = float(sim.t[-1]), sim.y[:, -1]
        if event is down and _counts(problem, t0, y):
            return step.sol, t0
        event = rise if event is down else down


def _toe_event(problem: GaitProblem, direction: float, terminal: bool) -> Any:
    """The swing toe's height above the ground [m] as an event: coming down (-1) or out (+1)."""

    def height(t: float, y: np.ndarray) -> float:
        return _toe_height(problem, y)

    height.direction, height.terminal = direction, terminal  # type: ignore[attr-defined]
    return height


def _counts(problem: GaitProblem, t: float, y: np.ndarray) -> bool:
    """Whether the toe coming down to the ground at time t [s] in state y is the touchdown.

    Not at the start; for a plan without toe clearance, only ahead of the stance foot.
    """
    if t <= 1e-9:
        return False
    if getattr(problem.options, "clearance", True):
        return True
    tangent = np.array([np.cos(problem.options.slope), -np.sin(problem.options.slope)])
    biped = problem.biped
    return bool(tangent @ biped.toe(biped.to_absolute(y[:N_LINKS])) > 0)


def _toe_height(problem: GaitProblem, y: np.ndarray) -> float:
    biped = problem.biped
    pin.framesForwardKinematics(biped.model, biped.data, y[:N_LINKS])
    return float(problem.normal @ biped.data.oMf[biped.toe_id].translation[[0, 2]])


def forward_angles(problem: GaitProblem, x: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Absolute angles and rates (n_t x 8) of the feed-forward replay at times t in [0, T]."""
    sol, _ = _replay(problem, x, touchdown=False)
    y = sol(np.asarray(t)).T
    s = problem.biped.S
    return np.hstack([y[:, :N_LINKS] @ s.T + problem.biped.theta_offset, y[:, N_LINKS:] @ s.T])


def confirm_plan(problem: GaitProblem, x: np.ndarray) -> dict[str, float | None]:
    """Integrate the planned step forward and compare with the plan (the paper's Fig. 10).

    Returns the ``verification`` block of ``gait.json``: the largest angle
    [rad] and rate [rad/s] differences over [0, T]; the first time the swing
    toe comes down to the ground, found by an event, minus T [s] (None if it
    does not by 1.5 T; early if the toe grazes the ground between the check
    times; for a plan without toe clearance, only crossings ahead of the stance
    foot count, as with the walker's clearance "off"); the lowest toe height
    above the ground inside the step [m]. Integrated with DOP853, rtol 1e-11,
    atol 1e-12.
    """
    period, s = problem.options.period, problem.biped.S
    sol, landing = _replay(problem, x)
    t = np.linspace(0.0, period, 241)
    y = sol(t).T
    theta_err = (y[:, :N_LINKS] - problem.joint_trajectory(t, x, 0)) @ s.T
    rate_err = (y[:, N_LINKS:] - problem.joint_trajectory(t, x, 1)) @ s.T
    heights = [_toe_height(problem, yi) for yi in y[1:-1]]
    return {
        "forward_max_angle_error": float(np.abs(theta_err).max()),
        "forward_max_velocity_error": float(np.abs(rate_err).max()),
        "touchdown_time_error": None if landing is None else landing - period,
        "forward_min_toe_height": float(min(heights)),
    }


# -- walking many steps ------------------------------------------------------------------


def load_plan(path: str | Path) -> tuple[Plan, Gait]:
    """The planned step of a ``gait.json``: its biped, problem and decision vector.

    The URDF is looked up as recorded, then relative to the gait file's folder, then by
    its name in that folder (checked against the gait's links either way).
    """
    gait = Gait.read(path)
    urdf = Path(gait.model["urdf"])
    for beside in (Path(path).parent / urdf, Path(path).parent / urdf.name):
        if not urdf.is_file() and beside.is_file():
            urdf = beside  # the results folder moved or read from elsewhere
    biped = Biped.from_urdf(urdf, gait.tolerances())
    gait.check_model(biped, urdf)
    problem = GaitProblem(biped, gait.options())
    knots = np.stack([gait.knots[k] for k in ("theta", "dtheta", "ddtheta", "dddtheta")], axis=1)
    if knots.shape != (gait.options().segments + 1, 4, N_LINKS):
        raise InputError(f"{path}: knots of shape {knots.shape} do not match its problem")
    x = problem.x_from_knots(knots)
    if not np.allclose(problem.knots(x), knots, rtol=0, atol=1e-9):
        raise InputError(f"{path}: its knots break the problem's linear conditions (edited?)")
    return Plan(problem, x), gait


def controller(plan: Plan, control: str, kp: float = 400.0, kd: float = 40.0) -> Controller:
    """The torque law named ``control`` (one of CONTROLS) around a plan."""
    if control == "feedforward":
        return FeedForward(plan)
    if control == "feedback":
        return ComputedTorque(plan, kp=kp, kd=kd)
    if control == "passive":
        return Passive()
    raise InputError(f"control must be one of {', '.join(CONTROLS)}, got {control!r}")


def plan_clearance(plan: Plan) -> str:
    """The walker's clearance mode matching the plan: "on" if the plan kept the toe clear.

    ``GaitOptions.clearance`` (True or False; a mode name is taken as it is)
    maps to "on" or "off"; a plan without the option counts as "on".
    """
    value = getattr(plan.problem.options, "clearance", True)
    if isinstance(value, str):
        return value
    return "on" if value else "off"


def walker_for(plan: Plan, law: Controller, clearance: str | None = None) -> Walker:
    """A walker on the plan's ground and knee locks; a step over 2 T is a fall.

    ``clearance`` ("on", "off", "ahead"; see :mod:`pinbiped.walker`) defaults
    to the plan's (:func:`plan_clearance`).
    """
    opt = plan.problem.options
    return Walker(
        plan.biped,
        law,
        opt.lock_knee,
        opt.slope,
        max_duration=2.0 * opt.period,
        clearance=plan_clearance(plan) if clearance is None else clearance,
    )


def walk(walker: Walker, y0: np.ndarray, steps: int, samples: int = 0) -> list[Step]:
    """Up to ``steps`` steps from joint state y0, stopping at a fall."""
    out: list[Step] = []
    y = y0
    for _ in range(steps):
        step = walker.step(y, samples)
        out.append(step)
        if step.fell is not None or step.after is None:
            break
        y = walker.joint_state(step.after)
    return out


def perturbed_start(plan: Plan, perturb: np.ndarray) -> np.ndarray:
    """The plan's initial joint state with link-rate offsets Δθ' [rad/s] added.

    A locked knee stays rigid: the locked link turns with the link it is locked to
    (θ_b' = θ_a'), whatever the offset given for it.
    """
    y = plan.initial_state()
    rates = plan.biped.rates_to_absolute(y[N_LINKS:]) + perturb
    for a, b in locked_pairs(plan.problem.options.lock_knee):
        rates[b] = rates[a]
    return np.concatenate([y[:N_LINKS], plan.biped.rates_to_joint(rates)])


def section_coordinates(lock_knee: str) -> np.ndarray:
    """Coordinates of the joint state (q, q') on the Poincaré section just after impact.

    Rigid knees' rates are always zero; with both knees locked their angles
    only swap between steps, so they are left out too.
    """
    rigid = locked_joints(lock_knee)
    angles = [j for j in range(N_LINKS) if lock_knee != "both" or j not in rigid]
    rates = [N_LINKS + j for j in range(N_LINKS) if j not in rigid]
    return np.array(angles + rates)


def walk_document(
    plan: Plan,
    law: Controller,
    steps: list[Step],
    requested: int,
    perturb: np.ndarray,
    gait_path: str,
    stability: dict[str, Any] | None,
    clearance: str | None = None,
) -> dict[str, Any]:
    """The contents of ``walk.json`` (``clearance``: the walker's mode, default the plan's)."""
    y_star = plan.initial_state()
    cycle = np.concatenate(
        [plan.biped.to_absolute(y_star[:N_LINKS]), plan.biped.rates_to_absolute(y_star[N_LINKS:])]
    )
    foot = np.zeros(2)
    records = []
    for step in steps:
        rec: dict[str, Any] = {
            "touchdown_time": step.duration,
            "stance_foot": foot.tolist(),
            "theta_before": step.before[:N_LINKS].tolist(),
            "dtheta_before": step.before[N_LINKS:].tolist(),
        }
        if step.after is not None:
            rec |= {
                "theta_after": step.after[:N_LINKS].tolist(),
                "dtheta_after": step.after[N_LINKS:].tolist(),
                "impulse": None if step.impulse is None else step.impulse.tolist(),
                "distance_to_cycle": float(np.abs(step.after - cycle).max()),
            }
        records.append(rec)
        if step.fell is None:
            foot = foot + step.landing
    last = steps[-1] if steps else None
    fell = None
    if last is not None and last.fell is not None:
        fell = {"step": len(steps), "time": last.duration, "why": last.fell}
    completed = sum(s.fell is None for s in steps)
    return {
        "format": "pinbiped.walk/1",
        "gait": gait_path,
        **law.describe(),
        "clearance": plan_clearance(plan) if clearance is None else clearance,
        "perturb": perturb.tolist(),
        "steps_requested": requested,
        "steps_completed": completed,
        "fell": fell,
        "distance_walked": float(np.linalg.norm(foot)),
        "steps": records,
        "return_map": stability,
    }


def stability(plan: Plan, walker: Walker, eps: float = 1e-6) -> dict[str, Any]:
    """Linearised return map at the planned cycle's post-impact state."""
    y_star = plan.initial_state()
    coords = section_coordinates(plan.problem.options.lock_knee)
    residual = float(np.abs(walker.step_map(y_star)[coords] - y_star[coords]).max())
    jac, eig = return_map(walker.step_map, y_star, coords, eps)
    return {
        "eigenvalues": [[float(e.real), float(e.imag)] for e in eig],
        "spectral_radius": float(np.abs(eig).max()),
        "fixed_point_residual": residual,
        "section": "joint state (q, q') just after impact; coordinates "
        + ", ".join(("q" if c < N_LINKS else "dq") + str(c % N_LINKS + 1) for c in coords),
        "method": f"central differences of the full hybrid step map, step {eps:g}",
        "jacobian": jac.tolist(),
    }


def _parser() -> argparse.ArgumentParser:
    p = Parser(
        "python -m pinbiped.simulate",
        "Walk a planned gait forward in time, with its own torques, a tracking controller or "
        "none: how closely it follows the plan, how many steps it keeps walking, and whether "
        "its cycle is stable; writes walk.json and walk.png.",
        done="walked every step",
        failed="fell (walk.json says where and why)",
    )
    p.add_gait()
    p.add_argument("--steps", type=int, default=10, help="steps to walk (10)")
    p.add_argument(
        "--control",
        choices=CONTROLS,
        default="feedforward",
        help="feedforward: the plan's torques; feedback: computed torque "
        "tracking the plan; passive: zero torque",
    )
    p.add_argument("--kp", type=float, default=400.0, help="feedback gain K_p [1/s^2] (400)")
    p.add_argument("--kd", type=float, default=40.0, help="feedback gain K_d [1/s] (40)")
    p.add_argument(
        "--perturb",
        default="0,0,0,0",
        help="offsets of the initial link rates θ1'..θ4' [rad/s], comma-separated",
    )
    p.add_argument(
        "--clearance",
        choices=CLEARANCE_MODES,
        help="swing-toe scuffing: on (a scuff ends the walk as a fall), off (ignored; only a "
        "touchdown ahead of the stance foot counts, the compass-gait convention), ahead (a "
        "scuff counts once the toe is ahead of the stance foot) (default: the plan's: off if "
        "it was optimised without toe clearance, else on)",
    )
    p.add_argument("--no-return-map", action="store_true", help="skip the stability analysis")
    p.add_argument("--out", type=Path, default=Path("results"), help="output folder (results/)")
    p.add_argument("--quiet", action="store_true", help="print nothing")
    p.add_html("DIR/walk.html")
    return p


MAX_WALK_STEPS = 10_000  # steps one simulate run walks (~0.1 s each)
MAX_GAIN = 1e6  # the largest feedback gain K_p [1/s²] or K_d [1/s]: stiffer is not integrable


def _perturbation(text: str) -> np.ndarray:
    try:
        values = np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise InputError(
            f"--perturb {text!r}: expected 4 comma-separated numbers [rad/s]"
        ) from None
    if values.shape != (N_LINKS,) or not np.all(np.isfinite(values)):
        raise InputError(f"--perturb {text!r}: expected 4 finite numbers [rad/s]")
    if np.abs(values).max() > MAX_RATE:
        raise InputError(f"--perturb {text!r}: offsets beyond ±{MAX_RATE:g} rad/s")
    return values


@command("pinbiped.simulate")
def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry: 0 walked every step, 1 fell, 2 bad input."""
    args = _parser().parse_args(argv)
    try:
        if not 1 <= args.steps <= MAX_WALK_STEPS:
            raise InputError(
                f"--steps must be an integer from 1 to {MAX_WALK_STEPS}, got {args.steps}"
            )
        if args.control == "feedback" and not (0 < args.kp <= MAX_GAIN and 0 < args.kd <= MAX_GAIN):
            raise InputError(
                f"--kp and --kd must be positive and at most {MAX_GAIN:g}, got {args.kp}, {args.kd}"
            )
        perturb = _perturbation(args.perturb)
        check_output_dir(args.out)
        html = html_path(
            args.html,
            args.out / "walk.html",
            (args.out / "walk.json", args.out / "walk.png", Path(args.gait)),
        )
        plan, gait = load_plan(args.gait)
        law = controller(plan, args.control, args.kp, args.kd)
    except PinbipedError as exc:
        return report("pinbiped.simulate", exc)
    walker = walker_for(plan, law, args.clearance)
    try:
        steps = walk(walker, perturbed_start(plan, perturb), args.steps, samples=61)
        stab = None
        if not args.no_return_map:
            try:
                stab = stability(plan, walker)
            except SolverError as exc:
                stab = {"error": str(exc)}
    except KeyboardInterrupt:
        print("pinbiped.simulate: interrupted; nothing written", file=sys.stderr)
        return 130
    doc = walk_document(
        plan, law, steps, args.steps, perturb, args.gait, stab, clearance=walker.clearance
    )
    from .plots import walk_figure

    path, figure = args.out / "walk.json", args.out / "walk.png"
    try:
        with replacing(path) as tmp:  # renamed once the figure and page are
            write_json(tmp, doc)
            walk_figure(plan.biped, steps, figure, plan.problem.options.slope)
            if html is not None:
                from .viewer import GaitScene

                GaitScene.from_steps(gait, steps, urdf=plan.biped.source).write_html(html)
    except KeyboardInterrupt:
        print("pinbiped.simulate: interrupted; no walk.json written", file=sys.stderr)
        return 130
    except PinbipedError as exc:
        return report("pinbiped.simulate", exc)
    if not args.quiet:
        print(_summary(doc, path, figure))
        if html is not None:
            print(f"wrote {html}")
    return 0 if doc["fell"] is None else 1


def _summary(doc: dict[str, Any], path: Path, figure: Path) -> str:
    lines = [
        f"{doc['control']}: {doc['steps_completed']} of {doc['steps_requested']} steps, "
        f"{doc['distance_walked']:.3f} m"
    ]
    if doc["fell"]:
        f = doc["fell"]
        lines.append(f"fell in step {f['step']} at t = {f['time']:.3f} s: {f['why']}")
    last = [s for s in doc["steps"] if "distance_to_cycle" in s]
    if last:
        lines.append(
            f"distance to the planned cycle after the last impact: "
            f"{last[-1]['distance_to_cycle']:.2e}"
        )
    rm = doc["return_map"]
    if rm and "spectral_radius" in rm:
        lines.append(
            f"return map: spectral radius {rm['spectral_radius']:.4g} "
            f"({'stable' if rm['spectral_radius'] < 1 else 'unstable'}), "
            f"fixed-point residual {rm['fixed_point_residual']:.1e}"
        )
    elif rm:
        lines.append(f"return map: not computed ({rm['error']})")
    lines.append(f"wrote {path} and {figure}")
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
