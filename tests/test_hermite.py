"""7th-order Hermite basis: boundary states and polynomials of degree <= 7 reproduced."""

from __future__ import annotations

import numpy as np
import pytest

from pinbiped.hermite import HermiteBasis


def _knots(poly: np.polynomial.Polynomial, times: np.ndarray) -> np.ndarray:
    return np.array([[[poly.deriv(k)(t) if k else poly(t)] for k in range(4)] for t in times])


@pytest.mark.parametrize("segments", [1, 2, 5])
def test_degree_7_polynomials_reproduced(segments: int) -> None:
    rng = np.random.default_rng(segments)
    basis = HermiteBasis(0.6, segments)
    t = np.linspace(0, 0.6, 97)
    for degree in range(8):
        poly = np.polynomial.Polynomial(rng.normal(size=degree + 1))
        coef = basis.coefficients(_knots(poly, basis.knot_times))
        for d in range(4):
            exact = poly.deriv(d)(t)
            # Round-off bound: coefficient size, amplified by 1/h^d for the d-th derivative.
            scale = (1 + np.abs(coef).max()) / basis.h**d
            np.testing.assert_allclose(basis.evaluate(coef, t, d)[:, 0], exact, atol=1e-12 * scale)


def test_boundary_states_reproduced_and_c3_at_inner_knots() -> None:
    rng = np.random.default_rng(7)
    basis = HermiteBasis(0.8, 3)
    knots = rng.normal(size=(4, 4, 2))
    coef = basis.coefficients(knots)
    grid = np.linspace(0.0, 0.8, 4001)
    delta = 1e-7
    for j, tj in enumerate(basis.knot_times):
        for d in range(4):
            scale = (1 + np.abs(coef).max()) / basis.h**d
            at = basis.evaluate(coef, np.array([tj]), d)[0]  # right subsection's start
            np.testing.assert_allclose(at, knots[j, d], atol=1e-11 * scale)
            if j == 0:
                continue
            # Left subsection's end, by a Taylor bound on the next derivative.
            bound = delta * np.abs(basis.evaluate(coef, grid, d + 1)).max() * 1.01
            left = basis.evaluate(coef, np.array([tj - delta]), d)[0]
            assert np.all(np.abs(left - knots[j, d]) <= bound + 1e-11 * scale)
