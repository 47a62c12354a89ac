"""Eq. (1) derived independently (closed-form Lagrangian, sympy) against RNEA and CRBA."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin
import pytest
import sympy as sp

from pinbiped import Biped

from .conftest import TABLE1

G = 9.81


def lagrangian_dynamics(
    lengths: tuple, m: tuple, a: tuple, inertia: tuple
) -> tuple[Callable, Callable]:
    """M(θ) and Q(θ, θ', θ'') = M θ'' + C θ'² + K of Eq. (1), absolute angles, from scratch."""
    th = sp.symbols("th1:5")
    dth = sp.symbols("dth1:5")
    ddth = sp.symbols("ddth1:5")

    def e(i: int) -> sp.Matrix:
        return sp.Matrix([sp.sin(th[i]), sp.cos(th[i])])

    knee1 = lengths[0] * e(0)
    hip = knee1 + lengths[1] * e(1)
    knee2 = hip + lengths[2] * e(2)
    coms = [
        (lengths[0] - a[0]) * e(0),  # stance shank: a from the knee (its upper joint)
        knee1 + (lengths[1] - a[1]) * e(1),  # stance thigh: a from the hip
        hip + a[2] * e(2),  # swing thigh: a from the hip
        knee2 + a[3] * e(3),  # swing shank: a from the knee
    ]

    def rate(expr: sp.Expr) -> sp.Expr:
        return sum(sp.diff(expr, th[i]) * dth[i] for i in range(4))

    kinetic = sum(
        sp.Rational(1, 2) * m[i] * (rate(coms[i][0]) ** 2 + rate(coms[i][1]) ** 2)
        + sp.Rational(1, 2) * inertia[i] * dth[i] ** 2
        for i in range(4)
    )
    potential = sum(m[i] * G * coms[i][1] for i in range(4))
    lag = kinetic - potential
    q_forces = []
    for i in range(4):
        p_i = sp.diff(lag, dth[i])
        dp_dt = sum(sp.diff(p_i, th[j]) * dth[j] + sp.diff(p_i, dth[j]) * ddth[j] for j in range(4))
        q_forces.append(dp_dt - sp.diff(lag, th[i]))
    mass = sp.hessian(kinetic, dth)
    return (
        sp.lambdify([th], mass, "numpy"),
        sp.lambdify([th, dth, ddth], sp.Matrix(q_forces), "numpy"),
    )


@pytest.fixture(scope="module")
def closed_form() -> tuple[Callable, Callable]:
    return lagrangian_dynamics(
        TABLE1["length"], TABLE1["mass"], TABLE1["com_from_upper_joint"], TABLE1["inertia"]
    )


def test_rnea_and_crba_match_the_lagrangian(biped: Biped, closed_form: tuple) -> None:
    mass_abs, q_abs = closed_form
    # u_j = Σ_{i>=j} Q_i: the paper's right-hand side (u1-u2, u2-u3, u3-u4, u4) inverted.
    upper = np.triu(np.ones((4, 4)))
    rng = np.random.default_rng(11)
    for _ in range(20):
        theta = rng.uniform(-1.2, 1.2, 4) + np.array([0, 0, np.pi, np.pi])
        dtheta, ddtheta = rng.uniform(-4, 4, 4), rng.uniform(-30, 30, 4)
        q = biped.to_joint(theta)
        v, a = biped.rates_to_joint(dtheta), biped.rates_to_joint(ddtheta)
        u_closed = upper @ np.asarray(q_abs(theta, dtheta, ddtheta), dtype=float).ravel()
        u_rnea = biped.torques_to_paper(pin.rnea(biped.model, biped.data, q, v, a))
        np.testing.assert_allclose(u_rnea, u_closed, rtol=0, atol=1e-10 * (1 + abs(u_closed).max()))
        m_closed = biped.S.T @ np.asarray(mass_abs(theta), dtype=float) @ biped.S
        m_crba = pin.crba(biped.model, biped.data, q)
        np.testing.assert_allclose(m_crba, m_closed, rtol=0, atol=1e-10)
