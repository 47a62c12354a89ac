"""The biped: a URDF loaded into Pinocchio, its angle conventions and foot exchange.

Two Pinocchio models are built from one URDF:

* ``model``: the swing-phase chain, stance ankle pinned to the world origin
  (nq = nv = 4, one angle per revolute joint);
* ``impact_model``: the same chain on a free sagittal base (prismatic x, then
  prismatic z) at the stance foot, for the toe impact (nq = nv = 6).

Angles are the paper's absolute link angles θ (benchmark conventions: from +z,
positive toward +x, about +y); joint coordinates q are Pinocchio's. They are
related by the affine map θ = S q + θ_off, worked out from the model at q = 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
import pinocchio as pin

from .errors import ModelError

__all__ = ["Biped", "LinkParameters", "exchange_angles", "exchange_rates"]

N_LINKS = 4
TOE_FRAME = "swing_toe"
_PLANE_TOL = 1e-9


def exchange_angles(theta: np.ndarray) -> np.ndarray:
    """Foot exchange of the angles, Eq. (4): θ+ = (θ4 - π, θ3 - π, θ2 + π, θ1 + π) [rad].

    This is the branch on which no link turns a full revolution in a step.
    """
    theta = np.asarray(theta, dtype=float)
    return theta[::-1] + np.array([-np.pi, -np.pi, np.pi, np.pi])


def exchange_rates(dtheta: np.ndarray) -> np.ndarray:
    """Relabelling of the link rates at the foot exchange: (θ4', θ3', θ2', θ1') [rad/s]."""
    return np.asarray(dtheta, dtype=float)[::-1].copy()


@dataclass(frozen=True)
class LinkParameters:
    """Inertial parameters of one link, in the paper's notation (Table 1).

    Attributes:
        name: URDF link name.
        length: l_i, joint to joint (or joint to toe) [m].
        mass: m_i [kg].
        com_from_upper_joint: a_i, distance of the centre of mass from the
            link's upper joint (knee for a shank, hip for a thigh) [m].
        inertia: I_i, about the centre of mass and the sagittal axis [kg m^2].
    """

    name: str
    length: float
    mass: float
    com_from_upper_joint: float
    inertia: float


class Biped:
    """A planar 4-link biped loaded from a URDF.

    Args:
        urdf_xml: The URDF text.
        source: Where it came from (a path as given, for reports).
    """

    def __init__(self, urdf_xml: str, source: str = "<string>") -> None:
        self.source = source
        try:
            self.model = pin.buildModelFromXML(urdf_xml)
            base = pin.JointModelComposite(2)
            base.addJoint(pin.JointModelPX())
            base.addJoint(pin.JointModelPZ())
            self.impact_model = pin.buildModelFromXML(urdf_xml, base)
        except (RuntimeError, ValueError) as exc:
            raise ModelError(f"{source}: not a URDF Pinocchio can read ({exc})") from exc
        self.data = self.model.createData()
        self.impact_data = self.impact_model.createData()
        # Zero gravity: RNEA(q, 0, a) is then M(q) a (mass-matrix derivatives).
        self.impact_inertial_model = pin.Model(self.impact_model)
        self.impact_inertial_model.gravity.linear = np.zeros(3)
        self.impact_inertial_data = self.impact_inertial_model.createData()
        self._check_chain()
        self.toe_id = self.model.getFrameId(TOE_FRAME)
        self.impact_toe_id = self.impact_model.getFrameId(TOE_FRAME)
        self.axis_sign, self.theta_offset, self._points = self._conventions()
        # θ = S q + θ_off with S lower-triangular (each link turns with all joints below it).
        self.S = np.tril(np.ones((N_LINKS, N_LINKS))) * self.axis_sign[None, :]
        self.S_inv = np.linalg.inv(self.S)

    @classmethod
    def from_urdf(cls, path: str | Path) -> Biped:
        """Load a biped from a URDF file."""
        path = Path(path)
        try:
            xml = path.read_text(encoding="utf-8")
        except OSError as exc:
            raise ModelError(f"{path}: cannot read the URDF ({exc.strerror})") from exc
        except UnicodeDecodeError:
            raise ModelError(f"{path}: not a text file, expected URDF (XML)") from None
        return cls(xml, source=str(path))

    # -- validation -----------------------------------------------------------------

    def _check_chain(self) -> None:
        model = self.model
        if model.nq != N_LINKS or model.nv != N_LINKS or model.njoints != N_LINKS + 1:
            raise ModelError(
                f"{self.source}: expected a chain of exactly 4 revolute joints "
                f"(stance ankle, stance knee, hip, swing knee), found nq = {model.nq} "
                f"in joints {list(model.names)[1:]}"
            )
        for j in range(1, model.njoints):
            if model.parents[j] != j - 1:
                raise ModelError(f"{self.source}: joint {model.names[j]!r} branches off the chain")
            if model.joints[j].shortname() not in ("JointModelRY", "JointModelRevoluteUnaligned"):
                raise ModelError(
                    f"{self.source}: joint {model.names[j]!r} is "
                    f"{model.joints[j].shortname()}, expected a revolute joint"
                )
        if not model.existFrame(TOE_FRAME):
            raise ModelError(
                f"{self.source}: no {TOE_FRAME!r} frame (a link fixed to the swing shank"
                " at the toe)"
            )
        if self.model.frames[self.model.getFrameId(TOE_FRAME)].parentJoint != N_LINKS:
            raise ModelError(f"{self.source}: {TOE_FRAME!r} is not attached to the swing shank")
        if model.inertias[0].mass > 0.0:
            raise ModelError(
                f"{self.source}: the root link (the stance foot) has mass "
                f"{model.inertias[0].mass:g} kg; it must be massless (lump a foot into the shank)"
            )
        for j in range(1, model.njoints):
            inertia = model.inertias[j]
            if not inertia.mass > 0.0:
                raise ModelError(
                    f"{self.source}: link of joint {model.names[j]!r} has mass "
                    f"{inertia.mass} kg, expected > 0"
                )
            moments = np.linalg.eigvalsh(inertia.inertia)
            tol = 1e-12 * max(1.0, moments.max())
            if moments.min() <= 0.0 or 2 * moments.max() > moments.sum() + tol:
                raise ModelError(
                    f"{self.source}: link of joint {model.names[j]!r} has principal moments of "
                    f"inertia {np.round(moments, 8).tolist()} kg m^2; expected all > 0 and each "
                    "at most the sum of the other two (triangle inequality)"
                )

    def _conventions(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Axis signs, angle offsets and joint/toe points at q = 0, in the x-z plane."""
        model, data = self.model, self.data
        q0 = np.zeros(N_LINKS)
        pin.forwardKinematics(model, data, q0)
        pin.updateFramePlacements(model, data)
        signs = np.zeros(N_LINKS)
        points = np.zeros((N_LINKS + 1, 3))
        for j in range(1, N_LINKS + 1):
            placement = data.oMi[j]
            axis = placement.rotation @ _joint_axis(model.joints[j])
            if abs(abs(axis[1]) - 1.0) > _PLANE_TOL or abs(placement.translation[1]) > _PLANE_TOL:
                raise ModelError(
                    f"{self.source}: joint {model.names[j]!r} has axis {np.round(axis, 6)} at "
                    f"y = {placement.translation[1]:.3g} m; expected the axis along ±y and "
                    "every joint in the x-z plane"
                )
            signs[j - 1] = np.sign(axis[1])
            points[j - 1] = placement.translation
        points[N_LINKS] = data.oMf[self.model.getFrameId(TOE_FRAME)].translation
        if abs(points[N_LINKS, 1]) > _PLANE_TOL:
            raise ModelError(f"{self.source}: the toe is off the x-z plane")
        d = np.diff(points, axis=0)
        lengths = np.linalg.norm(d, axis=1)
        if np.any(lengths < 1e-6):
            raise ModelError(f"{self.source}: a link has zero length: {lengths} m")
        # Wrapped to [-π/2, 3π/2): up-pointing links near 0, hanging ones near π.
        offsets = np.mod(np.arctan2(d[:, 0], d[:, 2]) + np.pi / 2, 2 * np.pi) - np.pi / 2
        return signs, offsets, points

    # -- conventions ----------------------------------------------------------------

    def to_absolute(self, q: np.ndarray) -> np.ndarray:
        """Absolute link angles θ [rad] from joint coordinates q [rad]."""
        return self.S @ np.asarray(q, dtype=float) + self.theta_offset

    def to_joint(self, theta: np.ndarray) -> np.ndarray:
        """Joint coordinates q [rad] from absolute link angles θ [rad]."""
        return self.S_inv @ (np.asarray(theta, dtype=float) - self.theta_offset)

    def rates_to_joint(self, dtheta: np.ndarray) -> np.ndarray:
        """Joint rates (or accelerations) from absolute link rates (linear part of to_joint)."""
        return self.S_inv @ np.asarray(dtheta, dtype=float)

    def rates_to_absolute(self, dq: np.ndarray) -> np.ndarray:
        """Absolute link rates from joint rates."""
        return self.S @ np.asarray(dq, dtype=float)

    def torques_to_paper(self, tau: np.ndarray) -> np.ndarray:
        """Joint torques u (paper sign: about +y, on link i from link i-1) [N m]."""
        return self.axis_sign * np.asarray(tau, dtype=float)

    # -- kinematics -------------------------------------------------------------------

    def toe(self, theta: np.ndarray) -> np.ndarray:
        """Swing toe position (x, z) relative to the stance ankle [m]."""
        pin.framesForwardKinematics(self.model, self.data, self.to_joint(theta))
        return self.data.oMf[self.toe_id].translation[[0, 2]].copy()

    def points(self, theta: np.ndarray) -> np.ndarray:
        """Ankle, knee, hip, knee, toe positions (5 x 2, x and z) [m]."""
        return self._points_at(self.to_joint(theta))

    def link_vectors(self, q: np.ndarray) -> np.ndarray:
        """r_i = p_{i+1} - p_i (4 x 2, x and z) at joint coordinates q [m].

        Each turns with its own absolute angle alone: ∂r_i/∂θ_i = (r_iz, -r_ix) and
        ∂²r_i/∂θ_i² = -r_i, the curvature terms of the toe constraints.
        """
        return np.diff(self._points_at(q), axis=0)

    def _points_at(self, q: np.ndarray) -> np.ndarray:
        pin.framesForwardKinematics(self.model, self.data, q)
        pts = [self.data.oMi[j].translation[[0, 2]] for j in range(1, N_LINKS + 1)]
        pts.append(self.data.oMf[self.toe_id].translation[[0, 2]])
        return np.array(pts)

    @cached_property
    def links(self) -> tuple[LinkParameters, ...]:
        """The paper's l_i, m_i, a_i, I_i for each link, read from the model."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, np.zeros(N_LINKS))
        pts = self._points
        out = []
        for i in range(N_LINKS):
            inertia = model.inertias[i + 1]
            rot = data.oMi[i + 1].rotation
            com = data.oMi[i + 1].act(inertia.lever)
            upper = pts[i + 1] if i < 2 else pts[i]  # stance links point up the chain
            i_yy = (rot @ inertia.inertia @ rot.T)[1, 1]
            out.append(
                LinkParameters(
                    name=_body_name(model, i + 1),
                    length=float(np.linalg.norm(pts[i + 1] - pts[i])),
                    mass=float(inertia.mass),
                    com_from_upper_joint=float(np.linalg.norm(com - upper)),
                    inertia=float(i_yy),
                )
            )
        return tuple(out)

    @property
    def total_mass(self) -> float:
        """Sum of the link masses [kg]."""
        return float(sum(inertia.mass for inertia in self.model.inertias))

    def ground_reaction(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Force of the ground on the stance foot, F = m (a_com - g), (Fx, Fz) [N]."""
        pin.centerOfMass(self.model, self.data, q, v, a)
        return np.asarray(self.total_mass * (self.data.acom[0] - self.model.gravity.linear))[[0, 2]]

    @property
    def name(self) -> str:
        """The URDF robot name."""
        return str(self.model.name)


def _joint_axis(joint: pin.JointModel) -> np.ndarray:
    """Unit rotation axis of a revolute joint in its own frame."""
    if joint.shortname() == "JointModelRY":
        return np.array([0.0, 1.0, 0.0])
    return np.asarray(joint.extract().axis, dtype=float)


def _body_name(model: pin.Model, joint_id: int) -> str:
    """Name of the URDF link a joint moves (its first BODY frame)."""
    bodies = [f.name for f in model.frames if f.parentJoint == joint_id and f.type == pin.BODY]
    return str(bodies[0])
