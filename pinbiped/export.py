"""A gait as joint trajectories for hardware or another simulator; ``python -m pinbiped.export``.

    python -m pinbiped.export GAIT_JSON --steps N --rate HZ [--format csv|npz] --out FILE

The planned step repeated ``N`` times, sampled at ``HZ`` from t = 0 to N T
inclusive: per sample the time [s], the step number, which leg stands (0 the
leg that stands in the first step, 1 the other: they alternate at each
touchdown), the stance foot's position (x along the walk, z up [m]; each step
one step length further along the ground) and, per joint of the gait's URDF
(named as in the file), its angle ``q_<joint>`` [rad] in the URDF's own joint
coordinates (signs and zero as in the file), rate ``dq_`` [rad/s],
acceleration ``ddq_`` [rad/s²] and torque ``tau_`` [N m] (Pinocchio's RNEA,
the URDF's sign). The URDF's joints are the model's roles (stance ankle,
stance knee, hip, swing knee): the physical leg each one drives is given by
the stance column. At a touchdown time (k T, in ``touchdown_times``) the
sample belongs to the new step (rates after the impact).

Also the hip's path (``hip_x``, ``hip_z`` [m]). For a reduced robot whose two
legs are known (its URDF's ``reduced_from``), every one-angle joint of the
whole robot gets the same four columns by its own name: each leg's hip pitch,
knee (and ankle pitch) from the 4-link angles, the leg given first standing in
step 0, the trunk upright, all other joints at the posture; torques NaN where
the model has none (locked joints, the swing leg's ankle); ``robot_joint_names``.

CSV: one header row, then one row per sample. NPZ: one array per column name,
``joint_names``, ``touchdown_times`` (and ``robot_joint_names``).
"""

from __future__ import annotations

import argparse
import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from .cli import Parser, check_output_file, command, report
from .errors import InputError, PinbipedError
from .files import replacing
from .gait import Gait
from .simulate import MAX_WALK_STEPS, load_plan

__all__ = ["FORMATS", "MAX_VALUES", "export_columns", "main"]

#: The file formats of the joint trajectories (``--format``).
FORMATS = ("csv", "npz")
#: The most samples times columns written (about 40 MB in NPZ, 120 MB of CSV text).
MAX_VALUES = 5_000_000
MAX_RATE = 100_000.0  # Hz
_ROBOT_JOINTS_BOUND = 64  # a whole robot's joints counted for the size bound (Talos: 32)


def export_columns(gait_path: str | Path, steps: int, rate: float) -> dict[str, np.ndarray]:
    """The columns of the export (see the module docstring), by name.

    Raises:
        InputError: for a bad gait file, steps outside 1..MAX_WALK_STEPS, a rate outside
            (0, MAX_RATE] Hz or more than MAX_VALUES values (samples x columns).
    """
    if isinstance(steps, bool) or not isinstance(steps, int) or not 1 <= steps <= MAX_WALK_STEPS:
        raise InputError(f"--steps must be an integer in 1..{MAX_WALK_STEPS}, got {steps!r}")
    if not (isinstance(rate, float | int) and 0 < rate <= MAX_RATE):
        raise InputError(f"--rate must be in (0, {MAX_RATE:g}] Hz, got {rate!r}")
    plan, gait = load_plan(gait_path)
    problem, x = plan.problem, plan.x
    period = problem.options.period
    count = int(np.floor(steps * period * rate + 1e-9)) + 1
    origin = gait.model.get("reduced_from")
    robot = isinstance(origin, dict) and bool(origin.get("other_leg"))
    width = 7 + 4 * problem.biped.model.nq + (4 * _ROBOT_JOINTS_BOUND if robot else 0)
    if count * width > MAX_VALUES:
        raise InputError(
            f"{count} samples ({steps} steps at {rate:g} Hz) of {width} columns: over "
            f"{MAX_VALUES} values; lower --steps or --rate"
        )
    t = np.arange(count) / rate
    step = np.minimum(np.floor(t / period + 1e-12).astype(int), steps - 1)
    local = t - step * period
    biped = problem.biped
    q, dq, ddq = (problem.joint_trajectory(local, x, d) for d in range(3))
    tau = np.array([pin.rnea(biped.model, biped.data, q[n], dq[n], ddq[n]) for n in range(count)])
    slope, length = problem.options.slope, problem.options.step_length
    along = np.array([np.cos(slope), -np.sin(slope)])  # downhill for a positive slope
    foot = step[:, None] * length * along[None, :] + 0.0  # no -0
    columns: dict[str, np.ndarray] = {
        "t": t,
        "step": step,
        "stance_leg": step % 2,
        "stance_foot_x": foot[:, 0],
        "stance_foot_z": foot[:, 1],
    }
    names = [str(n) for n in biped.model.names[1:]]
    for k, name in enumerate(names):
        for prefix, values in (("q", q), ("dq", dq), ("ddq", ddq), ("tau", tau)):
            columns[f"{prefix}_{name}"] = values[:, k]
    theta = [problem.basis.evaluate(problem.coefficients(x), local, d) for d in range(3)]
    links = biped.link_vectors_at(theta[0])  # (count, 4, 2): stance shank, stance thigh, ...
    hip = links[:, 0] + links[:, 1] + foot
    columns["hip_x"], columns["hip_z"] = hip[:, 0], hip[:, 1]
    columns["joint_names"] = np.array(names)
    columns["touchdown_times"] = period * np.arange(1, steps + 1)
    if robot and isinstance(origin, dict):
        u = biped.torques_to_paper(tau)
        whole = _robot_columns(origin, theta, u, step % 2)
        columns |= whole
        columns["robot_joint_names"] = np.array([k[2:] for k in whole if k.startswith("q_")])
    return columns


def _robot_columns(
    origin: dict[str, Any], theta: list[np.ndarray], u: np.ndarray, stance: np.ndarray
) -> dict[str, np.ndarray]:
    """The whole robot's joints (see :class:`pinbiped.robot_motion.RobotMotion`)."""
    from .robot_motion import RobotMotion

    out: dict[str, np.ndarray] = {}
    for name, values in RobotMotion(origin).joints(theta, u, stance).items():
        for prefix, column in zip(("q", "dq", "ddq", "tau"), values, strict=True):
            out[f"{prefix}_{name}"] = column
    return out


_NOT_PER_SAMPLE = ("joint_names", "robot_joint_names", "touchdown_times")  # NPZ only


def _csv(columns: dict[str, np.ndarray]) -> str:
    rows = {k: v for k, v in columns.items() if k not in _NOT_PER_SAMPLE}
    buffer = io.StringIO()
    buffer.write(",".join(rows) + "\n")
    table = np.column_stack([np.asarray(v, dtype=float) for v in rows.values()])
    integer = [k in ("step", "stance_leg") for k in rows]
    formats = ["%d" if i else "%.17g" for i in integer]
    np.savetxt(buffer, table, delimiter=",", fmt=formats)
    return buffer.getvalue()


def _parser() -> Parser:
    p = Parser(
        "python -m pinbiped.export",
        "Write a gait's joint trajectories (angles in the URDF's joint coordinates, rates, "
        "accelerations, torques) over several steps at a fixed rate, with the stance leg and "
        "foot of each step and the touchdown times, as CSV or NPZ.",
        done="written",
        failed=None,
    )
    p.add_gait()
    p.add_argument("--steps", type=int, default=4, help="steps to export (4)")
    p.add_argument("--rate", type=float, default=1000.0, help="samples per second [Hz] (1000)")
    p.add_argument(
        "--format", choices=FORMATS, help="csv or npz (default: from --out's suffix, else csv)"
    )
    p.add_argument("--out", type=Path, required=True, help="the file to write")
    p.add_argument("--quiet", action="store_true", help="print nothing")
    return p


@command("pinbiped.export")
def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry: 0 written, 2 bad input."""
    args: argparse.Namespace = _parser().parse_args(argv)
    fmt = args.format or ("npz" if args.out.suffix == ".npz" else "csv")
    try:
        check_output_file(args.out, "--out")
        for given in Gait.read(args.gait).inputs(args.gait):
            if given.resolve() == args.out.resolve():
                what = "the gait file itself" if given == Path(args.gait) else "the gait's URDF"
                raise InputError(f"--out is {what}")
        columns = export_columns(args.gait, args.steps, args.rate)
        with replacing(args.out) as tmp:
            if fmt == "csv":
                tmp.write_text(_csv(columns), encoding="utf-8")
            else:
                with open(tmp, "wb") as fh:
                    np.savez(fh, **columns)  # type: ignore[arg-type]
    except PinbipedError as exc:
        return report("pinbiped.export", exc)
    if not args.quiet:
        rows, joints = len(columns["t"]), len(columns["joint_names"])
        robot = len(columns.get("robot_joint_names", ()))
        whole = f" and the robot's {robot}" if robot else ""
        print(f"wrote {args.out} ({fmt}: {rows} samples of {joints} joints{whole})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
