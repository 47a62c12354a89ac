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

from .adjustments import (
    Adjustment,
    Tolerances,
    copy_chain,
    mirror_legs,
    sagittal_rotation,
    straighten_axes,
)
from .errors import ModelError
from .files import read_input
from .model_class import (
    build_models,
    check_chain,
    check_inertias,
    check_model_numbers,
    find_toe,
    joint_axis,
    parse_urdf,
    scaled_inertials,
)

__all__ = ["Biped", "LinkParameters", "exchange_angles", "exchange_rates"]

N_LINKS = 4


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
        com_from_upper_joint: a_i, position of the centre of mass along the
            link from its upper joint (knee for a shank, hip for a thigh) [m].
        inertia: I_i, about the centre of mass and the sagittal axis [kg m^2].
        com_forward: offset of the centre of mass from the link's line toward
            the front of the leg [m] (0 in the paper).
    """

    name: str
    length: float
    mass: float
    com_from_upper_joint: float
    inertia: float
    com_forward: float = 0.0


class Biped:
    """A planar 4-link biped loaded from a URDF.

    Args:
        urdf_xml: The URDF text.
        source: Where it came from (a path as given, for reports).
        tolerances: How far the URDF may be from the model class (parallel,
            horizontal axes; mirror legs) and still be made exact; the changes
            made are ``adjustments``.

    Raises:
        ModelError: the URDF is not a planar 4-link biped of the paper's class.

    Example:
        >>> from pinbiped import Biped, shipped_urdf
        >>> biped = Biped.from_urdf(shipped_urdf())  # the paper's Table 1
        >>> [(link.length, link.mass, link.inertia) for link in biped.links][:2]  # m, kg, kg m²
        [(0.45, 0.4, 0.067), (0.45, 0.8, 0.135)]
        >>> biped.total_mass  # [kg]
        2.4
    """

    def __init__(
        self, urdf_xml: str, source: str = "<string>", tolerances: Tolerances | None = None
    ) -> None:
        self.source, self.urdf_xml = source, urdf_xml
        self.tolerances = tolerances or Tolerances()
        robot = parse_urdf(urdf_xml, source)
        self.reduction = robot.reduction  # where a reduced robot's URDF came from, or None
        self.model, self.impact_model = build_models(urdf_xml, source)
        masses = robot.masses()
        check_model_numbers(self.model, sum(masses.values()), source)
        check_chain(self.model, source)
        check_inertias(self.model, source)
        self.toe_frame = find_toe(self.model, masses, source)
        self.toe_id = self.model.getFrameId(self.toe_frame)
        # Into the benchmark's frame: joint axes along ±y, stance ankle at the origin.
        rotation, axes = sagittal_rotation(self.model, self.tolerances, source)
        for model, first in ((self.model, 1), (self.impact_model, 2)):
            placement = model.jointPlacements[first]
            model.jointPlacements[first] = pin.SE3(rotation @ placement.rotation, np.zeros(3))
        self.data = self.model.createData()
        self.adjustments: list[Adjustment] = straighten_axes(
            self.model, [rotation @ a for a in axes], self.tolerances, source
        )
        self.axis_sign, self.theta_offset, self._points = self._conventions()
        names = [_body_name(self.model, j) for j in range(1, N_LINKS + 1)]
        #: The links fixed to the leg links that carry mass (a hip mass, a lumped trunk,
        #: feet): the masses a default solve continues in (:mod:`pinbiped.solver`).
        self.extra_links = {n for n, m in masses.items() if m > 0 and n not in names}
        self.adjustments += mirror_legs(
            self.model,
            self.toe_id,
            self._leg_parameters(),
            self._points,
            names,
            self.tolerances,
            source,
        )
        if self.adjustments:  # the impact model's chain is the swing model's
            copy_chain(self.model, self.impact_model, self.toe_frame)
            self.axis_sign, self.theta_offset, self._points = self._conventions()
        self._legs = self._leg_parameters()
        self.impact_data = self.impact_model.createData()
        # Zero gravity: RNEA(q, 0, a) is then M(q) a (mass-matrix derivatives).
        self.impact_inertial_model = pin.Model(self.impact_model)
        self.impact_inertial_model.gravity.linear = np.zeros(3)
        self.impact_inertial_data = self.impact_inertial_model.createData()
        self.impact_toe_id = self.impact_model.getFrameId(self.toe_frame)
        # θ = S q + θ_off with S lower-triangular (each link turns with all joints below it).
        self.S = np.tril(np.ones((N_LINKS, N_LINKS))) * self.axis_sign[None, :]
        self.S_inv = np.linalg.inv(self.S)

    @classmethod
    def from_urdf(cls, path: str | Path, tolerances: Tolerances | None = None) -> Biped:
        """Load a biped from a URDF file (see :class:`Biped` for ``tolerances``)."""
        return cls(read_input(path, "URDF", ModelError), str(path), tolerances)

    # -- conventions ----------------------------------------------------------------

    def _conventions(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Axis signs, angle offsets and joint/toe points (x, z) at q = 0."""
        model, data = self.model, self.data
        pin.framesForwardKinematics(model, data, np.zeros(N_LINKS))
        signs = np.array(
            [np.sign((data.oMi[j].rotation @ joint_axis(model.joints[j]))[1]) for j in range(1, 5)]
        )
        points = self._points_at(np.zeros(N_LINKS))
        lengths = np.linalg.norm(np.diff(points, axis=0), axis=1)
        if np.any(lengths < 1e-6):
            raise ModelError(
                f"{self.source}: link lengths {np.round(lengths, 9).tolist()} m (ankle, knee, hip,"
                " knee, toe in the plane); every link must have a length"
            )
        d = np.diff(points, axis=0)
        # Wrapped to [-π/2, 3π/2): up-pointing links near 0, hanging ones near π.
        offsets = np.mod(np.arctan2(d[:, 0], d[:, 1]) + np.pi / 2, 2 * np.pi) - np.pi / 2
        return signs, offsets, points

    def _leg_parameters(self) -> np.ndarray:
        """Per link (4 x 5): length, mass, COM along (from the upper joint) and forward, I_yy.

        At q = 0, in the benchmark frame [m, kg, m, m, kg m^2].
        """
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, np.zeros(N_LINKS))
        pts = self._points
        rows = []
        for i in range(N_LINKS):
            inertia = model.inertias[i + 1]
            rot = data.oMi[i + 1].rotation
            com = data.oMi[i + 1].act(inertia.lever)[[0, 2]]
            upper, lower = (pts[i + 1], pts[i]) if i < 2 else (pts[i], pts[i + 1])
            length = float(np.linalg.norm(lower - upper))
            down = (lower - upper) / length
            front = np.array([-down[1], down[0]])  # the leg's front, whichever way it points
            i_yy = (rot @ inertia.inertia @ rot.T)[1, 1]
            rows.append([length, inertia.mass, (com - upper) @ down, (com - upper) @ front, i_yy])
        return np.array(rows)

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

    def link_vectors_at(self, theta: np.ndarray) -> np.ndarray:
        """r_i at absolute angles θ (..., 4) -> (..., 4, 2) [m], without forward kinematics.

        In a planar chain each r_i turns rigidly with θ_i: r_i(θ) is r_i at
        q = 0 turned by θ_i - θ_i(q = 0) about +y. Vectorised over leading axes.
        """
        phi = np.asarray(theta, dtype=float) - self.theta_offset
        c, s = np.cos(phi), np.sin(phi)
        r0 = np.diff(self._points, axis=0)  # (4, 2) at q = 0
        return np.stack([c * r0[:, 0] + s * r0[:, 1], c * r0[:, 1] - s * r0[:, 0]], axis=-1)

    def _points_at(self, q: np.ndarray) -> np.ndarray:
        pin.framesForwardKinematics(self.model, self.data, q)
        pts = [self.data.oMi[j].translation[[0, 2]] for j in range(1, N_LINKS + 1)]
        pts.append(self.data.oMf[self.toe_id].translation[[0, 2]])
        return np.array(pts)

    @cached_property
    def links(self) -> tuple[LinkParameters, ...]:
        """The paper's l_i, m_i, a_i, I_i (and the COM's offset) for each link, from the model."""
        out = []
        for i in range(N_LINKS):
            length, mass, along, forward, inertia = (float(v) for v in self._legs[i])
            name = _body_name(self.model, i + 1)
            out.append(LinkParameters(name, length, mass, along, inertia, forward))
        return tuple(out)

    def with_extra_masses(self, fraction: float) -> Biped:
        """This biped with the mass and inertia of its ``extra_links`` times ``fraction``."""
        xml = scaled_inertials(self.urdf_xml, self.extra_links, fraction)
        return Biped(xml, f"{self.source} (extra masses x {fraction:g})", self.tolerances)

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


def _body_name(model: pin.Model, joint_id: int) -> str:
    """Name of the URDF link a joint moves (its first BODY frame)."""
    bodies = [f.name for f in model.frames if f.parentJoint == joint_id and f.type == pin.BODY]
    return str(bodies[0])
