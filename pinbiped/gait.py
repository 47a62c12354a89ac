"""The Gait result and its file, ``gait.json`` (format ``pinbiped.gait/1``).

Angles are the paper's absolute link angles in the benchmark conventions;
see ``benchmark-problem.md`` for every key and unit.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from .errors import InputError
from .impact import impact
from .model import Biped
from .problem import GaitOptions, GaitProblem

__all__ = ["FORMAT", "Gait", "SolverInfo", "write_json"]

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
    optimality: float


@dataclass
class Gait:
    """One optimal periodic gait: the contents of ``gait.json``."""

    model: dict[str, Any]
    problem: dict[str, Any]
    solver: SolverInfo
    J: float
    knots: dict[str, np.ndarray]
    samples: dict[str, np.ndarray]
    impact: dict[str, Any]
    verification: dict[str, float | None] = field(default_factory=dict)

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
        return cls(
            model=_model_dict(biped, urdf),
            problem=_problem_dict(opt),
            solver=solver,
            J=problem.objective(x),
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
                "ground_reaction": _ground_reaction(biped, theta, dtheta, ddtheta),
            },
            impact={
                "impulse": hit.impulse,
                "velocity_before": hit.velocity_before,
                "velocity_after": hit.velocity_after,
                "kinetic_energy_loss": hit.kinetic_energy_loss,
                "knee_impulses": hit.knee_impulses,
                "stance_foot_velocity_after": hit.foot_velocity,
            },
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
            }
        )

    def write(self, path: str | Path) -> Path:
        """Write ``gait.json`` atomically (no half-written file on failure)."""
        return write_json(path, self.to_dict())

    @classmethod
    def read(cls, path: str | Path) -> Gait:
        """Read a ``gait.json``; :class:`InputError` if it is not one."""
        path = Path(path)
        try:
            doc = json.loads(path.read_text())
        except OSError as exc:
            raise InputError(f"{path}: cannot read ({exc.strerror})") from exc
        except json.JSONDecodeError as exc:
            raise InputError(f"{path}: not JSON ({exc.msg} at line {exc.lineno})") from exc
        if not isinstance(doc, dict) or doc.get("format") != FORMAT:
            raise InputError(f"{path}: not a gait file (expected format {FORMAT!r})")
        try:
            return cls(
                model=doc["model"],
                problem=doc["problem"],
                solver=SolverInfo(**doc["solver"]),
                J=float(doc["J"]),
                knots={k: np.asarray(v, dtype=float) for k, v in doc["knots"].items()},
                samples={k: np.asarray(v, dtype=float) for k, v in doc["samples"].items()},
                impact=doc["impact"],
                verification=doc.get("verification", {}),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"{path}: malformed gait file ({exc!r})") from exc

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
        )


def _model_dict(biped: Biped, urdf: str) -> dict[str, Any]:
    return {"name": biped.name, "urdf": urdf, "links": [asdict(link) for link in biped.links]}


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
    }


def _ground_reaction(
    biped: Biped, theta: np.ndarray, dtheta: np.ndarray, ddtheta: np.ndarray
) -> np.ndarray:
    """Force of the ground on the stance foot, F = m (a_com - g), (Fx, Fz) [N]."""
    model, data = biped.model, biped.data
    g = model.gravity.linear
    out = []
    for th, dth, ddth in zip(theta, dtheta, ddtheta, strict=True):
        q, v, a = biped.to_joint(th), biped.rates_to_joint(dth), biped.rates_to_joint(ddth)
        pin.centerOfMass(model, data, q, v, a)
        out.append(biped.total_mass * (data.acom[0] - g)[[0, 2]])
    return np.array(out)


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


def write_json(path: str | Path, doc: dict[str, Any]) -> Path:
    """Write a JSON document atomically: to a temporary file, then renamed."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(doc, fh, indent=1, allow_nan=False)
            fh.write("\n")
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes it private
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
