"""The optimal gait as a nonlinear program in the Hermite knot coefficients.

Decision vector x: the scaled knot coefficients C (Eq. 10, see
:mod:`pinbiped.hermite`) left free by the constraints that are linear in them,
C = Z x + z0: the foot exchange of the angles (Eq. 4) and, with locked knees,
θ2 ≡ θ1 ("stance"; with "both", also θ4 ≡ θ3). What remains:

* objective, Eq. (7): J = Σ_i k_wi ∫ u_i² dt, Gauss-Legendre quadrature per
  subsection, u from ``pin.rnea`` (Eq. 1 and 8); exact gradient and a
  Gauss-Newton Hessian from ``pin.computeRNEADerivatives``;
* equalities: the swing toe lands at the step length along the ground, and
  the cyclic rate condition θ'(0) = impact(θ(T), θ'(T)) (Eq. 5-6);
* inequalities: toe clearance above the ground at interior check times
  (nonlinear; optional), the stance knee, the hip and the swing knee above the
  ground there (nonlinear; added where a solve without them ends with one below,
  ``GaitOptions.ground_rows``),
  knee flexion at every check time (linear).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from scipy.linalg import null_space

from .errors import InputError
from .hermite import N_DERIV, HermiteBasis
from .impact import impact, rate_map_derivatives, rate_map_second_derivatives
from .limits import ActuatorLimits
from .model import N_LINKS, Biped, exchange_angles
from .physical import PhysicalRows

__all__ = [
    "LOCK_MODES",
    "MAX_SLOPE",
    "OBJECTIVES",
    "OBJECTIVE_NAMES",
    "GaitOptions",
    "GaitProblem",
    "locked_joints",
    "locked_pairs",
    "rnea_curvature",
    "rnea_derivatives",
]

#: The knee locks (``lock_knee``), none, the stance knee (paper Fig. 8) or both (compass).
LOCK_MODES = ("none", "stance", "both")
#: The steepest ground slope accepted, either way [rad].
MAX_SLOPE = np.radians(30.0)
PERIOD_RANGE = (0.05, 20.0)  # s: steps outside it are refused (the QPs and the quadrature
# lose accuracy long before, and a huge period only makes the solver crawl)
MAX_SEGMENTS = 16  # Hermite subsections; the 8 that reach the passive gait to J ~ 1e-10 suffice
MAX_RATE = 100.0  # rad/s: the largest link rate accepted in a guess or a perturbation
#: The objectives, J of Eq. (7), the joints' work [J] and the cost of transport [-].
OBJECTIVES = ("torque", "work", "cot")
#: Each objective's name as printed, with its unit.
OBJECTIVE_NAMES = {"torque": "J", "work": "mechanical work [J]", "cot": "cost of transport"}
GRAVITY = 9.81  # m/s², for the cost of transport
CURVATURE_LAG = 1e-3  # rad: θ(T) may move this far before ∂²R/∂θ² is recomputed
ANGLE_STEP = 1e-7  # rad: forward-difference step of ∂τ/∂(q, q', q'') in q
GROUND_POINTS = {1: "stance knee", 2: "hip", 3: "swing knee"}  # links from the stance foot
_LOCKED_PAIRS = {"none": (), "stance": ((0, 1),), "both": ((0, 1), (2, 3))}  # θ_b ≡ θ_a


def locked_pairs(lock_knee: str) -> tuple[tuple[int, int], ...]:
    """Links (a, b), 0-based, with θ_b ≡ θ_a in the swing: (0, 1) for a locked stance knee,
    and (2, 3) too with "both"."""
    return _LOCKED_PAIRS[lock_knee]


def locked_joints(lock_knee: str) -> tuple[int, ...]:
    """Joints (0-based) rigid in the swing: stance knee (1); with "both" the swing knee (3) too."""
    return tuple(b for _, b in _LOCKED_PAIRS[lock_knee])


@dataclass(frozen=True)
class GaitOptions:
    """The problem's settings; the defaults are the paper's benchmark.

    Attributes:
        period: Step period T [s].
        step_length: Distance from the stance ankle to the landing toe along the ground [m].
        slope: Ground slope, positive downhill [rad].
        lock_knee: "none", "stance" (θ2 ≡ θ1, paper Fig. 8) or "both" (compass gait).
        weights: k_wi of Eq. (7) for u1..u4 [-]. A locked knee's torque is a
            reaction of the lock, not an input, and is left out of J.
        segments: Hermite subsections m [-].
        quadrature: Gauss-Legendre points per subsection [-].
        checks: Check intervals: constraints sampled at t_k = k T / checks [-].
        clearance: Keep the swing toe above the ground at the interior check
            times. Off, only the touchdown is constrained: the compass-gait
            convention, since a rigid swing leg cannot clear the ground early
            in the swing.
        period_bounds: (lower, upper) [s] to make T a decision variable
            (starting at ``period``); None keeps T fixed.
        objective: "torque": J of Eq. (7); "work": mechanical work of the
            joints, Σ_i k_wi ∫ |u_i q_i'| dt [J]; "cot": that work per weight
            and distance, the cost of transport [-]. Both are minimised
            through :class:`pinbiped.work_problem.WorkProblem`.
        extra_times: More check times for the toe clearance and the physical rows, as
            fractions of T in (0, 1) [-] (:mod:`pinbiped.continuous` adds the interior
            minima of the toe height and of the physical rows here).
        continuous_clearance: The clearance is to hold over the whole swing (the
            solve adds ``extra_times`` until it does, :mod:`pinbiped.continuous`).
        knee_range: Knee flexion also bounded below by -π over the whole swing: no
            wrapped knee (a physical row, :mod:`pinbiped.physical`).
        limits: Actuator limits (:mod:`pinbiped.limits`): |u_i| <= effort, joint
            speeds and position ranges at the check times (:mod:`pinbiped.physical`).
        friction: μ [-]: the stance foot's reaction in the friction cone at the
            check times, the impact's impulse in it, the old stance foot lifting off.
        min_normal_force: F_min [N], the least normal force on the stance foot
            (with ``friction``).
        ground_rows: The stance knee, the hip and (with ``clearance``) the swing knee
            also kept above the ground at the interior check times, as rows like the
            toe's. :func:`~pinbiped.solver.solve_problem` sets it when a solve without
            them ends with one of those points below the ground, so every converged gait
            it returns holds them; the rows are left out until then, as few solves need
            them (a zero weight lets the biped crouch through the ground; so can a far
            start). A solve from a crouched guess has them from the start, and keeps them
            where one of those points ends on the ground.
        row_scale: The unit of the inequality rows as the solver sees them: trust-constr
            is given k g(x) >= 0 [-]. The problem and its optima are the same; the
            interior-point path is not (trust-constr starts each slack at
            max(1.5 k g, 1), and weighs the rows' violation against the equalities' and
            J's), so another k can converge to another local optimum
            (``benchmarks/bench_restarts.py --row-scales``). A default solve with other
            starts (extra masses, a free torque) also solves the guess and its crouches
            with k times ``solver.OTHER_PATH``.

    Raises:
        InputError: a value out of its range (each names the field and the range).

    Example:
        >>> from pinbiped import GaitOptions
        >>> GaitOptions(period=0.5, lock_knee="stance").step_length  # the benchmark's [m]
        0.35
        >>> GaitOptions(period=-1.0)
        Traceback (most recent call last):
        pinbiped.errors.InputError: period must be a positive number of seconds, got -1.0
    """

    period: float = 0.6
    step_length: float = 0.35
    slope: float = 0.0
    lock_knee: str = "none"
    weights: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    segments: int = 1
    quadrature: int = 30
    checks: int = 24
    clearance: bool = True
    period_bounds: tuple[float, float] | None = None
    objective: str = "torque"
    extra_times: tuple[float, ...] = ()
    continuous_clearance: bool = False
    knee_range: bool = False
    limits: ActuatorLimits | None = None
    friction: float | None = None
    min_normal_force: float = 0.0
    ground_rows: bool = False
    row_scale: float = 1.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.row_scale) and self.row_scale > 0):
            raise InputError(f"row scale must be a positive number, got {self.row_scale}")
        if not (np.isfinite(self.period) and self.period > 0):
            raise InputError(f"period must be a positive number of seconds, got {self.period}")
        if not PERIOD_RANGE[0] <= self.period <= PERIOD_RANGE[1]:
            raise InputError(
                f"period {self.period:g} s is outside the {PERIOD_RANGE[0]:g}-"
                f"{PERIOD_RANGE[1]:g} s accepted"
            )
        if not (np.isfinite(self.step_length) and self.step_length > 0):
            raise InputError(
                f"step length must be a positive number of metres, got {self.step_length}"
            )
        if not (np.isfinite(self.slope) and abs(self.slope) <= MAX_SLOPE):
            raise InputError(
                f"slope must be within ±{np.degrees(MAX_SLOPE):g}° ({MAX_SLOPE:.4f} rad), "
                f"got {np.degrees(self.slope):g}°"
            )
        if self.lock_knee not in LOCK_MODES:
            raise InputError(
                f"lock_knee must be one of {', '.join(LOCK_MODES)}, got {self.lock_knee!r}"
            )
        w = np.asarray(self.weights, dtype=float)
        if w.shape != (N_LINKS,) or not np.all(np.isfinite(w)) or np.any(w < 0) or not w.any():
            raise InputError(
                f"weights must be 4 non-negative numbers, not all zero, got {self.weights}"
            )
        if int(self.segments) != self.segments or not 1 <= self.segments <= MAX_SEGMENTS:
            raise InputError(
                f"segments must be an integer from 1 to {MAX_SEGMENTS}, got {self.segments}"
            )
        if self.objective not in OBJECTIVES:
            raise InputError(
                f"objective must be one of {', '.join(OBJECTIVES)}, got {self.objective!r}"
            )
        if self.period_bounds is not None and self.objective != "torque":
            raise InputError("a free period is implemented for the torque objective only")
        if self.period_bounds is not None:
            lo, hi = (float(b) for b in self.period_bounds)
            if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo <= self.period <= hi):
                raise InputError(
                    f"period bounds must be 0 < lower <= period <= upper [s], got "
                    f"{self.period_bounds} around period {self.period}"
                )
            if lo < PERIOD_RANGE[0] or hi > PERIOD_RANGE[1]:
                raise InputError(
                    f"period bounds {lo:g}-{hi:g} s reach outside the {PERIOD_RANGE[0]:g}-"
                    f"{PERIOD_RANGE[1]:g} s accepted"
                )
        times = np.asarray(self.extra_times, dtype=float)
        if times.ndim != 1 or not np.all((times > 0) & (times < 1)):
            raise InputError(
                f"extra check times are fractions of the period in (0, 1), got {self.extra_times}"
            )
        if self.continuous_clearance and not self.clearance:
            raise InputError("continuous clearance needs the toe clearance on")
        if self.friction is not None and not (np.isfinite(self.friction) and self.friction > 0):
            raise InputError(f"friction must be a positive number, got {self.friction}")
        if not (np.isfinite(self.min_normal_force) and self.min_normal_force >= 0):
            raise InputError(
                f"the least normal force must be a non-negative number of newtons, got "
                f"{self.min_normal_force}"
            )
        if self.min_normal_force > 0 and self.friction is None:
            raise InputError("a least normal force needs --friction (it is a contact constraint)")
        if self.quadrature < 2 or self.checks < 2:
            raise InputError("quadrature and checks need at least 2 points")
        if not self.effective_weights.any():
            raise InputError(
                f"weights {' '.join(f'{v:g}' for v in self.weights)} with --lock-knee "
                f"{self.lock_knee}: a locked knee's torque is left out of J, so nothing is left "
                "to minimise"
            )

    @property
    def effective_weights(self) -> np.ndarray:
        """k_wi with the locked knees' torques (lock reactions) removed."""
        w = np.array(self.weights, dtype=float)
        w[list(locked_joints(self.lock_knee))] = 0.0
        return w

    @property
    def free_joints(self) -> np.ndarray:
        """Whether each joint's torque is free, its weight zero and its knee not locked."""
        free = np.asarray(self.weights) == 0.0
        free[list(locked_joints(self.lock_knee))] = False
        return free


def rnea_derivatives(
    biped: Biped, q: np.ndarray, v: np.ndarray, a: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """RNEA torques (n, 4) and ∂τ/∂q, ∂τ/∂q', M = ∂τ/∂q'' (n, 4, 4) at n states (Eq. 1, 8)."""
    model, data = biped.model, biped.data
    n = len(q)
    tau, dq, dv, mass = np.empty((n, N_LINKS)), *(np.empty((3, n, N_LINKS, N_LINKS)))
    for k in range(n):
        dq[k], dv[k], mass[k] = pin.computeRNEADerivatives(model, data, q[k], v[k], a[k])
        tau[k] = data.tau
    return tau, dq, dv, mass


def rnea_curvature(
    biped: Biped, q: np.ndarray, v: np.ndarray, a: np.ndarray, c: np.ndarray
) -> np.ndarray:
    """Σ_i c_ni ∂²τ_i/∂s² at n states s = (q, q', q'') (n, 12, 12).

    Differences of the exact ``pin.computeRNEADerivatives`` (Pinocchio's
    Python bindings have no second-order RNEA derivatives): forward in q
    with step ``ANGLE_STEP`` rad, giving the q columns of every block; in q'
    with step 1 rad/s for the q'-q' block, exact since ∂τ/∂q' is linear in
    q'. The rest follows by symmetry: τ is linear in q'' and M does not
    depend on q', so the q''-q'' and q'-q'' blocks vanish.
    """
    model, data = biped.model, biped.data
    n, k = len(q), N_LINKS
    q, v = np.array(q, dtype=float), np.array(v, dtype=float)  # stepped in place
    base = np.empty((n, 3, k, k))  # ∂τ/∂q, ∂τ/∂q', M at each state
    dq_step = np.empty((k, n, 3, k, k))  # the same at q + ANGLE_STEP e_j
    dv_step = np.empty((k, n, k, k))  # ∂τ/∂q' at q' + e_j
    rnea = pin.computeRNEADerivatives
    for m in range(n):
        qm, vm, am = q[m], v[m], a[m]
        d = rnea(model, data, qm, vm, am)
        base[m, 0], base[m, 1], base[m, 2] = d
        for j in range(k):
            qm[j] += ANGLE_STEP
            d = rnea(model, data, qm, vm, am)
            dq_step[j, m, 0], dq_step[j, m, 1], dq_step[j, m, 2] = d
            qm[j] -= ANGLE_STEP
            vm[j] += 1.0
            dv_step[j, m] = rnea(model, data, qm, vm, am)[1]
            vm[j] -= 1.0
    # ∂(c·∂τ/∂s)/∂q_j: columns (n, 12, 4) with s = (q, q', q''); then ∂(c·∂τ/∂q')/∂q'_j.
    cols_q = np.einsum("ni,jnbis->nbsj", c, dq_step - base).reshape(n, 3 * k, k) / ANGLE_STEP
    cols_v = np.einsum("ni,jnis->nsj", c, dv_step - base[None, :, 1])
    out = np.zeros((n, 3 * k, 3 * k))
    qq = cols_q[:, :k]
    out[:, :k, :k] = (qq + np.swapaxes(qq, 1, 2)) / 2.0
    out[:, k : 2 * k, :k] = cols_q[:, k : 2 * k]
    out[:, :k, k : 2 * k] = np.swapaxes(cols_q[:, k : 2 * k], 1, 2)
    out[:, 2 * k :, :k] = cols_q[:, 2 * k :]
    out[:, :k, 2 * k :] = np.swapaxes(cols_q[:, 2 * k :], 1, 2)
    out[:, k : 2 * k, k : 2 * k] = (cols_v + np.swapaxes(cols_v, 1, 2)) / 2.0
    return out


def sandwich(g: np.ndarray, curv: np.ndarray) -> np.ndarray:
    """Σ_n G_nᵀ W_n G_n for G (n, 12, n_x) and W (n, 12, 12), by one matrix product."""
    flat = g.reshape(-1, g.shape[-1])
    return np.asarray(flat.T @ (curv @ g).reshape(flat.shape))


@dataclass
class _Evaluation:
    """Torques and their Jacobian at the quadrature points for one x."""

    q: np.ndarray  # (n_t, 4) joint coordinates [rad]
    v: np.ndarray  # (n_t, 4) joint rates [rad/s]
    a: np.ndarray  # (n_t, 4) joint accelerations [rad/s²]
    tau: np.ndarray  # (n_t, 4) [N m]
    dtau: np.ndarray  # (n_t, 4, n_x)
    power: np.ndarray  # (n_t, 4) joint powers τ_i q_i' [W]
    dpower: np.ndarray  # (n_t, 4, n_x)


@dataclass
class GaitProblem:
    """The benchmark gait problem for one biped and one set of options.

    The decision vector x holds the 7th-order Hermite knot coefficients (Eq. 9-10)
    left free by the boundary conditions; the objective is J of Eq. (7), the
    equalities the impact and the foot exchange (Eq. 2-5), the inequalities the
    toe clearance (and the physical rows of :mod:`pinbiped.physical`). The solver
    reads ``objective``, ``gradient``, ``hessian``, the constraints and their
    derivatives.

    Attributes:
        biped: The biped.
        options: The problem's settings.

    Example:
        >>> from pinbiped import Biped, GaitOptions, GaitProblem, shipped_urdf, solve_problem
        >>> biped = Biped.from_urdf(shipped_urdf())
        >>> problem = GaitProblem(biped, GaitOptions(period=0.7, step_length=0.4))
        >>> x0 = problem.initial_guess()
        >>> sol = solve_problem(problem, x0)
        >>> sol.info.success, sol.J < problem.objective(x0)
        (True, True)
    """

    biped: Biped
    options: GaitOptions = field(default_factory=GaitOptions)

    def __post_init__(self) -> None:
        opt = self.options
        self.basis = HermiteBasis(opt.period, opt.segments)
        self.n_z = (opt.segments + 1) * N_DERIV * N_LINKS
        self.Z, self.z0 = self._parameterisation()
        self.n_x = self.Z.shape[1]
        self.normal = np.array([np.sin(opt.slope), np.cos(opt.slope)])
        self.target = opt.step_length * np.array([np.cos(opt.slope), -np.sin(opt.slope)])
        self.weights = opt.effective_weights
        # Quadrature (Gauss-Legendre on each subsection).
        nodes, w = np.polynomial.legendre.leggauss(opt.quadrature)
        h = self.basis.h
        self.t_quad = np.concatenate([j * h + (nodes + 1) * h / 2 for j in range(opt.segments)])
        self.w_quad = np.tile(w * h / 2, opt.segments)
        self._q_maps = [self._joint_map(self.t_quad, d) for d in range(3)]
        # ∂(q, q', q'')/∂x at the quadrature points (n_t, 12, n_x)
        self.state_jacobian = np.concatenate([g for g, _ in self._q_maps], axis=1)
        # Check times t_k = k T / checks.
        self.t_check = np.linspace(0.0, opt.period, opt.checks + 1)
        self.t_clear = np.concatenate(
            [self.t_check[1:-1], np.asarray(opt.extra_times, dtype=float) * opt.period]
        )
        self._clear_map = self._theta_map(self.t_clear)
        # Knot maps: θ(T), θ'(T), θ'(0) as affine functions of x.
        m = opt.segments
        self._theta_end = self._knot_map(m, 0)
        self._rate_end = self._knot_map(m, 1)
        self._rate_start = self._knot_map(0, 1)
        self._n_rate_rows = self._rate_rows()
        self._cache_key: bytes | None = None
        self._rate_key: bytes | None = None
        self._rate_value: tuple[np.ndarray, np.ndarray] | None = None
        self._curvature: tuple[np.ndarray, np.ndarray] | None = None
        self._cache: _Evaluation | None = None
        self.physical = PhysicalRows(self)

    def forget(self) -> None:
        """Drop the cached evaluations, so that a solve does not depend on the last one."""
        self._cache_key = self._rate_key = None
        self._rate_value = self._curvature = self._cache = None
        self.physical.forget()

    # -- parameterisation ---------------------------------------------------------

    def _index(self, knot: int, deriv: int, angle: int) -> int:
        return (knot * N_DERIV + deriv) * N_LINKS + angle

    def _parameterisation(self) -> tuple[np.ndarray, np.ndarray]:
        """Null-space basis Z and particular z0 of the linear equalities on C."""
        m = self.options.segments
        rows, rhs = [], []
        shift = exchange_angles(np.zeros(N_LINKS))
        for a in range(N_LINKS):  # θ(0) = exchange(θ(T)): θ_a(0) - θ_{3-a}(T) = shift_a
            row = np.zeros(self.n_z)
            row[self._index(0, 0, a)] = 1.0
            row[self._index(m, 0, N_LINKS - 1 - a)] = -1.0
            rows.append(row)
            rhs.append(shift[a])
        for a, b in _LOCKED_PAIRS[self.options.lock_knee]:
            for j in range(m + 1):
                for k in range(N_DERIV):
                    row = np.zeros(self.n_z)
                    row[self._index(j, k, b)] = 1.0
                    row[self._index(j, k, a)] = -1.0
                    rows.append(row)
                    rhs.append(0.0)
        e, f = np.array(rows), np.array(rhs)
        z0 = np.linalg.lstsq(e, f, rcond=None)[0]
        return null_space(e), z0

    def _knot_map(self, knot: int, deriv: int) -> tuple[np.ndarray, np.ndarray]:
        """(G, g) with θ^(deriv)(t_knot) = G x + g [rad/s^deriv]."""
        idx = [self._index(knot, deriv, a) for a in range(N_LINKS)]
        scale = self.basis.h**deriv
        return self.Z[idx] / scale, self.z0[idx] / scale

    def _joint_map(self, t: np.ndarray, deriv: int) -> tuple[np.ndarray, np.ndarray]:
        """(G, g) of shapes (n_t, 4, n_x), (n_t, 4): joint q^(deriv)(t) = G x + g."""
        e = np.kron(self.basis.matrix(t, deriv), np.eye(N_LINKS))  # vec θ^(d) = e z
        s_inv = self.biped.S_inv
        g_mat = np.einsum("ij,njx->nix", s_inv, (e @ self.Z).reshape(len(t), N_LINKS, -1))
        g_off = (e @ self.z0).reshape(len(t), N_LINKS)
        if deriv == 0:
            g_off = g_off - self.biped.theta_offset
        return g_mat, g_off @ s_inv.T

    def _theta_map(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(G, g) of shapes (n_t, 4, n_x), (n_t, 4): absolute angles θ(t) = G x + g [rad]."""
        e = np.kron(self.basis.matrix(t, 0), np.eye(N_LINKS))
        return (e @ self.Z).reshape(len(t), N_LINKS, -1), (e @ self.z0).reshape(len(t), N_LINKS)

    def _rate_rows(self) -> np.ndarray:
        """Orthonormal rows N^T selecting the rate conditions not implied by the locks."""
        locked = _LOCKED_PAIRS[self.options.lock_knee]
        if not locked:
            return np.eye(N_LINKS)
        lock = np.zeros((len(locked), N_LINKS))
        for r, (a, b) in enumerate(locked):
            lock[r, a], lock[r, b] = -1.0, 1.0
        return null_space(lock).T

    def coefficients(self, x: np.ndarray) -> np.ndarray:
        """Scaled knot coefficients C (m+1, 4, 4) of x."""
        return (self.Z @ x + self.z0).reshape(self.options.segments + 1, N_DERIV, N_LINKS)

    def knots(self, x: np.ndarray) -> np.ndarray:
        """Knot derivatives θ^(k)(t_j) (m+1, 4, 4) [rad/s^k]."""
        return self.basis.derivatives(self.coefficients(x))

    def x_from_knots(self, knots: np.ndarray) -> np.ndarray:
        """Least-squares x for given knot derivatives (m+1, 4, 4)."""
        z = self.basis.coefficients(knots).ravel()
        return self.Z.T @ (z - self.z0)

    # -- objective --------------------------------------------------------------------

    def _evaluate(self, x: np.ndarray) -> _Evaluation:
        key = x.tobytes()
        if self._cache_key == key and self._cache is not None:
            return self._cache
        (g0, o0), (g1, o1), (g2, o2) = self._q_maps
        q, v, a = g0 @ x + o0, g1 @ x + o1, g2 @ x + o2
        tau, dq, dv, mass = rnea_derivatives(self.biped, q, v, a)
        dtau = dq @ g0 + dv @ g1 + mass @ g2
        power = tau * v
        dpower = v[:, :, None] * dtau + tau[:, :, None] * g1
        self._cache_key, self._cache = key, _Evaluation(q, v, a, tau, dtau, power, dpower)
        return self._cache

    def torque_cost(self, x: np.ndarray, weights: np.ndarray | None = None) -> float:
        """J of Eq. (7) [N² m² s]; ``weights`` replace the effective k_wi if given."""
        tau = self._evaluate(x).tau
        return float(self.w_quad @ (tau**2 @ (self.weights if weights is None else weights)))

    def mechanical_work(self, x: np.ndarray) -> float:
        """Σ_i k_wi ∫ |u_i q_i'| dt [J], by the objective's quadrature."""
        return float(self.w_quad @ (np.abs(self._evaluate(x).power) @ self.weights))

    def cost_of_transport(self, x: np.ndarray) -> float:
        """Mechanical work per weight and step length [-]."""
        return self.mechanical_work(x) / self._weight_distance

    @property
    def _weight_distance(self) -> float:
        return self.biped.total_mass * GRAVITY * self.options.step_length

    @property
    def _work_scale(self) -> float:
        return 1.0 / self._weight_distance if self.options.objective == "cot" else 1.0

    def objective(self, x: np.ndarray) -> float:
        """The minimised objective (``options.objective``): J of Eq. (7), work [J] or CoT [-]."""
        if self.options.objective == "torque":
            return self.torque_cost(x)
        return self._work_scale * self.mechanical_work(x)

    def gradient(self, x: np.ndarray) -> np.ndarray:
        """dJ/dx of Eq. (7), exact (the work objectives' are in :mod:`pinbiped.work_problem`)."""
        ev = self._evaluate(x)
        return 2.0 * np.einsum("n,ni,nix->x", self.w_quad, ev.tau * self.weights, ev.dtau)

    def gauss_newton_hessian(self, x: np.ndarray) -> np.ndarray:
        """J's Hessian without its second-order terms: 2 Σ w (du/dx)ᵀ K_w (du/dx) (PSD)."""
        ev = self._evaluate(x)
        wd = ev.dtau * (self.w_quad[:, None] * self.weights[None, :])[:, :, None]
        return np.asarray(2.0 * np.einsum("nix,niy->xy", wd, ev.dtau))

    def hessian(self, x: np.ndarray) -> np.ndarray:
        """J's Hessian (Eq. 7), exact.

        2 Σ w (du/dx)ᵀ K_w (du/dx) + Σ_n G_nᵀ W_n G_n, with W_n the curvature
        of the torques weighted by 2 w_n k_i u_ni (:func:`rnea_curvature`)
        and G_n = ∂(q, q', q'')/∂x at quadrature point n. The second term
        matters where the torques are large (human-scale models) or a weight
        is zero: without it trust-constr takes 1000+ iterations there.
        """
        ev = self._evaluate(x)
        c = 2.0 * self.w_quad[:, None] * self.weights[None, :] * ev.tau
        curv = rnea_curvature(self.biped, ev.q, ev.v, ev.a, c)
        return np.asarray(self.gauss_newton_hessian(x) + sandwich(self.state_jacobian, curv))

    def torques(self, t: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Joint torques u(t) (n_t x 4), paper sign [N m]."""
        q, v, a = (self.joint_trajectory(t, x, d) for d in range(3))
        model, data = self.biped.model, self.biped.data
        tau = np.array([pin.rnea(model, data, q[n], v[n], a[n]) for n in range(len(q))])
        return np.asarray(self.biped.torques_to_paper(tau))

    def joint_trajectory(self, t: np.ndarray, x: np.ndarray, deriv: int = 0) -> np.ndarray:
        """Joint coordinates q^(deriv)(t) (n_t x 4) [rad/s^deriv]."""
        theta = self.basis.evaluate(self.coefficients(x), np.atleast_1d(t), deriv)
        if deriv == 0:
            theta = theta - self.biped.theta_offset
        return np.asarray(theta @ self.biped.S_inv.T)

    # -- constraints --------------------------------------------------------------------

    def _toe(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Toe (x, z) [m] and its 2 x 4 Jacobian at joint coordinates q."""
        model, data = self.biped.model, self.biped.data
        jac = pin.computeFrameJacobian(model, data, q, self.biped.toe_id, pin.LOCAL_WORLD_ALIGNED)
        return data.oMf[self.biped.toe_id].translation[[0, 2]].copy(), jac[[0, 2]]

    def _end_state(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        (ge, oe), (gr, orr) = self._theta_end, self._rate_end
        return ge @ x + oe, gr @ x + orr

    def _rate_map(self, theta_e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """R and dR/dθ at the touchdown angles, kept for the next call at the same point."""
        key = theta_e.tobytes()
        if self._rate_key != key or self._rate_value is None:
            self._rate_key = key
            self._rate_value = rate_map_derivatives(self.biped, theta_e, self.options.lock_knee)
        return self._rate_value

    def _rate_map_curvature(self, theta_e: np.ndarray, d_r: np.ndarray) -> np.ndarray:
        """∂²R/∂θ², recomputed only when θ_e has moved by more than ``CURVATURE_LAG`` rad.

        It only shapes the Lagrangian Hessian (the solver's model), not the
        constraint or its Jacobian, so a value from nearby serves.
        """
        last = self._curvature
        if last is None or np.abs(last[0] - theta_e).max() > CURVATURE_LAG:
            lock = self.options.lock_knee
            last = (theta_e.copy(), rate_map_second_derivatives(self.biped, theta_e, lock, d_r=d_r))
            self._curvature = last
        return last[1]

    def equality(self, x: np.ndarray) -> np.ndarray:
        """Touchdown at the step length (2) and cyclic rates (Eq. 5-6) [m, rad/s]."""
        theta_e, rate_e = self._end_state(x)
        toe, _ = self._toe(self.biped.to_joint(theta_e))
        g0, o0 = self._rate_start
        after = impact(self.biped, theta_e, rate_e, self.options.lock_knee).velocity_after
        return np.concatenate([toe - self.target, self._n_rate_rows @ (g0 @ x + o0 - after)])

    def equality_jacobian(self, x: np.ndarray) -> np.ndarray:
        """Jacobian of :meth:`equality`."""
        theta_e, rate_e = self._end_state(x)
        (ge, _), (gr, _), (g0, _) = self._theta_end, self._rate_end, self._rate_start
        _, jac = self._toe(self.biped.to_joint(theta_e))
        r, d_r = self._rate_map(theta_e)
        d_angles = np.einsum("jab,b->aj", d_r, rate_e)  # ∂θ'+_a / ∂θ_j
        d_rates = r
        toe_rows = jac @ self.biped.S_inv @ ge
        rate_rows = self._n_rate_rows @ (g0 - d_angles @ ge - d_rates @ gr)
        return np.vstack([toe_rows, rate_rows])

    def _clearance_links(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Link vectors (n, 4, 2) at the interior check times and ∂θ/∂x (n, 4, n_x)."""
        g, o = self._clear_map
        return self.biped.link_vectors_at(g @ x + o), g

    def clearance(self, x: np.ndarray) -> np.ndarray:
        """Swing-toe height above the ground at the interior check times, then at
        ``extra_times`` [m]."""
        r, _ = self._clearance_links(x)
        return np.asarray(r.sum(axis=1) @ self.normal)

    def clearance_jacobian(self, x: np.ndarray) -> np.ndarray:
        """Jacobian of :meth:`clearance`: ∂toe/∂θ_i = (r_iz, -r_ix)."""
        r, g = self._clearance_links(x)
        return np.einsum("ni,nix->nx", self._link_slopes(r), g)

    def _link_slopes(self, r: np.ndarray) -> np.ndarray:
        """∂(r_i · n)/∂θ_i = r_iz n_x - r_ix n_z for link vectors r (n, 4, 2): (n, 4)."""
        return np.asarray(r[:, :, 1] * self.normal[0] - r[:, :, 0] * self.normal[1])

    @property
    def ground_points(self) -> tuple[int, ...]:
        """The points the ground rows keep above the ground, as counts of links from the
        stance foot: 1 the stance knee, 2 the hip, 3 the swing knee (with ``clearance``)."""
        return (1, 2, 3) if self.options.clearance else (1, 2)

    @property
    def _ground_columns(self) -> list[int]:
        """The columns of :attr:`ground_points` in per-link cumulative sums (k - 1)."""
        return [k - 1 for k in self.ground_points]

    def ground(self, x: np.ndarray) -> np.ndarray:
        """Heights above the ground of :attr:`ground_points` at the interior check times,
        point by point [m] (rows of the problem with ``ground_rows``)."""
        r, _ = self._clearance_links(x)
        heights = np.cumsum(r @ self.normal, axis=1)  # (n, 4): after 1, 2, 3, 4 links
        return np.asarray(heights[:, self._ground_columns].T.ravel())

    def ground_jacobian(self, x: np.ndarray) -> np.ndarray:
        """Jacobian of :meth:`ground`: the point after k links moves with θ_i, i < k, as
        the toe does (:meth:`clearance_jacobian`)."""
        r, g = self._clearance_links(x)
        points = np.cumsum(self._link_slopes(r)[:, :, None] * g, axis=1)  # (n, 4, n_x)
        rows = points[:, self._ground_columns]
        return np.asarray(np.swapaxes(rows, 0, 1).reshape(-1, self.n_x))

    def ground_hessian(self, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Σ v ∇² of :meth:`ground`, exact: as :meth:`clearance_hessian`, link i weighted
        by the multipliers of the points beyond it."""
        r, g = self._clearance_links(x)
        per_point = np.zeros((len(r), N_LINKS))  # v of the point after k links, column k - 1
        per_point[:, self._ground_columns] = v.reshape(-1, len(r)).T
        beyond = np.cumsum(per_point[:, ::-1], axis=1)[:, ::-1]  # Σ over the points k > i
        curv = -beyond * (r @ self.normal)
        return np.asarray(np.einsum("ni,nix,niy->xy", curv, g, g))

    def lowest_ground_point(self, x: np.ndarray) -> tuple[str, float]:
        """The lowest of :attr:`ground_points` at the interior check times: its name and
        height above the ground [m]."""
        heights = self.ground(x).reshape(len(self.ground_points), -1).min(axis=1)
        k = int(np.argmin(heights))
        return GROUND_POINTS[self.ground_points[k]], float(heights[k])

    @property
    def n_heights(self) -> int:
        """The height rows that open :meth:`inequality`: the toe's, then the ground rows."""
        points = int(self.options.clearance) + self.options.ground_rows * len(self.ground_points)
        return points * len(self.t_clear)

    def heights(self, x: np.ndarray) -> np.ndarray:
        """The height rows [m]: toe clearance (if on), then :meth:`ground` (if
        ``ground_rows``)."""
        rows = [self.clearance(x)] if self.options.clearance else []
        rows += [self.ground(x)] if self.options.ground_rows else []
        return np.concatenate(rows) if rows else np.zeros(0)

    def heights_jacobian(self, x: np.ndarray) -> np.ndarray:
        """Jacobian of :meth:`heights`, (n_heights, n_x)."""
        rows = [self.clearance_jacobian(x)] if self.options.clearance else []
        rows += [self.ground_jacobian(x)] if self.options.ground_rows else []
        return np.vstack(rows) if rows else np.zeros((0, self.n_x))

    def heights_hessian(self, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Σ v ∇² of :meth:`heights`."""
        n_toe = len(self.t_clear) if self.options.clearance else 0
        h = self.clearance_hessian(x, v[:n_toe]) if n_toe else np.zeros((self.n_x, self.n_x))
        return h + self.ground_hessian(x, v[n_toe:]) if self.options.ground_rows else h

    def _point_hessians(self, q: np.ndarray) -> np.ndarray:
        """Second derivatives of the toe (x, z) w.r.t. the absolute angles (2 x 4, diagonal).

        Each link vector r_i = p_{i+1} - p_i turns with θ_i alone, so
        ∂²p/∂θ_i∂θ_j = 0 for i != j and ∂²p/∂θ_i² = -r_i.
        """
        return -self.biped.link_vectors(q).T

    def equality_hessian(self, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Σ_r v_r ∇² equality_r(x).

        Toe rows: exact (see ``_point_hessians``). Rate rows: the impact
        map θ'+ = R(θ-) θ'- is linear in θ'-; R's second derivatives are
        forward differences of the exact first derivatives.
        """
        theta_e, rate_e = self._end_state(x)
        (ge, _), (gr, _) = self._theta_end, self._rate_end
        curv = v[:2] @ self._point_hessians(self.biped.to_joint(theta_e))
        h_theta = ge.T @ (curv[:, None] * ge)
        mu = self._n_rate_rows.T @ v[2:]  # the rate rows are R (θ'(0) - R(θ_e) θ'_e)
        _, d_r = self._rate_map(theta_e)
        d2_r = self._rate_map_curvature(theta_e, d_r)
        h8 = np.zeros((2 * N_LINKS, 2 * N_LINKS))
        h8[:N_LINKS, :N_LINKS] = -np.einsum("a,jkab,b->jk", mu, d2_r, rate_e)
        h8[:N_LINKS, N_LINKS:] = -np.einsum("a,jab->jb", mu, d_r)
        h8[N_LINKS:, :N_LINKS] = h8[:N_LINKS, N_LINKS:].T
        g8 = np.vstack([ge, gr])
        return np.asarray(h_theta + g8.T @ h8 @ g8)

    def clearance_hessian(self, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Σ_k v_k ∇² clearance_k(x), exact: ∂²toe/∂θ_i² = -r_i, no cross terms."""
        r, g = self._clearance_links(x)
        curv = -v[:, None] * (r @ self.normal)  # (n, 4)
        return np.asarray(np.einsum("ni,nix,niy->xy", curv, g, g))

    def inequality(self, x: np.ndarray) -> np.ndarray:
        """Every nonlinear g(x) >= 0: the height rows [m] (:meth:`heights`), then
        :class:`pinbiped.physical.PhysicalRows`."""
        return np.concatenate([self.heights(x), self.physical.values(x)])

    def inequality_jacobian(self, x: np.ndarray) -> np.ndarray:
        """∂g/∂x of :meth:`inequality`, (rows, n) [m per unit of x for the height rows]."""
        return np.vstack([self.heights_jacobian(x), self.physical.jacobian(x)[0]])

    def inequality_hessian(self, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Σ v ∇² of :meth:`inequality`."""
        n = self.n_heights
        h = self.physical.hessian(x, v[n:])
        return h + self.heights_hessian(x, v[:n]) if n else h

    def knee_flexion(self) -> tuple[np.ndarray, np.ndarray]:
        """(A, b) with A x <= b: θ2 - θ1 <= 0 and θ3 - θ4 <= 0 at the check times."""
        e = np.kron(self.basis.matrix(self.t_check, 0), np.eye(N_LINKS))
        theta_z = (e @ self.Z).reshape(len(self.t_check), N_LINKS, -1)
        theta_o = (e @ self.z0).reshape(len(self.t_check), N_LINKS)
        rows = np.concatenate([theta_z[:, 1] - theta_z[:, 0], theta_z[:, 2] - theta_z[:, 3]])
        offs = np.concatenate([theta_o[:, 1] - theta_o[:, 0], theta_o[:, 2] - theta_o[:, 3]])
        keep = np.abs(rows).max(axis=1) > 1e-12  # a locked knee's rows vanish
        a, b = rows[keep], -offs[keep]
        # The foot exchange makes the rows at t = 0 repeat those at t = T.
        _, unique = np.unique(np.round(np.column_stack([a, b]), 12), axis=0, return_index=True)
        unique.sort()
        return a[unique], b[unique]

    def least_flexion(self, x: np.ndarray) -> float:
        """The least knee flexion θ2 - θ1, θ3 - θ4 of the free knees at the check times
        [rad] (:meth:`knee_flexion`'s rows; 0 with both knees locked)."""
        a, b = self.knee_flexion()
        return float((a @ x - b).min(initial=0.0))

    def linear_constraints(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """(A, lower, upper) blocks of the constraints linear in x: knee flexion <= 0.
        (Its lower bound -π, ``knee_range``, is a physical row: held over the whole swing.)"""
        a, b = self.knee_flexion()
        return [(a, np.full(len(b), -np.inf), b)] if len(a) else []

    # -- starting point -------------------------------------------------------------

    def random_starts(self, count: int) -> list[np.ndarray]:
        """``count`` seeded random starts: the initial guess plus N(0, 0.3²) in x.

        The seed is a function of the period and the knee lock, so the same
        problem gets the same starts in every process.
        """
        seed = round(self.options.period * 1e6) * 7 + LOCK_MODES.index(self.options.lock_knee)
        rng, x0 = np.random.default_rng(seed), self.initial_guess()
        return [x0 + rng.normal(scale=0.3, size=self.n_x) for _ in range(count)]

    def initial_guess(self, height: float = 1.0) -> np.ndarray:
        """Angles linear in time between the two touchdown postures, both feet on the ground.

        Args:
            height: The hip's height over the ground at touchdown, as a fraction of the
                straight-legged height [-], in (0, 1]: 1, straight legs (the default);
                below 1, a crouch with the knees flexed the way the knee rows allow
                (the shank and thigh of each leg by the law of cosines; knees not locked).

        Raises:
            InputError: a height out of (0, 1], a crouch with a knee locked, or a step
                longer than the legs reach.
        """
        if not 0.0 < height <= 1.0:
            raise InputError(f"a crouched guess's hip height must be in (0, 1], not {height}")
        if height < 1.0 and self.options.lock_knee != "none":
            raise InputError(
                f"a crouched guess needs both knees free, not --lock-knee {self.options.lock_knee}"
            )
        links = self.biped.links
        stance_leg = links[0].length + links[1].length
        swing_leg = links[2].length + links[3].length
        half = self.options.step_length / 2
        if half >= min(stance_leg, swing_leg):
            raise InputError(
                f"step length {self.options.step_length} m is out of reach: legs "
                f"{min(stance_leg, swing_leg):.4g} m long reach less than "
                f"{2 * min(stance_leg, swing_leg):.4g} m"
            )
        hip = self.target / 2 + height * np.sqrt(stance_leg**2 - half**2) * self.normal
        up = np.arctan2(hip[0], hip[1])
        down = np.arctan2(self.target[0] - hip[0], self.target[1] - hip[1]) % (2 * np.pi)
        theta_e = np.array([up, up, down, down])
        if height < 1.0:  # knee flexion θ2 - θ1 < 0 and θ3 - θ4 < 0 (knee_flexion)
            stance = _bent(float(np.linalg.norm(hip)), links[0].length, links[1].length)
            swing = _bent(
                float(np.linalg.norm(self.target - hip)), links[3].length, links[2].length
            )
            theta_e += np.array([stance[0], -stance[1], -swing[1], swing[0]])
        theta_b = exchange_angles(theta_e)
        m = self.options.segments
        knots = np.zeros((m + 1, N_DERIV, N_LINKS))
        for j, t in enumerate(self.basis.knot_times):
            knots[j, 0] = theta_b + (theta_e - theta_b) * t / self.options.period
            knots[j, 1] = (theta_e - theta_b) / self.options.period
        return self.x_from_knots(knots)


def _bent(reach: float, shank: float, thigh: float) -> tuple[float, float]:
    """The angles [rad] between a leg's foot-to-hip line and its shank, and its thigh,
    with the foot and the hip ``reach`` [m] apart (law of cosines; straight if out of reach,
    folded if nearer than the links' difference)."""

    def angle(near: float, far: float) -> float:  # between the line and the link ``near``
        return float(np.arccos(np.clip((near**2 + reach**2 - far**2) / (2 * near * reach), -1, 1)))

    return angle(shank, thigh), angle(thigh, shank)
