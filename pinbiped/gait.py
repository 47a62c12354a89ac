"""The Gait result and its file, ``gait.json`` (format ``pinbiped.gait/1``).

Angles are the paper's absolute link angles in the benchmark conventions;
see ``benchmark-problem.md`` for every key and unit.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .adjustments import Tolerances
from .errors import InputError
from .files import load_json, read_input, write_json
from .impact import impact
from .limits import ActuatorLimits
from .model import N_LINKS, Biped
from .physical import friction_ratio
from .problem import LOCK_MODES, OBJECTIVES, GaitOptions, GaitProblem

__all__ = ["FORMAT", "Gait", "SolverInfo"]

#: The ``format`` of ``gait.json``.
FORMAT = "pinbiped.gait/1"
N_SAMPLES = 121  # includes every check time k T / 24


@dataclass(frozen=True)
class SolverInfo:
    """How the optimum was found (scipy ``trust-constr``)."""

    method: str
    success: bool
    status: int
    message: str
    iterations: int
    seconds: float
    constraint_violation: float
    optimality: float | None = None  # not in the contract: other writers may leave it out


@dataclass
class Gait:
    """One optimal periodic gait: the contents of ``gait.json`` (format ``pinbiped.gait/1``).

    Attributes:
        model: The link parameters, the URDF's path, tolerances and adjustments.
        problem: The options solved for, the weights, J with the lock torques, the
            mechanical work [J] and the cost of transport [-].
        solver: How the solve went (success, iterations, seconds, message).
        J: The minimised Eq. (7), Σ k_wi ∫ u_i² dt [N² m² s].
        knots: θ and its first three derivatives at each knot [rad, rad/s, rad/s²,
            rad/s³]: the exact trajectory.
        samples: 121 samples over the step: ``t`` [s], ``theta`` [rad], rates,
            accelerations, ``torque`` u1..u4 [N m], the toe path [m] and the ground
            reaction on the stance foot [N].
        impact: The impulse on the new stance toe [N s], link rates before and after
            [rad/s], the kinetic energy lost [J].
        verification: The forward-dynamics check of the plan (the paper's Fig. 10).
        ground: The friction the gait needs and its margins.
        physical: What binds of the limits, and how much of each the gait uses.

    Example:
        >>> import pinbiped
        >>> gait = pinbiped.solve(period=0.6).gait(urdf=str(pinbiped.shipped_urdf()))
        >>> gait.samples["torque"].shape  # 121 times, u1..u4 [N m]
        (121, 4)
        >>> round(gait.impact["kinetic_energy_loss"], 6)  # [J]
        0.836285
        >>> gait.write("results/gait.json")  # doctest: +SKIP
    """

    model: dict[str, Any]
    problem: dict[str, Any]
    solver: SolverInfo
    J: float
    knots: dict[str, np.ndarray]
    samples: dict[str, np.ndarray]
    impact: dict[str, Any]
    verification: dict[str, float | None] = field(default_factory=dict)
    ground: dict[str, Any] = field(default_factory=dict)
    physical: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def from_solution(
        cls, problem: GaitProblem, x: np.ndarray, solver: SolverInfo, urdf: str
    ) -> Gait:
        """Evaluate the trajectory of decision vector x and everything reported about it."""
        biped, opt = problem.biped, problem.options
        knots = problem.knots(x)
        t = np.linspace(0.0, opt.period, N_SAMPLES)
        basis = problem.basis
        coef = problem.coefficients(x)
        theta, dtheta, ddtheta = (basis.evaluate(coef, t, d) for d in range(3))
        theta_e, rate_e = knots[-1, 0], knots[-1, 1]
        hit = impact(biped, theta_e, rate_e, opt.lock_knee)
        reaction = _ground_reaction(biped, theta, dtheta, ddtheta)
        return cls(
            model=_model_dict(biped, urdf),
            problem=_problem_dict(opt)
            | {
                "objective_weights": problem.weights.tolist(),
                "J_with_lock_torques": problem.torque_cost(x, np.asarray(opt.weights, dtype=float)),
                # Σ k_wi ∫ |u_i q_i'| dt [J] by the objective's quadrature, and per weight and
                # distance.
                "mechanical_work": problem.mechanical_work(x),
                "cost_of_transport": problem.cost_of_transport(x),
            },
            solver=solver,
            J=problem.torque_cost(x),
            knots={
                "t": basis.knot_times,
                "theta": knots[:, 0],
                "dtheta": knots[:, 1],
                "ddtheta": knots[:, 2],
                "dddtheta": knots[:, 3],
            },
            samples={
                "t": t,
                "theta": theta,
                "dtheta": dtheta,
                "ddtheta": ddtheta,
                "torque": problem.torques(t, x),
                "toe": np.array([biped.toe(th) for th in theta]),
                "ground_reaction": reaction,
            },
            impact={
                "impulse": hit.impulse,
                "velocity_before": hit.velocity_before,
                "velocity_after": hit.velocity_after,
                "kinetic_energy_loss": hit.kinetic_energy_loss,
                "knee_impulses": hit.knee_impulses,
                "stance_foot_velocity_after": hit.foot_velocity,
            },
            ground=_with_margins(
                _ground_contact(problem.normal, reaction, hit.impulse, hit.foot_velocity),
                opt.friction,
                opt.min_normal_force,
            ),
            physical=problem.physical.report(x) if problem.physical.n_rows else {},
        )

    def to_dict(self) -> dict[str, Any]:
        """The JSON document (lists of floats)."""
        return _plain(
            {
                "format": FORMAT,
                "model": self.model,
                "problem": self.problem,
                "solver": asdict(self.solver),
                "J": self.J,
                "knots": self.knots,
                "samples": self.samples,
                "impact": self.impact,
                "verification": self.verification,
                "ground": self.ground,
            }
            | ({"physical": self.physical} if self.physical else {})
        )

    def write(self, path: str | Path) -> Path:
        """Write ``gait.json`` atomically (no half-written file on failure)."""
        return write_json(path, self.to_dict())

    @classmethod
    def read(cls, path: str | Path) -> Gait:
        """Read a ``gait.json``; :class:`~pinbiped.errors.InputError` if it is not one."""
        path = Path(path)
        doc = load_json(read_input(path, "gait file"), str(path))
        found = doc.get("format") if isinstance(doc, dict) else None
        if isinstance(found, str) and found.startswith("pinbiped.gait/") and found != FORMAT:
            raise InputError(f"{path}: gait format {found!r}; this pinbiped reads {FORMAT!r}")
        if found != FORMAT:
            raise InputError(f"{path}: not a gait file (expected format {FORMAT!r})")
        try:
            return _from_document(cls, doc)
        except _MalformedError as exc:
            raise InputError(f"{path}: malformed gait file: {exc}") from None

    def check_model(self, biped: Biped, urdf: str | Path) -> None:
        """InputError unless ``biped`` (from ``urdf``) is the model this gait was solved for:
        every number of ``model.links`` (lengths, masses, centres of mass, inertias) to
        1e-9 relative."""
        origin = self.model.get("reduced_from")
        if origin is not None and biped.reduction is not None and origin != biped.reduction:
            raise InputError(
                f"{urdf}: the robot it was reduced from (its pinbiped-reduction comment) is not "
                "the gait's model.reduced_from; give the URDF the gait was solved for (--urdf)"
            )
        links = self.model.get("links")
        if not isinstance(links, list) or len(links) != len(biped.links):
            return  # another writer's file that does not say: nothing to compare
        for mine, theirs in zip(links, biped.links, strict=True):
            if not isinstance(mine, dict):
                return
            for key, value in asdict(theirs).items():
                given = mine.get(key)
                comparable = isinstance(value, float) and isinstance(given, (int, float))
                if comparable and abs(given - value) > 1e-9 * max(abs(value), 1e-3):
                    raise InputError(
                        f"{urdf}: {theirs.name} {key} {value:.6g} differs from the gait's "
                        f"{given:.6g}; give the URDF the gait was solved for (--urdf)"
                    )

    def inputs(self, path: str | Path) -> tuple[Path, ...]:
        """The files a command reading this gait (from ``path``) reads: the gait file and
        its model URDF where it may be found; an output must not replace them."""
        urdf = self.model.get("urdf") if isinstance(self.model, dict) else None
        found = [Path(path)]
        if isinstance(urdf, str) and urdf:
            folder = Path(path).parent
            found += [Path(urdf), folder / urdf, folder / Path(urdf).name]
        return tuple(found)

    def tolerances(self) -> Tolerances:
        """The loading tolerances the gait's model was made exact with (defaults if unsaid)."""
        recorded = self.model.get("tolerances")
        return Tolerances(**recorded) if isinstance(recorded, dict) else Tolerances()

    def options(self) -> GaitOptions:
        """The problem options this gait was solved with."""
        p = self.problem
        return GaitOptions(
            period=p["period"],
            step_length=p["step_length"],
            slope=p["slope"],
            lock_knee=p["lock_knee"],
            weights=tuple(p["weights"]),
            segments=p["segments"],
            clearance=bool(p.get("clearance", True)),
            period_bounds=None if p.get("period_bounds") is None else tuple(p["period_bounds"]),
            objective=str(p.get("objective", "torque")),
            extra_times=tuple(float(v) for v in p.get("extra_check_times", [])),
            continuous_clearance=bool(p.get("clearance_continuous", False)),
            knee_range=bool(p.get("knee_range", False)),
            ground_rows=bool(p.get("ground_rows", False)),
            limits=None if p.get("limits") is None else ActuatorLimits.from_dict(p["limits"]),
            friction=None if p.get("friction") is None else float(p["friction"]),
            min_normal_force=float(p.get("min_normal_force", 0.0)),
        )


class _MalformedError(Exception):
    """A gait document whose structure breaks the contract (message: where)."""


def _section(doc: dict[str, Any], key: str) -> dict[str, Any]:
    value = doc.get(key)
    if not isinstance(value, dict):
        raise _MalformedError(f"{key!r} must be an object")
    return value


def _number(section: dict[str, Any], key: str, where: str) -> float:
    value = section.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
        raise _MalformedError(f"{where}.{key} must be a finite number, got {value!r}")
    return float(value)


def _arrays(
    section: dict[str, Any],
    keys: tuple[str, ...],
    where: str,
    width: int | None,
    rows: int | None = None,
) -> dict[str, np.ndarray]:
    out = {}
    for key in keys:
        try:
            raw = np.asarray(section[key])
        except (KeyError, TypeError, ValueError):
            raise _MalformedError(f"{where}.{key} must be a list of numbers") from None
        if raw.dtype.kind not in "iuf":  # strings ("0.5"), booleans, ragged or nested objects
            raise _MalformedError(f"{where}.{key} must hold numbers only")
        arr = raw.astype(float)
        shape_ok = arr.ndim == (1 if width is None else 2) and (
            width is None or arr.shape[1] == width
        )
        if not shape_ok or (rows is not None and len(arr) != rows) or not np.all(np.isfinite(arr)):
            raise _MalformedError(
                f"{where}.{key} has shape {arr.shape}, expected rows of {width or 1}"
            )
        out[key] = arr
    return out


def _numbers(section: dict[str, Any], key: str, count: int) -> None:
    value = section.get(key)
    if not (
        isinstance(value, list)
        and len(value) == count
        and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
        and np.all(np.isfinite(value))
    ):
        raise _MalformedError(f"problem.{key} must be a list of {count} finite numbers")


_SOLVER_TYPES: dict[str, tuple[type, ...]] = {
    "method": (str,),
    "success": (bool,),
    "status": (int,),
    "message": (str,),
    "iterations": (int,),
    "seconds": (int, float),
    "constraint_violation": (int, float),
    "optimality": (int, float, type(None)),
}


def _solver_info(solver: dict[str, Any]) -> SolverInfo:
    """The solver section, each field of its type (a bool is not an int here)."""
    known: dict[str, Any] = {}
    for key, types in _SOLVER_TYPES.items():
        if key not in solver:
            if key == "optimality":
                continue
            raise _MalformedError(f"solver.{key} is missing")
        value = solver[key]
        a_bool_as_number = isinstance(value, bool) and bool not in types
        if not isinstance(value, types) or a_bool_as_number:
            raise _MalformedError(f"solver.{key} must be {types[0].__name__}, got {value!r}")
        known[key] = value
    return SolverInfo(**known)


def _from_document(cls: type[Gait], doc: dict[str, Any]) -> Gait:
    """Check the structure of a gait document (the contract's keys and shapes) and load it."""
    model, problem, solver = (
        _section(doc, "model"),
        _section(doc, "problem"),
        _section(doc, "solver"),
    )
    if not isinstance(model.get("urdf"), str) or not isinstance(model.get("links"), list):
        raise _MalformedError("model.urdf must be a path and model.links a list")
    _check_tolerances(model)
    for key in ("period", "step_length", "slope"):
        _number(problem, key, "problem")
    segments = problem.get("segments")
    if isinstance(segments, bool) or not isinstance(segments, int) or segments < 1:
        raise _MalformedError(f"problem.segments must be a positive integer, got {segments!r}")
    if problem.get("lock_knee") not in LOCK_MODES:
        raise _MalformedError(f"problem.lock_knee must be one of {', '.join(LOCK_MODES)}")
    _numbers(problem, "weights", N_LINKS)
    if problem.get("period_bounds") is not None:
        _numbers(problem, "period_bounds", 2)
    if not isinstance(problem.get("clearance", True), bool):
        raise _MalformedError(
            f"problem.clearance must be true or false, got {problem['clearance']!r}"
        )
    for key in ("clearance_continuous", "knee_range", "ground_rows"):
        if not isinstance(problem.get(key, False), bool):
            raise _MalformedError(f"problem.{key} must be true or false, got {problem[key]!r}")
    times = problem.get("extra_check_times", [])
    if not isinstance(times, list):
        raise _MalformedError("problem.extra_check_times must be a list of fractions of T")
    _numbers(problem | {"extra_check_times": times}, "extra_check_times", len(times))
    if problem.get("limits") is not None:
        try:
            ActuatorLimits.from_dict(problem["limits"])
        except InputError as exc:
            raise _MalformedError(str(exc)) from None
    for key in ("friction", "min_normal_force"):
        if problem.get(key) is not None:
            _number(problem, key, "problem")
    if problem.get("objective", "torque") not in OBJECTIVES:
        raise _MalformedError(f"problem.objective must be one of {', '.join(OBJECTIVES)}")
    info = _solver_info(solver)
    knots_doc, samples_doc = _section(doc, "knots"), _section(doc, "samples")
    knots = _arrays(knots_doc, ("t",), "knots", None, segments + 1)
    knots |= _arrays(
        knots_doc, ("theta", "dtheta", "ddtheta", "dddtheta"), "knots", N_LINKS, segments + 1
    )
    samples = _arrays(samples_doc, ("t",), "samples", None)
    n = len(samples["t"])
    samples |= _arrays(samples_doc, ("theta", "dtheta", "ddtheta", "torque"), "samples", N_LINKS, n)
    samples |= _arrays(samples_doc, ("toe", "ground_reaction"), "samples", 2, n)
    verification = doc.get("verification", {})
    return cls(
        model=model,
        problem=problem,
        solver=info,
        J=_number(doc, "J", "gait"),
        knots=knots,
        samples=samples,
        impact=_section(doc, "impact"),
        verification=verification if isinstance(verification, dict) else {},
        ground=doc["ground"] if isinstance(doc.get("ground"), dict) else {},
        physical=doc["physical"] if isinstance(doc.get("physical"), dict) else {},
    )


def _check_tolerances(model: dict[str, Any]) -> None:
    """``model.tolerances``, if present: {"axis": rad, "mirror": relative}, both in range;
    ``model.adjustments``, if present: a list of {"what": str, "amount": number, "unit": str}."""
    made = model.get("adjustments", [])
    if not isinstance(made, list) or not all(
        isinstance(a, dict)
        and set(a) == {"what", "amount", "unit"}
        and isinstance(a["what"], str)
        and isinstance(a["unit"], str)
        and isinstance(a["amount"], (int, float))
        and not isinstance(a["amount"], bool)
        and bool(np.isfinite(a["amount"]))
        for a in made
    ):
        raise _MalformedError('model.adjustments must be a list of {"what", "amount", "unit"}')
    if model.get("reduced_from") is not None:
        from .robots import check_reduction

        try:
            check_reduction(model["reduced_from"], "model.reduced_from")
        except InputError as exc:
            raise _MalformedError(str(exc)) from None
    recorded = model.get("tolerances")
    if recorded is None:
        return
    if not isinstance(recorded, dict) or set(recorded) != {"axis", "mirror"}:
        raise _MalformedError('model.tolerances must be {"axis": rad, "mirror": relative}')
    for key in ("axis", "mirror"):
        _number(recorded, key, "model.tolerances")
    try:
        Tolerances(**recorded)
    except InputError as exc:
        raise _MalformedError(f"model.tolerances: {exc}") from None


def _model_dict(biped: Biped, urdf: str) -> dict[str, Any]:
    return {
        "name": biped.name,
        "urdf": urdf,
        "links": [asdict(link) for link in biped.links],
        "tolerances": biped.tolerances.as_dict(),
        "adjustments": [a.as_dict() for a in biped.adjustments],
    } | ({"reduced_from": biped.reduction} if biped.reduction is not None else {})


def _problem_dict(opt: GaitOptions) -> dict[str, Any]:
    return {
        "period": opt.period,
        "step_length": opt.step_length,
        "slope": opt.slope,
        "lock_knee": opt.lock_knee,
        "weights": list(opt.weights),
        "segments": opt.segments,
        "quadrature_points": opt.quadrature,
        "check_intervals": opt.checks,
        "clearance": opt.clearance,
        "period_bounds": None if opt.period_bounds is None else list(opt.period_bounds),
        "objective": opt.objective,
        "clearance_continuous": opt.continuous_clearance,
        "extra_check_times": list(opt.extra_times),
        "knee_range": opt.knee_range,
        "ground_rows": opt.ground_rows,
        "limits": None if opt.limits is None else opt.limits.as_dict(),
        "friction": opt.friction,
        "min_normal_force": opt.min_normal_force,
    }


def _ground_reaction(
    biped: Biped, theta: np.ndarray, dtheta: np.ndarray, ddtheta: np.ndarray
) -> np.ndarray:
    """Force of the ground on the stance foot, F = m (a_com - g), (Fx, Fz) [N]."""
    return np.array(
        [
            biped.ground_reaction(
                biped.to_joint(th), biped.rates_to_joint(dth), biped.rates_to_joint(ddth)
            )
            for th, dth, ddth in zip(theta, dtheta, ddtheta, strict=True)
        ]
    )


def _ground_contact(
    normal: np.ndarray, reaction: np.ndarray, impulse: np.ndarray, foot_velocity: np.ndarray
) -> dict[str, Any]:
    """Is the plan physical at the ground? Normal force and impulse >= 0, the old foot lifts.

    Along the ground normal (the slope's): the stance foot's reaction over the
    step [N], the impulse at the new stance toe [N s] and the old stance
    foot's speed away from the ground just after the impact [m/s]; with the
    friction each needs (tangential over normal) [-].
    """
    tangent = np.array([normal[1], -normal[0]])
    force_n, force_t = reaction @ normal, reaction @ tangent
    impulse_n, impulse_t = float(impulse @ normal), float(impulse @ tangent)
    lift = float(foot_velocity @ normal)
    scale = float(np.abs(reaction).max())  # the largest force of the step, and its impulse
    return {
        "min_normal_force": float(force_n.min()),
        # None where the gait needs a tangential force without a normal one (F_n <= 0)
        "max_friction_ratio": _finite(friction_ratio(force_n, force_t, scale).max()),
        "impulse_normal": impulse_n,
        "impulse_friction_ratio": _finite(
            friction_ratio(impulse_n, impulse_t, float(np.abs(impulse).max()))
        ),
        "stance_foot_lift_off_speed": lift,
        "feasible": bool(force_n.min() >= 0 and impulse_n >= 0 and lift >= 0),
    }


def _with_margins(ground: dict[str, Any], mu: float | None, f_min: float) -> dict[str, Any]:
    """With ``--friction``: μ and how far the gait stays from each contact limit, over the
    121 samples (>= 0 where met): μ minus the ratios, F_n - F_min [N], the lift-off [m/s]."""
    if mu is None:
        return ground
    ratios = (ground["max_friction_ratio"], ground["impulse_friction_ratio"])
    swing, hit = (None if r is None else mu - r for r in ratios)
    return ground | {
        "friction": mu,
        "friction_margin": swing,
        "impulse_friction_margin": hit,
        "normal_force_margin": ground["min_normal_force"] - f_min,
        "lift_off_margin": ground["stance_foot_lift_off_speed"],
    }


def _finite(value: Any) -> float | None:
    """A float, or None for an infinite one (JSON has no inf)."""
    value = float(value)
    return value if np.isfinite(value) else None


def _plain(obj: Any) -> Any:
    """Nested numpy arrays and scalars as JSON-ready lists and floats."""
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    return obj
