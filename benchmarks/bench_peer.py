"""Peer benchmark: pinbiped's gait problem solved again by CasADi + IPOPT, in the same run.

Usage: ``python benchmarks/bench_peer.py [--quick] [--cases NAME,...] [--json FILE] [--runs N]``
(needs ``pip install casadi``, which bundles IPOPT; not a pinbiped dependency).

The peer is an independent implementation of the same nonlinear program in
CasADi symbolics (no Pinocchio inside the NLP):

* Dynamics: the planar 4-link chain in absolute angles θ1..θ4 (from +z toward
  +x, link unit vector e_i = (sin θ_i, cos θ_i) in (x, z)), by Lagrange:
  (u1-u2, u2-u3, u3-u4, u4) = M(θ) θ'' + C(θ, θ') + G(θ), g = 9.81 m/s², in
  closed form (:func:`inverse_dynamics`; checked against a derivation by
  CasADi's AD from the COM positions, :func:`lagrange_dynamics`). Each
  link's length, mass, COM (a_i along from its upper joint, ``com_forward``
  across toward the leg's front) and inertia about the COM are read from
  ``pinbiped.Biped.links``: composite rigid bodies, so a hip mass (a point mass
  fixed to the stance thigh in pinbiped's URDFs) is lumped in the stance thigh
  as Pinocchio lumps it.
* Impact: perfectly inelastic, new stance toe pinned, old stance foot free, the
  knees the lock keeps rigid through the impact (``RIGID``) held straight; the
  KKT system [[M6, -Aᵀ], [A, 0]] (v+, P) = (M6 v-, 0) of the free-base model
  (base x, z at the stance ankle, then θ1..θ4) solved symbolically (casadi.solve).
* NLP: per angle one 7th-order Hermite polynomial per subsection; decision
  variables the knot values θ^(k)(t_j) h^k, k = 0..3 (h = T / m), with the foot
  exchange θ(0) = exchange(θ(T)) (Eq. 4) and the knee locks substituted.
  J = Σ k_wi ∫ u_i² dt by Gauss-Legendre (a locked knee's weight 0); equalities:
  the toe at the step length along the ground at t = T, the cyclic rates
  θ'(0) = impact(θ(T), θ'(T)) (the rows independent of the locks); inequalities:
  toe height >= 0 at t_k = k T / 24, k = 1..23, knee flexion at k = 0..24 (rows
  that a lock makes vanish or that the foot exchange repeats are left out).
  Optionally T is a variable within bounds (J then depends on T; the
  constraints do not, the rate rows are kept at the nominal period).
* IPOPT options (``IPOPT_OPTIONS``): exact Hessian of the Lagrangian by
  CasADi's AD (``hessian_approximation = exact``), ``tol = 1e-8``,
  ``constr_viol_tol = 1e-10`` (pinbiped's stopping violation; it also caps
  IPOPT's relaxation of the inequality bounds, 1e-8 by default, which would
  otherwise let J drop by ~1e-7 below the feasible optimum),
  ``max_iter = 3000``, ``print_level = 0``, ``sb = yes``, everything else
  IPOPT's default (MUMPS, monotone barrier update), CasADi's SX virtual
  machine (no code generation). The start is pinbiped's initial guess,
  ``GaitProblem.initial_guess()`` through ``problem.knots`` (pinbiped's default
  solve, timed with its own default start: for a free period the fixed-period
  optimum, its solve included).

Before the table the script checks, per model, the peer's torques against
``pin.rnea`` and its impact map against ``pinbiped.impact.impact_kkt`` at random states,
and per case the peer's J and constraint values against pinbiped's
(``torque_cost``, ``equality``, ``clearance``, ``knee_flexion``) at pinbiped's
start and at pinbiped's solution. Then, per case, both solvers from the same
start: J [N² m² s], iterations, wall seconds of the solve alone (the peer's
symbolic set-up is not counted, as pinbiped's problem set-up is not), and the
IPOPT optimum evaluated in pinbiped's problem (J, max constraint violation).
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import os
import platform
import statistics
import sys
import time
from dataclasses import dataclass, replace
from math import factorial
from typing import Any

import casadi as ca
import numpy as np
import pinocchio as pin
from bench_solve import cpu  # this script's folder is on sys.path
from scipy.linalg import null_space

from pinbiped import Biped, GaitOptions, GaitProblem, biped_urdf, shipped_urdf
from pinbiped.impact import impact_kkt
from pinbiped.robots import robot_table
from pinbiped.solver import solve_problem
from pinbiped.urdf import TABLE1, LegTable, Segment

GRAVITY = 9.81  # m/s², along -z
N_LINKS = 4
N_DERIV = 4  # θ, θ', θ'', θ''' per knot
SHIFT = np.array([-np.pi, -np.pi, np.pi, np.pi])  # foot exchange: θ+ = θ-[::-1] + SHIFT
LOCKED = {"none": (), "stance": ((0, 1),), "both": ((0, 1), (2, 3))}  # θ_b ≡ θ_a
# Joints (0-based: 1 stance knee, 3 swing knee) rigid through the impact: the old swing
# knee is the new stance knee, which a "stance" lock keeps straight; the old one is released.
RIGID = {"none": (), "stance": (3,), "both": (1, 3)}
IPOPT_OPTIONS: dict[str, Any] = {
    "ipopt.hessian_approximation": "exact",
    "ipopt.tol": 1e-8,
    "ipopt.constr_viol_tol": 1e-10,
    "ipopt.max_iter": 3000,
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
}
DEFAULT_BOUNDS = (0.3, 1.5)  # s: period bounds of the free-period cases


# -- the model ------------------------------------------------------------------------------


@dataclass(frozen=True)
class PeerModel:
    """Per-link parameters of the planar chain, in the chain's own direction.

    Link i runs from joint p_{i-1} to p_i = p_{i-1} + l_i e_i (p_0 the stance
    ankle, p_4 the swing toe); its COM is at p_{i-1} + s_i e_i + r_i n_i with
    n_i = ∂e_i/∂θ_i = (cos θ_i, -sin θ_i).

    Attributes:
        length: l_i [m].
        mass: m_i [kg].
        along: s_i, COM from the link's chain-start joint along e_i [m].
        across: r_i, COM offset along n_i [m].
        inertia: I_i about the COM [kg m²].
    """

    length: np.ndarray
    mass: np.ndarray
    along: np.ndarray
    across: np.ndarray
    inertia: np.ndarray

    @classmethod
    def from_biped(cls, biped: Biped) -> PeerModel:
        """From ``Biped.links`` (a_i from the anatomically upper joint, com_forward to the front).

        Stance links point from their lower joint up (upper joint at the far
        end), so s_i = l_i - a_i; the leg's front is n_i for them and -n_i for
        the swing links, which point down the leg.
        """
        links = biped.links
        length = np.array([k.length for k in links])
        a = np.array([k.com_from_upper_joint for k in links])
        forward = np.array([k.com_forward for k in links])
        stance = np.array([True, True, False, False])
        return cls(
            length=length,
            mass=np.array([k.mass for k in links]),
            along=np.where(stance, length - a, a),
            across=np.where(stance, forward, -forward),
            inertia=np.array([k.inertia for k in links]),
        )


def _points(model: PeerModel, theta: ca.SX) -> tuple[list[ca.SX], list[ca.SX]]:
    """Joint points p_0..p_4 and link COMs (x, z) [m] at absolute angles θ."""
    joints, coms = [ca.SX.zeros(2)], []
    for i in range(N_LINKS):
        e = ca.vertcat(ca.sin(theta[i]), ca.cos(theta[i]))
        n = ca.vertcat(ca.cos(theta[i]), -ca.sin(theta[i]))
        coms.append(joints[-1] + model.along[i] * e + model.across[i] * n)
        joints.append(joints[-1] + model.length[i] * e)
    return joints, coms


def _mass_terms(model: PeerModel, theta: ca.SX) -> tuple[ca.SX, ca.SX, list[ca.SX]]:
    """By CasADi's AD of the COM positions: M(θ) (4 x 4), Σ m_i ∂c_i/∂θ (2 x 4), joint points."""
    joints, coms = _points(model, theta)
    jac = [ca.jacobian(c, theta) for c in coms]
    mass = ca.diag(ca.DM(model.inertia))
    linear = ca.SX.zeros(2, N_LINKS)
    for m_i, j in zip(model.mass, jac, strict=True):
        mass += m_i * j.T @ j
        linear += m_i * j
    return mass, linear, joints


def lagrange_dynamics(model: PeerModel) -> ca.Function:
    """u(θ, θ', θ'') [N m] from Lagrange's equations, every derivative by CasADi's AD.

    The reference for :func:`inverse_dynamics`; its graph is ~4x larger and its
    exact Hessian in the NLP ~10x costlier.
    """
    th, dth, ddth = (ca.SX.sym(name, N_LINKS) for name in ("th", "dth", "ddth"))
    mass, _, _ = _mass_terms(model, th)
    _, coms = _points(model, th)
    kinetic = 0.5 * dth.T @ mass @ dth
    potential = GRAVITY * sum(m_i * c[1] for m_i, c in zip(model.mass, coms, strict=True))
    q = (
        mass @ ddth
        + ca.jtimes(mass @ dth, th, dth)
        - ca.gradient(kinetic, th)
        + ca.gradient(potential, th)
    )  # (u1-u2, u2-u3, u3-u4, u4)
    return ca.Function("u", [th, dth, ddth], [_torques(q)])


def _torques(q: ca.SX) -> ca.SX:
    """u from the generalised forces (u1-u2, u2-u3, u3-u4, u4): u_i = Σ_{j>=i} Q_j [N m]."""
    return ca.vertcat(*[ca.sum1(q[i:]) for i in range(N_LINKS)])


def _velocity_coefficients(model: PeerModel) -> tuple[np.ndarray, np.ndarray]:
    """(p, q) (4 x 4) with ∂c_k/∂θ_j = p_kj n_j + q_kj e_j [m]."""
    p, q = np.zeros((N_LINKS, N_LINKS)), np.zeros((N_LINKS, N_LINKS))
    for k in range(N_LINKS):
        p[k, :k] = model.length[:k]
        p[k, k], q[k, k] = model.along[k], -model.across[k]
    return p, q


def inverse_dynamics(model: PeerModel) -> ca.Function:
    """u(θ, θ', θ'') [N m], Lagrange's equations in closed form (the NLP's dynamics).

    With ∂c_k/∂θ_j = p_kj n_j + q_kj e_j, the mass matrix is
    M_ij = α_ij cos(θi - θj) + β_ij sin(θi - θj) (+ I_i on the diagonal), with
    α = Σ_k m_k (p_ki p_kj + q_ki q_kj), β = Σ_k m_k (q_ki p_kj - p_ki q_kj);
    as M_ij depends on θi - θj alone, C_i = Σ_j (α_ij sin - β_ij cos)(θi - θj) θj'²,
    and G_i = g Σ_k m_k (q_ki cos θi - p_ki sin θi).
    """
    th, dth, ddth = (ca.SX.sym(name, N_LINKS) for name in ("th", "dth", "ddth"))
    p, q = _velocity_coefficients(model)
    m = model.mass
    alpha = np.einsum("k,ki,kj->ij", m, p, p) + np.einsum("k,ki,kj->ij", m, q, q)
    beta = np.einsum("k,ki,kj->ij", m, q, p) - np.einsum("k,ki,kj->ij", m, p, q)
    first_p, first_q = m @ p, m @ q
    forces = []
    for i in range(N_LINKS):
        f = (alpha[i, i] + model.inertia[i]) * ddth[i]
        f += GRAVITY * (first_q[i] * ca.cos(th[i]) - first_p[i] * ca.sin(th[i]))
        for j in range(N_LINKS):
            if j != i:
                c, s = ca.cos(th[i] - th[j]), ca.sin(th[i] - th[j])
                f += (alpha[i, j] * c + beta[i, j] * s) * ddth[j]
                f += (alpha[i, j] * s - beta[i, j] * c) * dth[j] ** 2
        forces.append(f)
    return ca.Function("u", [th, dth, ddth], [_torques(ca.vertcat(*forces))])


def toe_function(model: PeerModel) -> ca.Function:
    """Swing toe (x, z) [m] relative to the stance ankle at θ."""
    th = ca.SX.sym("th", N_LINKS)
    return ca.Function("toe", [th], [_points(model, th)[0][-1]])


def rate_map(model: PeerModel, lock_knee: str) -> ca.Function:
    """R(θ) (4 x 4) with θ'+ = R θ'- (relabelled for the next step), from the impact's KKT system.

    Free-base coordinates (x_b, z_b, θ1..θ4); constraints A v+ = 0: the new
    stance toe's velocity (2 rows) and each rigid knee's relative rate.
    """
    th = ca.SX.sym("th", N_LINKS)
    mass, linear, joints = _mass_terms(model, th)
    m6 = ca.blockcat([[float(model.mass.sum()) * ca.SX.eye(2), linear], [linear.T, mass]])
    rows = [ca.horzcat(ca.SX.eye(2), ca.jacobian(joints[-1], th))]
    for j in RIGID[lock_knee]:  # joint j turns link j against link j-1
        row = np.zeros((1, 2 + N_LINKS))
        row[0, 2 + j], row[0, 1 + j] = 1.0, -1.0
        rows.append(ca.SX(ca.DM(row)))
    a = ca.vertcat(*rows)
    k = a.shape[0]
    kkt = ca.blockcat([[m6, -a.T], [a, ca.SX.zeros(k, k)]])
    to_v = ca.vertcat(ca.SX.zeros(2, N_LINKS), ca.SX.eye(N_LINKS))  # v- from θ'-
    sol = ca.solve(kkt, ca.vertcat(m6 @ to_v, ca.SX.zeros(k, N_LINKS)))
    return ca.Function("R", [th], [sol[[5, 4, 3, 2], :]])


# -- the Hermite trajectory -------------------------------------------------------------------


def _monomials(s: np.ndarray, d: int) -> np.ndarray:
    """d^d/ds^d of [1, s, ..., s^7] at each s (len(s) x 8)."""
    p = np.arange(2 * N_DERIV)
    coef = np.array([factorial(k) / factorial(k - d) if k >= d else 0.0 for k in p])
    return coef * np.asarray(s, dtype=float)[:, None] ** np.maximum(p - d, 0)


def hermite_matrix(s: np.ndarray, d: int) -> np.ndarray:
    """(len(s) x 8): d-th s-derivative of θ on one subsection from [c_j,0..3, c_j+1,0..3].

    c_j,k = θ^(k)(t_j) h^k; the septic basis matches the four at both ends.
    """
    ends = np.vstack([_monomials(np.array([e]), k) for e in (0.0, 1.0) for k in range(N_DERIV)])
    return _monomials(s, d) @ np.linalg.inv(ends)


# -- the NLP ----------------------------------------------------------------------------------


class PeerProblem:
    """The gait NLP of ``options`` for one biped, in CasADi SX.

    Decision vector w: the scaled knot values (see the module docstring) left
    free by the foot exchange and the locks, then T [s] if the period is free.
    """

    def __init__(self, biped: Biped, options: GaitOptions) -> None:
        self.options = opt = options
        self.model = PeerModel.from_biped(biped)
        self.m = m = opt.segments
        self.free_period = opt.period_bounds is not None
        lock = opt.lock_knee
        self.independent = [a for a in range(N_LINKS) if a not in [b for _, b in LOCKED[lock]]]
        # Layout: θ(T) (4, or (α, β) for θ = (α, α, β, β) when a knee is locked: the
        # exchange then straightens both knees at the ends), then every other knot
        # value of the independent angles.
        self.n_end = N_LINKS if lock == "none" else 2
        self.slots = [
            (j, k) for j in range(m + 1) for k in range(N_DERIV) if not (k == 0 and j in (0, m))
        ]
        w = ca.SX.sym("w", self.n_end + len(self.slots) * len(self.independent))
        self.period = ca.SX.sym("T")
        self.w = ca.vertcat(w, self.period) if self.free_period else w
        self._c = c = self._coefficients(w)  # c[j][k]: 4 x 1, scaled
        flat = ca.vertcat(*[c[j][k] for j in range(m + 1) for k in range(N_DERIV)])
        self._flat = ca.Function("c", [w], [flat])
        h = self.period / m
        self.normal = np.array([np.sin(opt.slope), np.cos(opt.slope)])
        self.target = opt.step_length * np.array([np.cos(opt.slope), -np.sin(opt.slope)])
        u_fun, toe = inverse_dynamics(self.model), toe_function(self.model)
        # Objective: Gauss-Legendre on each subsection.
        nodes, weights = np.polynomial.legendre.leggauss(opt.quadrature)
        s_q = (nodes + 1.0) / 2.0
        basis = [ca.DM(hermite_matrix(s_q, d)) for d in range(3)]
        k_w = ca.DM(opt.effective_weights)
        u_map = u_fun.map(opt.quadrature)
        cost = 0
        for j in range(m):
            coef = self._segment(j)  # 8 x 4
            th, dth, ddth = (((basis[d] @ coef) / h**d).T for d in range(3))
            u = u_map(th, dth, ddth)  # 4 x n_q
            cost += (h / 2.0) * ca.dot(ca.DM(weights).T, k_w.T @ (u**2))
        self.J = cost
        # Equalities: touchdown, cyclic rates (rows in the lock's null space, at T0).
        h0 = opt.period / m
        theta_e, rate_e, rate_0 = c[m][0], c[m][1] / h0, c[0][1] / h0
        rate_rows = np.eye(N_LINKS)
        if LOCKED[lock]:
            lock_rows = np.zeros((len(LOCKED[lock]), N_LINKS))
            for r, (a, b) in enumerate(LOCKED[lock]):
                lock_rows[r, a], lock_rows[r, b] = -1.0, 1.0
            rate_rows = null_space(lock_rows).T
        after = rate_map(self.model, lock)(theta_e) @ rate_e
        self.equality = ca.vertcat(toe(theta_e) - self.target, ca.DM(rate_rows) @ (rate_0 - after))
        # Check times t_k = k T / checks: clearance (interior), knee flexion.
        t_frac = np.arange(opt.checks + 1) / opt.checks
        theta_k = [self._theta_at(f) for f in t_frac]
        if opt.clearance:
            self.clearance = ca.vertcat(
                *[ca.dot(ca.DM(self.normal), toe(theta_k[i])) for i in range(1, opt.checks)]
            )
        else:
            self.clearance = ca.SX(0, 1)
        interior = range(1, opt.checks)
        stance = range(opt.checks + 1) if lock == "none" else ()
        swing = interior if lock != "both" else ()
        self.knee = ca.vertcat(
            *[theta_k[i][1] - theta_k[i][0] for i in stance],
            *[theta_k[i][2] - theta_k[i][3] for i in swing],
        )  # <= 0 [rad]; t = 0 repeats t = T through the exchange
        self.values = ca.Function(
            "values",
            [self.w, self.period] if not self.free_period else [self.w],
            [self.J, self.equality, self.clearance, self.knee],
        )

    def _expand(self, free: ca.SX) -> ca.SX:
        """All 4 angles from the independent ones (θ_b = θ_a for locked pairs)."""
        full: list[ca.SX] = [ca.SX()] * N_LINKS
        for i, a in enumerate(self.independent):
            full[a] = free[i]
        for a, b in LOCKED[self.options.lock_knee]:
            full[b] = full[a]
        return ca.vertcat(*full)

    def _coefficients(self, w: ca.SX) -> list[list[ca.SX]]:
        end = w[: self.n_end]
        if self.n_end == 2:
            end = ca.vertcat(end[0], end[0], end[1], end[1])
        c: list[list[ca.SX]] = [[ca.SX() for _ in range(N_DERIV)] for _ in range(self.m + 1)]
        c[self.m][0] = end
        c[0][0] = end[[3, 2, 1, 0]] + ca.DM(SHIFT)
        n_i, pos = len(self.independent), self.n_end
        for j, k in self.slots:
            c[j][k] = self._expand(w[pos : pos + n_i])
            pos += n_i
        return c

    def _segment(self, j: int) -> ca.SX:
        """Coefficients of subsection j (8 x 4): knot j's four, then knot j+1's."""
        return ca.vertcat(*[self._c[j + e][k].T for e in (0, 1) for k in range(N_DERIV)])

    def _theta_at(self, frac: float) -> ca.SX:
        """θ at t = frac T (4 x 1)."""
        j = min(int(np.floor(frac * self.m)), self.m - 1)
        s = frac * self.m - j
        return (ca.DM(hermite_matrix(np.array([s]), 0)) @ self._segment(j)).T

    # -- numbers ---------------------------------------------------------------------------

    def w_from_knots(self, knots: np.ndarray, period: float) -> np.ndarray:
        """w from knot derivatives θ^(k)(t_j) (m+1, 4, 4) [rad/s^k] (and T if free)."""
        h = period / self.m
        c = np.asarray(knots) * (h ** np.arange(N_DERIV))[None, :, None]
        end = c[self.m, 0] if self.n_end == N_LINKS else c[self.m, 0][[0, 2]]
        parts = [end] + [c[j, k][self.independent] for j, k in self.slots]
        if self.free_period:
            parts.append([period])
        return np.concatenate(parts)

    def knots(self, w: np.ndarray) -> tuple[np.ndarray, float]:
        """Knot derivatives (m+1, 4, 4) [rad/s^k] and T [s] at w."""
        period = float(w[-1]) if self.free_period else self.options.period
        n_c = self._flat.size1_in(0)
        c = np.array(self._flat(w[:n_c])).reshape(self.m + 1, N_DERIV, N_LINKS)
        return c / ((period / self.m) ** np.arange(N_DERIV))[None, :, None], period

    def evaluate(self, w: np.ndarray) -> dict[str, np.ndarray]:
        """J [N² m² s], equality [m, rad/s], clearance [m], knee (<= 0) [rad] at w."""
        args = [w] if self.free_period else [w, self.options.period]
        j, eq, clear, knee = (np.array(v).ravel() for v in self.values(*args))
        return {"J": j, "equality": eq, "clearance": clear, "knee": knee}

    def solver(self) -> tuple[ca.Function, dict[str, np.ndarray]]:
        """IPOPT (``IPOPT_OPTIONS``) and its bounds."""
        g = ca.vertcat(self.equality, self.clearance, self.knee)
        n_eq, n_cl, n_kn = (e.shape[0] for e in (self.equality, self.clearance, self.knee))
        nlp = {"x": self.w, "f": self.J, "g": g}
        if not self.free_period:
            nlp["p"] = self.period
        lbx = np.full(self.w.shape[0], -np.inf)
        ubx = np.full(self.w.shape[0], np.inf)
        if self.free_period:
            lbx[-1], ubx[-1] = self.options.period_bounds  # type: ignore[misc]
        bounds = {
            "lbx": lbx,
            "ubx": ubx,
            "lbg": np.concatenate([np.zeros(n_eq + n_cl), np.full(n_kn, -np.inf)]),
            "ubg": np.concatenate([np.zeros(n_eq), np.full(n_cl, np.inf), np.zeros(n_kn)]),
        }
        return ca.nlpsol("peer", "ipopt", nlp, IPOPT_OPTIONS), bounds


# -- pinbiped's side --------------------------------------------------------------------------


def pinbiped_values(problem: GaitProblem, x: np.ndarray) -> dict[str, np.ndarray]:
    """pinbiped's J, equality, clearance and knee rows (A x - b <= 0) at x."""
    a, b = problem.knee_flexion()
    clear = problem.clearance(x) if problem.options.clearance else np.zeros(0)
    return {
        "J": np.array([problem.torque_cost(x)]),
        "equality": problem.equality(x),
        "clearance": clear,
        "knee": a @ x - b,
    }


def violation(values: dict[str, np.ndarray]) -> float:
    """Max constraint violation [m, rad/s, rad]."""
    parts = [
        np.abs(values["equality"]),
        np.maximum(-values["clearance"], 0.0),
        np.maximum(values["knee"], 0.0),
    ]
    return float(max((p.max() for p in parts if p.size), default=0.0))


def compare(peer: dict[str, np.ndarray], pinb: dict[str, np.ndarray]) -> dict[str, float]:
    """Relative J difference and max abs differences of the constraint values."""
    out = {"J_rel": float(abs(peer["J"][0] - pinb["J"][0]) / max(1.0, abs(pinb["J"][0])))}
    for key in ("equality", "clearance", "knee"):
        if peer[key].shape != pinb[key].shape:
            out[key] = float("inf")
        else:
            out[key] = float(np.abs(peer[key] - pinb[key]).max(initial=0.0))
    return out


def dynamics_check(biped: Biped, model: PeerModel, n: int = 50, seed: int = 0) -> dict[str, float]:
    """Peer vs pinbiped at random states: torques (pin.rnea), toe, impact map per lock.

    Returns max |Δ| [N m, m, rad/s] and the largest |u| [N m] for scale.
    """
    rng = np.random.default_rng(seed)
    u_fun, u_ad, toe = inverse_dynamics(model), lagrange_dynamics(model), toe_function(model)
    maps = {lock: rate_map(model, lock) for lock in LOCKED}
    du = du_ad = dtoe = u_max = 0.0
    d_imp = dict.fromkeys(LOCKED, 0.0)
    for _ in range(n):
        th = rng.uniform(-np.pi, np.pi, N_LINKS)
        dth, ddth = rng.normal(0.0, 3.0, N_LINKS), rng.normal(0.0, 20.0, N_LINKS)
        q, v, a = biped.to_joint(th), biped.rates_to_joint(dth), biped.rates_to_joint(ddth)
        u_pin = biped.torques_to_paper(pin.rnea(biped.model, biped.data, q, v, a))
        u_peer = np.array(u_fun(th, dth, ddth)).ravel()
        du, u_max = max(du, np.abs(u_peer - u_pin).max()), max(u_max, np.abs(u_pin).max())
        du_ad = max(du_ad, np.abs(np.array(u_ad(th, dth, ddth)).ravel() - u_pin).max())
        dtoe = max(dtoe, np.abs(np.array(toe(th)).ravel() - biped.toe(th)).max())
        for lock, fun in maps.items():
            after = impact_kkt(biped, th, dth, lock).velocity_after
            d_imp[lock] = max(d_imp[lock], np.abs(np.array(fun(th)) @ dth - after).max())
    return {"torque": du, "torque_ad": du_ad, "torque_scale": u_max, "toe": dtoe} | {
        f"impact_{lock}": d for lock, d in d_imp.items()
    }


# -- the grid ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Case:
    """One benchmark case."""

    name: str
    model: str
    options: GaitOptions


def hip_mass_table(mass: float = 5.0) -> LegTable:
    """Table 1 legs with a point mass at the hip [kg]."""
    return LegTable(f"biped4_hip{mass:g}", TABLE1.thigh, TABLE1.shank, hip_mass=mass)


def offset_table() -> LegTable:
    """Table 1 uniform rods with COMs off the links and a hip mass: for the dynamics check."""
    thigh = Segment(0.45, 0.8, 0.15, 0.0135, com_forward=0.03)
    shank = Segment(0.45, 0.4, 0.2, 0.00675, com_forward=-0.02)
    return LegTable("biped4_offset", thigh, shank, hip_mass=2.0)


def load_models(names: set[str]) -> dict[str, Biped]:
    """The bipeds by case-model name (URDF text from pinbiped's files and writers)."""
    shipped = {"table1": "biped4", "rod": "biped4_rod"}
    writers = {
        "hip5": (hip_mass_table, "biped_urdf(Table 1 legs, 5 kg hip mass)"),
        "human": (lambda: robot_table("human"), "biped_urdf(robot_table('human'))"),
        "offset": (offset_table, "biped_urdf(Table 1 rods, COMs off the links, 2 kg hip)"),
    }
    out: dict[str, Biped] = {}
    for name in sorted(names):
        if name in shipped:
            xml = shipped_urdf(shipped[name]).read_text(encoding="utf-8")
            out[name] = Biped(xml, source=f"urdf/{shipped[name]}.urdf")
        else:
            table, label = writers[name]
            out[name] = Biped(biped_urdf(table()), source=label)
    return out


def grid() -> list[Case]:
    """The default cases: small models x periods x {none, stance}, the human step, free T."""
    periods = {"table1": (0.5, 0.6, 0.8, 1.0), "rod": (0.5, 0.6, 0.65, 0.8, 1.0)}
    periods["hip5"] = periods["table1"]
    cases = []
    for model, ts in periods.items():
        for t in ts:
            for lock in ("none", "stance"):
                cases.append(
                    Case(f"{model}-T{t:g}-{lock}", model, GaitOptions(period=t, lock_knee=lock))
                )
    for lock in ("none", "stance"):
        opt = GaitOptions(period=0.55, step_length=0.6, lock_knee=lock)
        cases.append(Case(f"human-T0.55-{lock}", "human", opt))
    for model in ("table1", "rod"):
        opt = GaitOptions(period=0.6, period_bounds=DEFAULT_BOUNDS)
        cases.append(Case(f"{model}-Tfree-none", model, opt))
    return cases


QUICK = (
    "table1-T0.6-none",
    "table1-T0.6-stance",
    "rod-T0.65-none",
    "hip5-T0.6-none",
    "human-T0.55-none",
)


def check_values(peer: PeerProblem | None, problem: GaitProblem, x: np.ndarray) -> dict[str, float]:
    """Peer vs pinbiped values at pinbiped's x, on the fixed-period problem at its period.

    ``peer`` is reused if it is that problem (else None: built here).
    """
    opt = replace(problem.options, period_bounds=None)
    if peer is None or peer.free_period or peer.options.period != opt.period:
        peer = PeerProblem(problem.biped, opt)
    w = peer.w_from_knots(problem.knots(x), opt.period)
    return compare(peer.evaluate(w), pinbiped_values(problem, x))


def _knot_doc(knots: np.ndarray, period: float) -> dict[str, list[Any]]:
    """Knots (m+1, 4, 4) as in gait.json's "knots" [s, rad/s^k]."""
    names = ("theta", "dtheta", "ddtheta", "dddtheta")
    doc: dict[str, list[Any]] = {"t": np.linspace(0.0, period, len(knots)).tolist()}
    doc.update({name: knots[:, k].tolist() for k, name in enumerate(names)})
    return doc


def run_case(case: Case, biped: Biped, runs: int = 1) -> dict[str, Any]:
    """Both solvers on one case (IPOPT from pinbiped's initial guess): results and checks.

    Seconds are the median and the range of ``runs`` solves each (the results of the first).
    """
    opt = case.options
    problem = GaitProblem(biped, opt)
    sols = [solve_problem(GaitProblem(biped, opt)) for _ in range(runs)]
    sol = sols[0]
    t0 = time.perf_counter()
    peer = PeerProblem(biped, opt)
    nlp, bounds = peer.solver()
    setup = time.perf_counter() - t0
    x0 = problem.initial_guess()
    checks = {
        "start": check_values(peer, problem, x0),
        "pinbiped_solution": check_values(peer, sol.problem, sol.x),
    }
    args: dict[str, Any] = {"x0": peer.w_from_knots(problem.knots(x0), opt.period), **bounds}
    if not peer.free_period:
        args["p"] = opt.period
    times = []
    for n in range(runs):
        t0 = time.perf_counter()
        out = nlp(**args)
        times.append(time.perf_counter() - t0)
        if n == 0:
            res, stats = out, nlp.stats()
    knots, period = peer.knots(np.array(res["x"]).ravel())
    # IPOPT's optimum in pinbiped's problem
    back = GaitProblem(biped, replace(opt, period=period, period_bounds=None))
    x_back = back.x_from_knots(knots)
    in_pin = pinbiped_values(back, x_back)
    return {
        "case": case.name,
        "model": case.model,
        "urdf": biped.source,
        "period": opt.period,
        "step_length": opt.step_length,
        "lock_knee": opt.lock_knee,
        "period_bounds": opt.period_bounds,
        "pinbiped": {
            "J": sol.J,
            "period": sol.problem.options.period,
            "iterations": sol.info.iterations,
            "seconds": statistics.median(s.info.seconds for s in sols),
            "seconds_range": [min(s.info.seconds for s in sols), max(s.info.seconds for s in sols)],
            "success": bool(sol.info.success),
            "violation": sol.info.constraint_violation,
            "knots": _knot_doc(sol.problem.knots(sol.x), sol.problem.options.period),
        },
        "ipopt": {
            "J": float(res["f"]),
            "period": period,
            "iterations": int(stats["iter_count"]),
            "seconds": statistics.median(times),
            "seconds_range": [min(times), max(times)],
            "function_seconds": sum(v for k, v in stats.items() if k.startswith("t_wall_nlp")),
            "setup_seconds": setup,
            "success": bool(stats["success"]),
            "status": str(stats["return_status"]),
            "J_in_pinbiped": float(in_pin["J"][0]),
            "violation_in_pinbiped": violation(in_pin),
            "knots_roundtrip": float(np.abs(back.knots(x_back) - knots).max()),
            "knots": _knot_doc(knots, period),
        },
        "checks": checks,
    }


def _range(result: dict[str, Any]) -> str:
    low, high = result["seconds_range"]
    return f"{low:.3f}-{high:.3f}"


def _spread(values: list[float]) -> str:
    def fmt(v: float) -> str:
        return f"{v:.1f}" if v < 10 else f"{v:.0f}"

    return f"median {fmt(statistics.median(values))}, range {fmt(min(values))}-{fmt(max(values))}"


def summary(rows: list[dict[str, Any]]) -> list[str]:
    """The summary lines the README quotes: time, time per iteration, iterations, optima."""
    p = [r["pinbiped"] for r in rows]
    i = [r["ipopt"] for r in rows]
    time = [a["seconds"] / b["seconds"] for a, b in zip(p, i, strict=True)]
    per_iteration = [
        (a["seconds"] / a["iterations"]) / (b["seconds"] / b["iterations"])
        for a, b in zip(p, i, strict=True)
    ]
    its = [a["iterations"] / b["iterations"] for a, b in zip(p, i, strict=True)]
    worst_time = max(range(len(rows)), key=lambda k: time[k])
    worst_its = max(range(len(rows)), key=lambda k: its[k])
    same = [abs(b["J"] - a["J"]) <= 1e-6 * a["J"] for a, b in zip(p, i, strict=True)]
    lines = [
        f"time pinbiped/IPOPT: {_spread(time)}, worst {rows[worst_time]['case']}",
        f"time per iteration pinbiped/IPOPT: {_spread(per_iteration)}",
        f"iterations pinbiped/IPOPT: {_spread(its)}, worst {rows[worst_its]['case']} "
        f"({p[worst_its]['iterations']} against {i[worst_its]['iterations']})",
        f"same J (relative 1e-6): {sum(same)} of {len(rows)}",
    ]
    for r, a, b, ok in zip(rows, p, i, same, strict=True):
        if not ok:
            lower = "IPOPT" if b["J"] < a["J"] else "pinbiped"
            gap = 100 * abs(b["J"] - a["J"]) / max(a["J"], b["J"])
            lines.append(
                f"different local optima in {r['case']}: J {a['J']:.4g} pinbiped, "
                f"{b['J']:.4g} IPOPT ({lower} lower by {gap:.1f} %)"
            )
    return lines


def _fmt_ok(ok: bool) -> str:
    return "" if ok else " (failed)"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help=f"only {', '.join(QUICK)}")
    parser.add_argument("--cases", help="comma-separated case names (shell patterns allowed)")
    parser.add_argument("--json", help="write the rows (with IPOPT's knots) to this file")
    parser.add_argument(
        "--runs", type=int, default=3, help="solves per case: time range and median ratio (3)"
    )
    args = parser.parse_args()
    cases = grid()
    if args.quick:
        cases = [c for c in cases if c.name in QUICK]
    if args.cases:
        patterns = [p.strip() for p in args.cases.split(",") if p.strip()]
        cases = [c for c in cases if any(fnmatch.fnmatchcase(c.name, p) for p in patterns)]
        if not cases:
            names = ", ".join(c.name for c in grid())
            print(f"no case matches {args.cases!r}; cases: {names}", file=sys.stderr)
            return 2
    cores = len(os.sched_getaffinity(0))
    print(
        f"# {cpu()}, {cores} cores, python {platform.python_version()}, casadi "
        f"{ca.__version__} (IPOPT, exact Hessian, tol 1e-8), pinbiped trust-constr; "
        f"seconds: range of {max(1, args.runs)} solve(s), ratio of their medians"
    )
    bipeds = load_models({c.model for c in cases} | {"offset"})
    print("\n## Dynamics check: peer vs pin.rnea / pinbiped.impact.impact_kkt, 50 random states")
    print(
        "| model | max |Δu| closed form [N m] | max |Δu| AD [N m] | max |u| [N m] | toe [m] | "
        "impact none [rad/s] | stance | both |"
    )
    print("|---|---|---|---|---|---|---|---|")
    dyn = {}
    for name, biped in bipeds.items():
        d = dyn[name] = dynamics_check(biped, PeerModel.from_biped(biped))
        print(
            f"| {name} | {d['torque']:.1e} | {d['torque_ad']:.1e} | {d['torque_scale']:.3g} | "
            f"{d['toe']:.1e} | "
            f"{d['impact_none']:.1e} | {d['impact_stance']:.1e} | {d['impact_both']:.1e} |"
        )
    rows = []
    for case in cases:
        rows.append(run_case(case, bipeds[case.model], max(1, args.runs)))
        print(f"  solved {case.name}", file=sys.stderr, flush=True)
    print("\n## Problem check: peer vs pinbiped values (J relative, constraints max |Δ|)")
    print("| case | at | J | equality | clearance | knee |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        for at, c in r["checks"].items():
            print(
                f"| {r['case']} | {at} | {c['J_rel']:.1e} | {c['equality']:.1e} | "
                f"{c['clearance']:.1e} | {c['knee']:.1e} |"
            )
    print("\n## Solves from pinbiped's default start")
    print(
        "| case | J pinbiped | J IPOPT | ΔJ IPOPT-pinbiped | its pinbiped | its IPOPT | "
        "s pinbiped | s IPOPT | ratio | IPOPT viol (pinbiped) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        p, i = r["pinbiped"], r["ipopt"]
        free = f" (T {p['period']:.4f} / {i['period']:.4f})" if r["period_bounds"] else ""
        print(
            f"| {r['case']}{free} | {p['J']:.7f}{_fmt_ok(p['success'])} | "
            f"{i['J']:.7f}{_fmt_ok(i['success'])} | {i['J'] - p['J']:+.1e} | "
            f"{p['iterations']} | {i['iterations']} | {_range(p)} | {_range(i)} | "
            f"{p['seconds'] / i['seconds']:.2f} | {i['violation_in_pinbiped']:.1e} |"
        )
    print()
    for line in summary(rows):
        print(line)
    if args.json:
        doc = {"cpu": cpu(), "cores": cores, "ipopt_options": IPOPT_OPTIONS, "dynamics": dyn}
        doc["rows"] = rows
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(doc, f, indent=1)
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
