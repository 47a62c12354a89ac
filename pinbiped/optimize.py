"""``python -m pinbiped.optimize``: the minimum-input gait of a URDF biped, to gait.json.

One gait, or a sweep over periods and knee locks (:mod:`pinbiped.sweep`);
the solver is :mod:`pinbiped.solver`. Exit status 0 converged, 1 not
converged (the file still written, ``success`` false), 2 bad input (one
line, nothing written), 130 interrupted.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import sys
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np

from .adjustments import Adjustment
from .cli import (
    Commit,
    Parser,
    check_output_dir,
    command,
    html_path,
    report,
    tolerances,
)
from .continuous import ROW_TOL
from .errors import ExecutorError, InputError, PinbipedError, SolverError
from .files import replacing
from .gait import Gait
from .limits import actuator_limits
from .model import Biped
from .paths import shipped_urdf
from .problem import OBJECTIVE_NAMES, OBJECTIVES, GaitOptions, GaitProblem
from .robots import ROBOTS, TRUNK_OPTIONS
from .solver import MAX_ITERATIONS, solve_best, solve_problem
from .sweep import SweepLostError, parse_locks, parse_periods, run_sweep, write_sweep

__all__ = ["main"]


# -- command line ---------------------------------------------------------------------


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (np.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text}")
    return value


def _parser(atlas: bool = False) -> argparse.ArgumentParser:
    """optimize's arguments; ``atlas``: :mod:`pinbiped.atlas`'s, the same model and problem
    options over a grid of periods and step lengths."""
    if atlas:
        p = Parser(
            "python -m pinbiped.atlas",
            "The gait atlas: the optimal gait of each (period, step length) of a grid, each "
            "cell the best of the default start and warm starts from its solved neighbours; "
            "writes DIR/atlas.json, DIR/cells/, DIR/runs/ and the figures.",
            done="every cell converged",
            failed="a cell did not converge (the atlas is written), or the workers were lost "
            "(the finished cells kept in DIR/cells)",
        )
    else:
        p = Parser(
            "python -m pinbiped.optimize",
            "Find the minimum-input walking gait of a planar kneed biped (Peng & Ono): one "
            "gait, a free period, or a sweep over periods and knee locks; writes gait.json "
            "(a sweep: sweep.json, J_vs_T.png and a gait.json per point).",
            done="converged (every point of a sweep)",
            failed="not converged (the file is written, with success false), or a sweep's "
            "workers lost (the finished points written)",
        )
    p.add_argument("--urdf", help="biped URDF (default: the shipped Table 1 model)")
    p.add_tolerances()
    p.add_argument(
        "--robot",
        choices=ROBOTS,
        help="instead of --urdf: the sagittal model of an example-robot-data robot, "
        "written to DIR/<robot>_<trunk>.urdf",
    )
    p.add_argument(
        "--leg",
        metavar="HIP,KNEE[,ANKLE]",
        help="with --urdf of a whole robot: its leg's hip pitch, knee (and ankle pitch) joints; "
        "the robot is reduced to the sagittal 4-link model as --robot's are, written to "
        "DIR/<robot>_<trunk>.urdf",
    )
    p.add_argument(
        "--other-leg",
        metavar="HIP,KNEE[,ANKLE]",
        help="with --leg: the other leg's joints; the two legs are compared and averaged "
        "within --mirror-tolerance, and the trunk is the rest of the robot",
    )
    p.add_argument(
        "--posture",
        metavar="JOINT=RAD,...",
        help="with --leg: the angles the robot's other joints are locked at (default: 0)",
    )
    p.add_argument(
        "--sole-depth",
        type=float,
        metavar="M",
        help="with --leg: the contact point this far below the ankle along the leg [m] "
        "(default: down to the lowest frame below the knee)",
    )
    p.add_argument(
        "--trunk",
        choices=TRUNK_OPTIONS,
        help="with --robot or --leg: drop the trunk (as the paper; the default) or lump it "
        "at the hip",
    )
    if atlas:
        p.add_argument(
            "--period", required=True, help="the grid's periods [s]: START:STOP:STEP or S1,S2,..."
        )
        p.add_argument(
            "--step-length",
            required=True,
            help="the grid's step lengths [m]: START:STOP:STEP or S1,S2,...",
        )
    else:
        p.add_argument(
            "--period",
            default="0.6",
            help="step period T [s] (0.6); several (a sweep): S1,S2,... or START:STOP:STEP; "
            "'free': T is optimised too, within --period-bounds",
        )
        p.add_argument(
            "--period-bounds",
            nargs=2,
            type=_positive,
            metavar=("LOW", "HIGH"),
            help="bounds of a free period [s] ({} {}; only with --period free); it starts at "
            "0.6 s or the nearer bound".format(*DEFAULT_PERIOD_BOUNDS),
        )
        p.add_argument("--step-length", type=_positive, default=0.35, help="step length [m] (0.35)")
    p.add_argument("--slope", type=float, default=0.0, help="ground slope, + downhill [deg] (0)")
    p.add_argument(
        "--lock-knee",
        default="none",
        help="none: knees free; stance: θ2 ≡ θ1 (paper Fig. 8); both: compass gait; "
        "several (a sweep): comma-separated",
    )
    p.add_argument("--segments", type=int, default=1, help="Hermite subsections m (1)")
    p.add_argument(
        "--weights",
        nargs=4,
        type=float,
        default=(1.0, 1.0, 1.0, 1.0),
        metavar=("W1", "W2", "W3", "W4"),
        help="k_wi of Eq. (7) for u1..u4, >= 0, not all 0 (1 1 1 1)",
    )
    p.add_argument(
        "--objective",
        choices=OBJECTIVES,
        default="torque",
        help="torque: J of Eq. (7) (default); work: mechanical work of the joints; "
        "cot: cost of transport (work / (m g step)); work and cot are solved from the torque "
        "optimum and from the initial guess, the lower kept",
    )
    p.add_argument(
        "--clearance",
        choices=("on", "off", "continuous"),
        default="on",
        help="keep the swing toe above the ground at the check times k T / 24 (on); "
        "continuous: over the whole swing; off: only the touchdown is constrained "
        "(compass-gait convention)",
    )
    p.add_argument(
        "--knee-range",
        choices=("flexion", "pi"),
        default="flexion",
        help="flexion: knee flexion <= 0 (the paper); pi: also >= -π (no wrapped knee)",
    )
    p.add_argument(
        "--limits",
        choices=("none", "urdf"),
        default="none",
        help="urdf: the joints' effort, velocity and position limits of the URDF (or of the "
        "robot it was reduced from) at the check times",
    )
    p.add_argument(
        "--torque-limit",
        nargs="+",
        type=float,
        metavar="N_M",
        help="|u_i| <= N_M at the check times: one number for all four joints or four "
        "(stance ankle, stance knee, hip, swing knee) [N m]",
    )
    p.add_argument(
        "--friction",
        type=float,
        metavar="MU",
        help="friction coefficient μ: the stance foot's reaction inside the friction cone "
        "at the check times, the impact impulse inside it and the old stance foot lifting off",
    )
    p.add_argument(
        "--min-normal-force",
        type=float,
        default=0.0,
        metavar="N",
        help="with --friction: the least normal force on the stance foot [N] (0)",
    )
    p.add_argument(
        "--restarts",
        type=int,
        default=None,
        help=(
            "seeded random restarts besides the default start per cell, the lowest J kept (0)"
            if atlas
            else "more starts besides the default, the lowest J kept: for one gait the default "
            "with the inequality rows scaled by 3 and 10 times --row-scale, then seeded random "
            "starts; per sweep point seeded random starts (2 per sweep point, 0 for one gait)"
        ),
    )
    p.add_argument(
        "--row-scale",
        type=float,
        default=1.0,
        metavar="K",
        help="the inequality rows' unit as trust-constr sees them (k g >= 0): the same "
        "problem on another interior-point path, which can end at another local optimum (1)",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="local worker processes of sweeps, --restarts and a gait's starts (extra "
        "masses, a free torque) (default: all cores)",
    )
    p.add_argument(
        "--dask", metavar="ADDRESS", help="sweeps: a Dask scheduler to solve on (tcp://HOST:PORT)"
    )
    p.add_argument(
        "--max-iterations",
        type=int,
        default=MAX_ITERATIONS,
        help=(
            f"trust-constr iterations of one solve, every run, the solve of its start and a "
            f"fallback from the initial guess together ({MAX_ITERATIONS})"
        ),
    )
    default = Path("results/atlas" if atlas else "results")
    p.add_argument("--out", type=Path, default=default, help=f"output folder ({default}/)")
    p.add_argument("--quiet", action="store_true", help="print nothing")
    if not atlas:
        p.add_html("DIR/gait.html")
    return p


def _model_urdf(args: argparse.Namespace) -> tuple[str, str | None, list[Adjustment]]:
    """The URDF to solve: --urdf, the default, or --robot's or --leg's reduction (path in
    --out, and text), with the adjustments the reduction made."""
    if args.leg is None:
        for option in ("other_leg", "posture", "sole_depth"):
            if getattr(args, option) is not None:
                raise InputError(f"--{option.replace('_', '-')} is for --leg")
    if args.robot is None and args.leg is None:
        if args.trunk is not None:
            raise InputError("--trunk is for --robot and --leg (a 4-link URDF is used as given)")
        return (str(args.urdf) if args.urdf is not None else str(shipped_urdf())), None, []
    if args.urdf is not None and args.robot is not None:
        raise InputError("give --urdf or --robot, not both")
    from .adjustments import average_legs
    from .robots import load_robot, reduce_robot, reduction, robot_table, stored_reduction
    from .urdf import biped_urdf, describe

    trunk = args.trunk or "drop"
    made: list[Adjustment] = []
    if args.robot is not None:
        if args.leg is not None:
            raise InputError("--leg is for a whole robot's --urdf (--robot knows its legs)")
        table = robot_table(args.robot, trunk)
        origin = stored_reduction(args.robot, trunk)
    else:
        if args.urdf is None:
            raise InputError("--leg reduces a whole robot given by --urdf")
        model = load_robot(args.urdf)
        name = f"{_word(str(model.name)) or 'robot'}_{trunk}"
        leg = _names(args.leg, "--leg")
        other = _names(args.other_leg, "--other-leg") if args.other_leg else None
        posture = _posture(args.posture) if args.posture else None
        limits = tolerances(args)
        options = (trunk, posture, None, args.sole_depth, name, limits.axis)
        table = reduce_robot(model, leg, other, *options)
        if other is not None:
            mirror = reduce_robot(model, other, leg, *options)
            table, made = average_legs(table, mirror, limits, args.urdf)
        origin = reduction(
            str(Path(args.urdf).resolve()), leg, other, trunk, posture, None, args.sole_depth
        )
    if not args.quiet:
        print(describe(table))
    return str(args.out / f"{table.name}.urdf"), biped_urdf(table, origin), made


def _word(text: str) -> str:
    return re.sub(r"[^\w.-]", "_", text).strip("._-")


def _names(text: str, option: str) -> list[str]:
    names = [n.strip() for n in text.split(",")]
    if not all(names):
        raise InputError(f"{option} {text!r}: expected comma-separated joint names")
    return names


def _posture(text: str) -> dict[str, float]:
    """``JOINT=RAD,...`` as a mapping (raises InputError)."""
    out = {}
    for item in text.split(","):
        name, _, value = item.partition("=")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise InputError(f"--posture {item!r}: expected JOINT=RADIANS") from None
    return out


def _minimised(problem: dict) -> list[str]:
    """The line naming a work objective's minimised value (J of Eq. 7 is printed anyway)."""
    objective = problem.get("objective", "torque")
    if objective == "work":
        return [f"mechanical work = {problem['mechanical_work']:.10g} J (minimised)"]
    if objective == "cot":
        return [f"cost of transport = {problem['cost_of_transport']:.10g} (minimised)"]
    return []


DEFAULT_PERIOD_BOUNDS = (0.3, 1.5)  # s: a free period's bounds unless --period-bounds
TOUCHDOWN_TOL = 1e-6  # s: a forward touchdown further from T than this is reported
GROUND_TOL = 1e-9  # m: a forward toe lower than this below the ground is reported


def _forward_warnings(verification: dict, problem: dict) -> list[str]:
    """One line per thing the forward simulation measured off the plan, with the number."""
    late, low = verification["touchdown_time_error"], verification["forward_min_toe_height"]
    out = []
    if late is None:
        out.append("warning: in the forward simulation the swing toe does not touch down by 1.5 T")
    elif abs(late) > TOUCHDOWN_TOL:
        out.append(
            f"warning: in the forward simulation the swing toe touches down {abs(late):.2g} s "
            f"{'before' if late < 0 else 'after'} T"
        )
    if low is not None and low < -GROUND_TOL:
        where = (
            f"between the check times k T / {problem.get('check_intervals', 24)}"
            if problem.get("clearance", True)
            else "(toe clearance is off)"
        )
        out.append(
            f"warning: in the forward simulation the swing toe goes {-low:.2g} m below the "
            f"ground inside the step {where}"
        )
    return out


def _contact_warnings(gait: Gait) -> list[str]:
    """A line if the gait needs a contact the ground cannot make (gait.json's ``ground``, over
    its samples), beyond ``ROW_TOL`` of the step's scale: its largest ground reaction [N], that
    times T [N s], the step length over T [m/s]."""
    ground, p = gait.ground, gait.problem
    if not ground or ground.get("feasible", True):
        return []
    force = float(np.abs(gait.samples["ground_reaction"]).max())
    speed = p["step_length"] / p["period"]
    needs = []
    if ground["min_normal_force"] < -ROW_TOL * force:
        needs.append(
            f"the stance foot pulled down (normal force to {ground['min_normal_force']:.4g} N)"
        )
    if ground["impulse_normal"] < -ROW_TOL * force * p["period"]:
        needs.append(
            f"an impact impulse pulling the new stance toe ({ground['impulse_normal']:.3g} N s)"
        )
    if ground["stance_foot_lift_off_speed"] < -ROW_TOL * speed:
        lift = -ground["stance_foot_lift_off_speed"]
        needs.append(
            f"the old stance foot driven into the ground after the impact ({lift:.3g} m/s)"
        )
    if not needs:
        return []
    why = (
        "(the friction rows of --friction did not hold it)"
        if p.get("friction") is not None
        else "(the paper's problem has no contact constraints; --friction MU adds them)"
    )
    return [
        f"warning: the ground cannot make this gait's contact: it needs {'; '.join(needs)} {why}"
    ]


def _summary(gait: Gait, path: Path) -> str:
    s, p = gait.solver, gait.problem
    verdict = "converged" if s.success else "NOT converged"
    bounds = p.get("period_bounds")
    free = "" if bounds is None else f" (optimised within [{bounds[0]:g}, {bounds[1]:g}] s)"
    extras = "" if p.get("clearance", True) else ", toe clearance off"
    if list(p["weights"]) != [1.0, 1.0, 1.0, 1.0]:
        extras += f", weights {' '.join(f'{w:g}' for w in p['weights'])}"
    lines = [
        f"model {gait.model['name']}: T = {p['period']:.6g} s{free}, step {p['step_length']:g} m,"
        f" slope {np.degrees(p['slope']):g} deg, knee lock {p['lock_knee']}, "
        f"{p['segments']} segment(s){extras}",
        f"J = {gait.J:.10g} N^2 m^2 s",
        *_minimised(p),
        f"{verdict} (trust-constr status {s.status}: {s.message}); {s.iterations} iterations, "
        f"{s.seconds:.2f} s; constraint violation {s.constraint_violation:.1e}, "
        f"optimality {s.optimality:.1e}",
        *_physical_lines(gait.physical),
        *_contact_warnings(gait),
    ]
    v = gait.verification
    if v:
        landed = v["touchdown_time_error"]
        touchdown = "no touchdown by 1.5 T" if landed is None else f"{landed:.1e} s"
        lines.append(
            f"forward dynamics: max angle error {v['forward_max_angle_error']:.1e} rad, "
            f"touchdown time error {touchdown}, "
            f"lowest toe height in the step {v['forward_min_toe_height']:.1e} m"
        )
        lines += _forward_warnings(v, p)
    lines.append(f"wrote {path}")
    return "\n".join(lines)


def _physical_lines(physical: dict) -> list[str]:
    """The physical limits that bind at the optimum, and how much of each is used."""
    if not physical:
        return []
    binding = physical.get("binding", [])
    used = "; ".join(
        f"{name} {'undefined' if p['value'] is None else format(p['value'], '.4g')} "
        f"(limit {p['limit']:.4g})"
        for name, p in physical.get("peaks", {}).items()
    )
    return [
        f"binding: {', '.join(binding)}" if binding else "binding: none",
        f"over the step: {used}",
    ]


def _starts_summary(starts: list[tuple[str, float, bool]], best: float, objective: str) -> str:
    """One line: the minimised objective from each start, the kept one marked."""
    parts = [
        f"{label} {value:.10g}{'' if ok else ' (not converged)'}{' *' if best == value else ''}"
        for label, value, ok in starts
    ]
    return f"{OBJECTIVE_NAMES[objective]} from {len(starts)} starts: " + "; ".join(parts)


def model_and_options(
    args: argparse.Namespace,
    period: float,
    lock: str,
    step: float,
    period_bounds: tuple[float, float] | None = None,
) -> tuple[str, str | None, Biped, GaitOptions]:
    """The model (URDF path, a reduced robot's URDF text or None, the Biped) and the
    problem options of the parsed arguments (optimize's, or the atlas'), printing the
    model's adjustments and limits unless --quiet."""
    urdf, generated, reduced = _model_urdf(args)
    limits = tolerances(args)
    biped = Biped.from_urdf(urdf, limits) if generated is None else Biped(generated, urdf, limits)
    biped.adjustments += reduced  # the legs' averaging, recorded with the model's own
    if not args.quiet:
        for adjustment in biped.adjustments:
            print(adjustment)
    options = GaitOptions(
        period=period,
        step_length=step,
        slope=float(np.radians(args.slope)),
        lock_knee=lock,
        weights=tuple(args.weights),
        segments=args.segments,
        clearance=args.clearance != "off",
        period_bounds=period_bounds,
        objective=args.objective,
        continuous_clearance=args.clearance == "continuous",
        knee_range=args.knee_range == "pi",
        limits=actuator_limits(biped, args.limits, args.torque_limit),
        friction=args.friction,
        min_normal_force=args.min_normal_force,
        row_scale=args.row_scale,
    )
    if options.limits is not None and not args.quiet:
        print(options.limits.describe())
    return urdf, generated, biped, options


@command("pinbiped.optimize")
def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry: 0 converged, 1 not converged, 2 bad input."""
    args = _parser().parse_args(argv)
    try:
        free = args.period.strip().lower() == "free"
        if args.period_bounds is not None and not free:
            raise InputError("--period-bounds is for --period free (a fixed period has none)")
        lo, hi = DEFAULT_PERIOD_BOUNDS if args.period_bounds is None else args.period_bounds
        periods = [min(max(0.6, lo), hi)] if free else parse_periods(args.period)
        locks = parse_locks(args.lock_knee)
        check_output_dir(args.out)
        html = html_path(args.html, args.out / "gait.html", (args.out / "gait.json",))
        urdf, generated, biped, options = model_and_options(
            args, periods[0], locks[0], args.step_length, (lo, hi) if free else None
        )
        if html is not None and html.resolve() == Path(urdf).resolve():
            raise InputError(f"--html {html}: that is the run's URDF; give another file")
        sweep = len(periods) > 1 or len(locks) > 1
        if args.restarts is None:
            args.restarts = 2 if sweep else 0
        if (
            args.restarts < 0
            or (args.workers is not None and args.workers < 1)
            or args.max_iterations < 1
        ):
            raise InputError("--restarts must be >= 0, --workers and --max-iterations >= 1")
        cores = os.cpu_count() or 1
        if args.workers is not None and args.workers > cores:
            raise InputError(f"--workers {args.workers}: more than this machine's {cores} cores")
        if not sweep and args.dask is not None:
            raise InputError("--dask is for sweeps (several periods or knee locks)")
        starts_workers = args.workers  # None: one per free core
        if args.workers is None:
            args.workers = os.cpu_count() or 1
        problem = GaitProblem(biped, options)
        problem.initial_guess()  # reachability of the step, before any work
        if sweep:
            if free:
                raise InputError("--period free is for one gait, not a sweep of --lock-knee")
            if args.html is not None:
                raise InputError("--html is for one gait; view a sweep's runs with pinbiped.view")
            try:
                return _sweep(args, urdf, generated, options, periods, locks)
            except KeyboardInterrupt:
                print(
                    "pinbiped.optimize: interrupted; no sweep.json written (any gait file in "
                    "runs/ is complete)",
                    file=sys.stderr,
                )
                return 130
    except PinbipedError as exc:
        return report("pinbiped.optimize", exc)
    commit, late = Commit(), False  # the run's files renamed with no signal between them
    robot = None if generated is None else urdf  # a reduced robot's URDF, written here
    try:
        with commit, _robot_source(urdf, generated) as source:  # renamed in with gait.json
            if args.restarts:
                solution, starts = solve_best(
                    problem, source, args.restarts, args.workers, args.max_iterations
                )
                if not args.quiet:
                    print(_starts_summary(starts, solution.objective, options.objective))
            else:
                solution = solve_problem(
                    problem, maxiter=args.max_iterations, workers=starts_workers
                )
            gait = solution.gait(urdf)
            path = args.out / "gait.json"
            page = None
            if html is not None:
                from .viewer import GaitScene

                page = GaitScene(gait, urdf=source).html()
            with replacing(path) as tmp, _staged(html) as page_tmp:
                gait.write(tmp)
                if page_tmp is not None and page is not None:
                    page_tmp.write_text(page, encoding="utf-8")
                commit.begin()  # renamed: the page, gait.json, the URDF
    except KeyboardInterrupt:
        if not commit.done:
            print("pinbiped.optimize: interrupted; no gait.json written", file=sys.stderr)
            return 130
        late = True  # between the renames' end and the try's
    except (ExecutorError, SolverError) as exc:
        print(f"pinbiped.optimize: {exc}; no gait.json written", file=sys.stderr)
        return 1
    except PinbipedError as exc:  # an output that cannot be written
        return report("pinbiped.optimize", exc)
    if commit.held or late:
        written = [str(p) for p in (html, path) if p is not None]
        what = ", ".join(written) + ("" if robot is None else f" and {robot}")
        print(f"pinbiped.optimize: interrupted; {what} written whole", file=sys.stderr)
        return 130
    if not args.quiet:
        print(_summary(gait, path))
        if html is not None:
            print(f"wrote {html}")
    return 0 if gait.solver.success else 1


@contextlib.contextmanager
def _staged(path: str | Path | None) -> Iterator[Path | None]:
    """A temporary name beside ``path`` (:func:`~pinbiped.files.replacing`), renamed onto it
    when the block ends without error, so that a failed or interrupted run leaves the
    previous file (a robot's reduced URDF, which an earlier gait.json in the folder names;
    the --html page); None for no path (a URDF the user gave, no --html)."""
    if path is None:
        yield None
        return
    with replacing(path) as tmp:
        yield tmp


@contextlib.contextmanager
def _robot_source(urdf: str, generated: str | None) -> Iterator[str]:
    """The URDF the run's workers load: a robot's reduced URDF text (``generated``) written
    to :func:`_staged`'s temporary name beside ``urdf`` and renamed onto it when the block
    ends without error; ``urdf`` itself for a URDF the user gave."""
    with _staged(None if generated is None else urdf) as staged:
        if staged is None or generated is None:
            yield urdf
            return
        staged.write_text(generated, encoding="utf-8")
        yield str(staged)


class _NoPointError(Exception):
    """A sweep whose executor was lost before any point was solved."""


def _sweep(
    args: argparse.Namespace,
    urdf: str,
    generated: str | None,
    base: GaitOptions,
    periods: list[float],
    locks: list[str],
) -> int:
    lost = None
    try:
        with _robot_source(urdf, generated) as source:
            try:
                points = run_sweep(
                    source,
                    base,
                    periods,
                    locks,
                    restarts=args.restarts,
                    workers=args.workers,
                    dask_address=args.dask,
                    quiet=args.quiet,
                    tolerances=tolerances(args),
                )
            except SweepLostError as exc:
                lost, points = exc, exc.points
                if not points:
                    raise _NoPointError(exc.reason) from None
    except _NoPointError as exc:
        print(f"pinbiped.optimize: {exc}; no point finished", file=sys.stderr)
        return 1
    path = write_sweep(urdf, points, args.out, lost.missing if lost else (), tolerances(args))
    if not args.quiet:
        for pt in points:
            flag = "" if pt.success else "  NOT converged"
            minimised = (
                ""
                if base.objective == "torque"
                else f"  {OBJECTIVE_NAMES[base.objective]} = {pt.objective:.8g}"
            )
            print(
                f"T = {pt.options.period:.3f} s  {pt.options.lock_knee:<6}  J = {pt.J:.8f}"
                f"{minimised}  ({pt.start}){flag}"
            )
        print(f"wrote {path}, {args.out / 'J_vs_T.png'} and {len(points)} gait files")
    if lost is not None:
        print(
            f"pinbiped.optimize: {lost.reason}; kept the {len(points)} points solved by then"
            + (f", {len(lost.missing)} not solved (sweep.json's missing)" if lost.missing else ""),
            file=sys.stderr,
        )
        return 1
    return 0 if all(pt.success for pt in points) else 1


if __name__ == "__main__":
    raise SystemExit(main())
