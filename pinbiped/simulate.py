"""Forward dynamics of the swing phase: does the planned torque walk the planned step?

The paper's Fig. 10 check: integrate the swing dynamics (``pin.aba``; with a
locked knee, the constrained dynamics from CRBA and the nonlinear effects)
from the planned initial state, with the planned torques as pure
feed-forward, until the swing toe reaches the ground.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from .model import N_LINKS, Biped
from .problem import GaitProblem, locked_joints

__all__ = ["confirm_plan", "swing_dynamics"]

_RTOL, _ATOL = 1e-11, 1e-12


def swing_dynamics(
    biped: Biped, torque: Callable[[float], np.ndarray], locked: tuple[int, ...] = ()
) -> Callable[[float, np.ndarray], np.ndarray]:
    """Right-hand side d/dt (q, q') for joint torques ``torque(t)`` [N m] (Pinocchio's sign).

    Joints in ``locked`` are rigid: their rates and accelerations stay zero.
    """
    model, data = biped.model, biped.data
    free = np.array([j for j in range(N_LINKS) if j not in locked])

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        q, v = y[:N_LINKS], y[N_LINKS:]
        tau = torque(t)
        if not locked:
            acc = pin.aba(model, data, q, v, tau)
        else:
            mass = pin.crba(model, data, q)
            bias = pin.nonLinearEffects(model, data, q, v)
            acc = np.zeros(N_LINKS)
            acc[free] = np.linalg.solve(mass[np.ix_(free, free)], (tau - bias)[free])
        return np.concatenate([v, acc])

    return rhs


def confirm_plan(problem: GaitProblem, x: np.ndarray) -> dict[str, float | None]:
    """Integrate the planned step forward and compare with the plan.

    Returns the ``verification`` block of ``gait.json``: the largest angle
    [rad] and rate [rad/s] differences over [0, T]; the first time the swing
    toe comes down to the ground, found by an event, minus T [s] (None if it
    does not by 1.5 T; early if the toe grazes the ground between the check
    times); the lowest toe height above the ground inside the step [m].
    Integrated with DOP853, rtol 1e-11, atol 1e-12.
    """
    biped, opt = problem.biped, problem.options
    period = opt.period
    model, data = biped.model, biped.data

    def torque(t: float) -> np.ndarray:
        q, v, a = (problem.joint_trajectory(np.array([t]), x, d)[0] for d in range(3))
        return np.asarray(pin.rnea(model, data, q, v, a))

    rhs = swing_dynamics(biped, torque, locked_joints(opt.lock_knee))
    y0 = np.concatenate([problem.joint_trajectory(np.array([0.0]), x, d)[0] for d in range(2)])

    def toe_height(t: float, y: np.ndarray) -> float:
        pin.framesForwardKinematics(model, data, y[:N_LINKS])
        return float(problem.normal @ data.oMf[biped.toe_id].translation[[0, 2]])

    toe_height.direction = -1.0  # type: ignore[attr-defined]
    sim = solve_ivp(
        rhs,
        (0.0, 1.5 * period),
        y0,
        method="DOP853",
        rtol=_RTOL,
        atol=_ATOL,
        dense_output=True,
        events=toe_height,
    )
    landings = sim.t_events[0][sim.t_events[0] > 1e-9]
    t = np.linspace(0.0, period, 241)
    y = sim.sol(t).T
    theta_err = (y[:, :N_LINKS] - problem.joint_trajectory(t, x, 0)) @ biped.S.T
    rate_err = (y[:, N_LINKS:] - problem.joint_trajectory(t, x, 1)) @ biped.S.T
    heights = [toe_height(ti, yi) for ti, yi in zip(t[1:-1], y[1:-1], strict=True)]
    return {
        "forward_max_angle_error": float(np.abs(theta_err).max()),
        "forward_max_velocity_error": float(np.abs(rate_err).max()),
        "touchdown_time_error": float(landings[0] - period) if len(landings) else None,
        "forward_min_toe_height": float(min(heights)),
    }
