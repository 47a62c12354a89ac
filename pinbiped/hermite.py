"""7th-order Hermite trajectories on m subsections (the paper's Eq. 9-10).

On a subsection of length h with local time s = (t - t_j) / h in [0, 1], each
angle is θ(t) = Σ_k [H_k0(s) c_{j,k} + H_k1(s) c_{j+1,k}], k = 0..3, where
c_{j,k} = θ^(k)(t_j) h^k is the k-th derivative at knot j scaled by h^k. The
eight basis polynomials of degree 7 match value and first three derivatives at
both ends, so neighbouring subsections sharing a knot join C³.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import factorial

import numpy as np

__all__ = ["N_DERIV", "HermiteBasis"]

#: θ, θ', θ'', θ''' at each knot
N_DERIV = 4
_DEGREE = 2 * N_DERIV - 1


def _falling_and_powers(k: int) -> tuple[np.ndarray, np.ndarray]:
    """i! / (i - k)! (0 for i < k) and the powers max(i - k, 0), i = 0..7."""
    n = np.arange(_DEGREE + 1)
    falling = np.array([factorial(i) // factorial(i - k) if i >= k else 0 for i in n])
    return falling, np.maximum(n - k, 0)


_MONOMIALS = tuple(_falling_and_powers(k) for k in range(_DEGREE + 1))


def _monomial_derivative(s: np.ndarray | float, k: int) -> np.ndarray:
    """Rows of d^k/ds^k [1, s, ..., s^7] at each s (len(s) x 8, or 8 for a scalar)."""
    falling, powers = _MONOMIALS[k] if k < len(_MONOMIALS) else _falling_and_powers(k)
    return falling * np.asarray(s, dtype=float)[..., None] ** powers


def _basis_coefficients() -> np.ndarray:
    """Monomial coefficients (8 x 8) of the basis: column 2k + e is H_ke (e = 0 start, 1 end)."""
    conditions = np.array(
        [_monomial_derivative(s, k) for k in range(N_DERIV) for s in (0.0, 1.0)]
    )  # row 2k + e: k-th derivative at end e
    return np.linalg.inv(conditions)


_COEF = _basis_coefficients()
# Column of E (relative to 4 j) that basis function 2k + e of subsection j fills: 4 e + k.
_COLUMNS = np.array([N_DERIV * e + k for k in range(N_DERIV) for e in (0, 1)])


@dataclass(frozen=True)
class HermiteBasis:
    """Uniform 7th-order Hermite basis on [0, period] with ``segments`` subsections.

    Knot coefficients are stored as an array ``C`` of shape
    (segments + 1, 4 derivatives, n_angles) holding θ^(k)(t_j) h^k.
    """

    period: float
    segments: int = 1

    @property
    def h(self) -> float:
        """Subsection length [s]."""
        return self.period / self.segments

    @property
    def knot_times(self) -> np.ndarray:
        """Knot times t_0..t_m [s]."""
        return np.linspace(0.0, self.period, self.segments + 1)

    def matrix(self, t: np.ndarray, derivative: int = 0) -> np.ndarray:
        """Evaluation matrix E (len(t) x (m+1)*4): θ^(d)(t) = E @ C.reshape(-1, n_angles).

        Args:
            t: Times in [0, period] [s].
            derivative: d = 0..3, the time derivative evaluated [rad/s^d].
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        m, h = self.segments, self.h
        seg = np.minimum(np.maximum(np.floor(t / h).astype(int), 0), m - 1)  # np.clip: slower
        s = t / h - seg
        # d^d/ds^d of the monomials at s, then the basis: (n_t, 8) @ (8, 8).
        basis = _monomial_derivative(s, derivative) @ _COEF / h**derivative
        out = np.zeros((t.size, (m + 1) * N_DERIV))
        out[np.arange(t.size)[:, None], seg[:, None] * N_DERIV + _COLUMNS] = basis
        return out

    def scale(self) -> np.ndarray:
        """h^k for k = 0..3: knot derivative θ^(k) = c_k / h^k."""
        return self.h ** np.arange(N_DERIV)

    def coefficients(self, derivatives: np.ndarray) -> np.ndarray:
        """Scaled coefficients C from knot derivatives (m+1, 4, n) [rad/s^k]."""
        return np.asarray(derivatives) * self.scale()[None, :, None]

    def derivatives(self, coefficients: np.ndarray) -> np.ndarray:
        """Knot derivatives θ^(k)(t_j) (m+1, 4, n) from scaled coefficients C."""
        return np.asarray(coefficients) / self.scale()[None, :, None]

    def evaluate(self, coefficients: np.ndarray, t: np.ndarray, derivative: int = 0) -> np.ndarray:
        """θ^(d)(t) (len(t) x n) from coefficients C of shape (m+1, 4, n)."""
        c = np.asarray(coefficients)
        return self.matrix(t, derivative) @ c.reshape(-1, c.shape[-1])
