"""Newton shooting for passive limit cycles on the step-to-step return map.

The unknown is the post-impact state y on the section (the joint state just
after impact less the locked knees' rates, and with both knees locked their
angles too); F(y) = P(y) - y with P the zero-torque step map of
:class:`pinbiped.walker.Walker`. Newton's Jacobian comes from the variational
equations and the touchdown saltation matrix (:mod:`pinbiped.saltation`); the
return map's eigenvalues are also computed by central finite differences of
the full step map, as an independent check.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from .control import Passive
from .errors import InputError, SolverError
from .impact import rate_map
from .model import N_LINKS, Biped, exchange_angles
from .problem import MAX_RATE, locked_joints
from .saltation import step_jacobian
from .simulate import section_coordinates
from .walker import Walker, return_map

__all__ = [
    "PassiveCycle",
    "checked_guess",
    "default_guesses",
    "find_cycle",
    "find_cycles",
    "passive_walker",
    "symmetric_guess",
]

RTOL, ATOL = 1e-12, 1e-13  # DOP853 tolerances of the shooting
FD_STEP = 1e-6  # central-difference step of the finite-difference return map


def passive_walker(
    biped: Biped, slope: float, lock_knee: str = "both", clearance: str = "off"
) -> Walker:
    """The zero-torque walker used for shooting: DOP853 at rtol 1e-12, atol 1e-13.

    A step longer than 10 sqrt(l/g) (l the leg length) is a fall.
    """
    leg = sum(link.length for link in biped.links[:2])
    gravity = float(np.linalg.norm(biped.model.gravity.linear))
    return Walker(
        biped,
        Passive(),
        lock_knee,
        slope,
        max_duration=10.0 * np.sqrt(leg / gravity),
        rtol=RTOL,
        atol=ATOL,
        clearance=clearance,
    )


def symmetric_guess(walker: Walker, half_angle: float, rate: float) -> np.ndarray:
    """A post-impact state (θ, θ') [rad, rad/s] to start from: a rigid V through an impact.

    Before the impact the straight legs stand symmetric about the slope normal,
    ``half_angle`` [rad] either side, and turn forward together at ``rate``
    [rad/s]; the impact map and the foot exchange give the state after.
    """
    slope = float(np.arctan2(walker.normal[0], walker.normal[1]))
    theta = np.array([slope + half_angle] * 2 + [np.pi + slope - half_angle] * 2)
    dtheta = np.full(N_LINKS, float(rate))
    after = rate_map(walker.biped, theta, walker.lock_knee) @ dtheta
    return np.concatenate([exchange_angles(theta), after])


def default_guesses(walker: Walker, count: int = 6) -> list[np.ndarray]:
    """Symmetric guesses with the smallest first-step residuals on a small grid, best first.

    Half angles 0.1-0.35 rad, rates 0.1-1 sqrt(g/l) rad/s (l the leg length);
    the ``count`` best of those whose first step does not fall.

    Raises:
        SolverError: every guess on the grid falls within its first step.
    """
    leg = sum(link.length for link in walker.biped.links[:2])
    gravity = float(np.linalg.norm(walker.biped.model.gravity.linear))
    scale = np.sqrt(gravity / leg)
    coords = section_coordinates(walker.lock_knee)
    scored: list[tuple[float, int, np.ndarray]] = []
    for half_angle in (0.1, 0.15, 0.2, 0.25, 0.3, 0.35):
        for rate in (0.1, 0.2, 0.3, 0.45, 0.7, 1.0):
            state = symmetric_guess(walker, half_angle, rate * scale)
            y = walker.joint_state(state)
            try:
                residual = float(np.abs(walker.step_map(y)[coords] - y[coords]).max())
            except SolverError:
                continue
            scored.append((residual, len(scored), state))
    if not scored:
        raise SolverError("no passive cycle found: every default guess falls in its first step")
    return [state for _, _, state in sorted(scored)[:count]]


@dataclass(frozen=True)
class PassiveCycle:
    """A period-one passive gait: the fixed point of the return map and its linearisation.

    Attributes:
        state: (θ, θ') just after the impact, in the benchmark conventions
            (absolute link angles, new stance leg first) [rad, rad/s].
        before: (θ, θ') just before the impact [rad, rad/s].
        period: Step period, touchdown time [s].
        step_length: Distance from the stance foot to the landing toe along the slope [m].
        residual: max |P(y) - y| over the section coordinates [rad, rad/s].
        iterations: Newton iterations taken.
        history: Residual at each iterate.
        section: Names of the section coordinates (joint state just after impact).
        jacobian: DP on the section, variational equations + saltation matrix.
        jacobian_fd: DP on the section, central differences of the full step map.
        fd_step: Difference step of ``jacobian_fd`` [rad, rad/s].
        impulse: Ground impulse on the new stance toe (Px, Pz) [N s].
        kinetic_energy_loss: Kinetic energy lost at the impact [J].
    """

    state: np.ndarray
    before: np.ndarray
    period: float
    step_length: float
    residual: float
    iterations: int
    history: tuple[float, ...]
    section: tuple[str, ...]
    jacobian: np.ndarray
    jacobian_fd: np.ndarray
    fd_step: float
    impulse: np.ndarray
    kinetic_energy_loss: float

    @property
    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of the variational DP, largest modulus first."""
        return _sorted(np.linalg.eigvals(self.jacobian))

    @property
    def eigenvalues_fd(self) -> np.ndarray:
        """Eigenvalues of the finite-difference DP, matched to :attr:`eigenvalues`."""
        return _matched(self.eigenvalues, np.linalg.eigvals(self.jacobian_fd))

    @property
    def spectral_radius(self) -> float:
        """The largest eigenvalue modulus [-]; the cycle is stable if it is below 1."""
        return float(np.abs(self.eigenvalues).max())

    @property
    def eigenvalue_agreement(self) -> float:
        """Largest |λ_variational - λ_fd| over matched pairs."""
        return float(np.abs(self.eigenvalues - self.eigenvalues_fd).max())


def _sorted(values: np.ndarray) -> np.ndarray:
    """Largest modulus first; a conjugate pair with positive imaginary part first."""
    order = sorted(range(len(values)), key=lambda i: (-abs(values[i]), -values[i].imag))
    return np.asarray(values)[order]


def _matched(reference: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``values`` reordered to pair with ``reference`` (least total distance)."""
    _, cols = linear_sum_assignment(np.abs(reference[:, None] - values[None, :]))
    return np.asarray(values)[cols]


def _section_names(coords: np.ndarray) -> tuple[str, ...]:
    return tuple(("q" if c < N_LINKS else "dq") + str(c % N_LINKS + 1) for c in coords)


def checked_guess(walker: Walker, state: np.ndarray) -> np.ndarray:
    """The guess with the locked knees' rates zeroed (raises InputError on unequal locked knees)."""
    state = np.asarray(state, dtype=float)
    if state.shape != (2 * N_LINKS,) or not np.all(np.isfinite(state)):
        raise InputError("the guess must be 8 finite numbers: θ1..θ4 [rad], θ1'..θ4' [rad/s]")
    if np.abs(state[N_LINKS:]).max() > MAX_RATE:
        raise InputError(f"the guess's rates must be within ±{MAX_RATE:g} rad/s")
    y = walker.joint_state(state)
    rigid = list(locked_joints(walker.lock_knee))
    y[[N_LINKS + j for j in rigid]] = 0.0
    stance, swing = state[1] - state[0], state[3] - state[2]  # θ2 - θ1, θ4 - θ3
    if walker.lock_knee == "both" and abs(stance + swing) > 1e-9:
        raise InputError(
            "with both knees locked the guess must bend them equally, θ2 - θ1 = -(θ4 - θ3) (a "
            f"period-one gait swaps them at each step), got {stance:.6g} and {swing:.6g} rad"
        )
    return y


def find_cycle(
    walker: Walker,
    guess: np.ndarray,
    tol: float = 1e-10,
    max_iter: int = 30,
    fd_step: float = FD_STEP,
) -> PassiveCycle:
    """Newton shooting for the passive cycle from ``guess`` = (θ, θ') just after an impact.

    Newton on F(y) = P(y) - y over the section coordinates with
    DP from :func:`pinbiped.saltation.step_jacobian`, each step halved (at most
    6 times) until the step is taken without a fall and |F| decreases.
    Converged when max |F| <= tol. The cycle's return map is then also
    differenced (central, step ``fd_step``).

    Raises:
        InputError: the walker's torque is not zero, or the locked knees of the guess differ.
        SolverError: no cycle found from the guess (why is in the message), or the
            cycle found is no walk (the old stance foot cannot leave the ground).
    """
    y, history, jac = _newton(walker, checked_guess(walker, guess), tol, max_iter)
    return _cycle(walker, y, history, jac, fd_step)


def find_cycles(
    walker: Walker,
    guesses: list[np.ndarray],
    tol: float = 1e-10,
    max_iter: int = 30,
    fd_step: float = FD_STEP,
) -> list[PassiveCycle]:
    """The distinct cycles Newton finds from several guesses, the most stable first.

    Raises:
        SolverError: no cycle from any guess (the first guess's failure is in the message).
    """
    found: list[tuple[np.ndarray, list[float], np.ndarray]] = []
    first_error = None
    for guess in guesses:
        try:
            y, history, jac = _newton(walker, checked_guess(walker, guess), tol, max_iter)
        except SolverError as exc:
            first_error = first_error or exc
            continue
        if all(np.abs(y - other).max() > 1e-6 for other, _, _ in found):
            found.append((y, history, jac))
    if not found:
        raise SolverError(f"{first_error} (and from {len(guesses) - 1} more default guesses)")
    cycles = [_cycle(walker, *f, fd_step) for f in found]
    return sorted(cycles, key=lambda c: c.spectral_radius)


def _newton(
    walker: Walker, y: np.ndarray, tol: float, max_iter: int
) -> tuple[np.ndarray, list[float], np.ndarray]:
    """The fixed point (joint state), the residual history and DP (8 x 8) there."""
    coords = section_coordinates(walker.lock_knee)
    eye = np.eye(len(coords))
    history: list[float] = []
    for iteration in range(max_iter + 1):
        try:
            jac, image = step_jacobian(walker, y)
        except SolverError as exc:
            raise SolverError(f"no passive cycle found from the guess: {exc}") from None
        residual = image[coords] - y[coords]
        history.append(float(np.abs(residual).max()))
        if history[-1] <= tol:
            return y, history, jac
        if iteration == max_iter:
            break
        delta = np.linalg.lstsq(jac[np.ix_(coords, coords)] - eye, -residual, rcond=None)[0]
        y = _line_search(walker, y, coords, delta, history[-1])
    raise SolverError(
        f"no passive cycle found from the guess: {max_iter} Newton iterations left "
        f"the fixed-point residual at {history[-1]:.2e} (tolerance {tol:g})"
    )


def _cycle(
    walker: Walker, y: np.ndarray, history: list[float], jac: np.ndarray, fd_step: float
) -> PassiveCycle:
    coords = section_coordinates(walker.lock_knee)
    step = walker.step(y)
    if step.fell is not None or step.after is None or step.impulse is None:
        raise SolverError(f"a fixed point was found, but it is no walk: {step.fell}")
    jac_fd, _ = return_map(walker.step_map, y, coords, fd_step)
    hit = walker.impact(step.before[:N_LINKS], step.before[N_LINKS:])
    return PassiveCycle(
        state=step.after,
        before=step.before,
        period=step.duration,
        step_length=float(walker.tangent @ step.landing),
        residual=history[-1],
        iterations=len(history) - 1,
        history=tuple(history),
        section=_section_names(coords),
        jacobian=jac[np.ix_(coords, coords)],
        jacobian_fd=jac_fd,
        fd_step=fd_step,
        impulse=step.impulse,
        kinetic_energy_loss=hit.kinetic_energy_loss,
    )


def _line_search(
    walker: Walker, y: np.ndarray, coords: np.ndarray, delta: np.ndarray, residual: float
) -> np.ndarray:
    """y + α δ with the largest α in 1, 1/2, ..., 1/64 that walks and lowers max |F|."""
    alpha, why = 1.0, ""
    while alpha >= 1.0 / 64:
        trial = y.copy()
        trial[coords] += alpha * delta
        try:
            if np.abs(walker.step_map(trial)[coords] - trial[coords]).max() < residual:
                return trial
            why = "the residual does not decrease along the Newton step"
        except SolverError as exc:
            why = str(exc)
        alpha /= 2
    raise SolverError(
        f"no passive cycle found from the guess: Newton stalled at residual {residual:.2e} ({why})"
    )
