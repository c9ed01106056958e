"""flow.wakepanel (the compiled wake-panel iteration's building blocks): the Kutta root solves
the unsteady Kutta condition it comes from, the clamp keeps angles in the exterior sector,
and the quadratures and matrix passes against SciPy / NumPy references."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from biofoil.flow import wakepanel as wp

GLX, GLW = np.polynomial.legendre.leggauss(16)


def _kutta(g, qa0, qb0, qaN, qbN, P, gamma_prev, dt):
    """Eq. 2 with q0 = qa0 + g qb0, qN = qaN + g qbN (relative tangential speeds at the two
    trailing-edge panels): q0^2 - qN^2 + 2 (g P - Gamma_prev) / dt, and its scale."""
    q0, qN = qa0 + g * qb0, qaN + g * qbN
    return (q0**2 - qN**2 + 2 * (g * P - gamma_prev) / dt,
            q0**2 + qN**2 + 2 * abs(g * P - gamma_prev) / dt)


@pytest.mark.parametrize("seed", range(8))
def test_kutta_root_solves_the_kutta_condition(seed):
    """The root satisfies Eq. 2 to 1e-12 of its terms and is the root of the quadratic
    (numpy.roots) nearest Gamma_{k-1} / P, i.e. continuous with the previous step."""
    rng = np.random.default_rng(seed)
    qa0, qb0, qaN, qbN = rng.normal(size=4)
    P, dt = rng.uniform(1.5, 2.5), rng.uniform(1e-3, 2e-2)
    gamma_prev = rng.normal(scale=0.05)
    g, ok = wp.kutta_root(qa0, qb0, qaN, qbN, 2 * P / dt, -2 * gamma_prev / dt, gamma_prev / P)
    assert ok
    res, scale = _kutta(g, qa0, qb0, qaN, qbN, P, gamma_prev, dt)
    assert abs(res) <= 1e-12 * scale
    a2 = qb0**2 - qbN**2
    a1 = 2 * (qa0 * qb0 - qaN * qbN) + 2 * P / dt
    a0 = qa0**2 - qaN**2 - 2 * gamma_prev / dt
    roots = np.roots([a2, a1, a0]).real
    assert g == pytest.approx(roots[np.argmin(np.abs(roots - gamma_prev / P))], rel=1e-10)


def test_kutta_root_linear_case_and_no_real_root():
    """qb0 = +-qbN makes Eq. 2 linear (one root, exact to 1e-14); a negative discriminant
    returns ok = False."""
    g, ok = wp.kutta_root(0.3, 0.7, -0.2, 0.7, 2 * 2.0 / 0.01, -2 * 0.01 / 0.01, 0.01 / 2.0)
    assert ok
    assert _kutta(g, 0.3, 0.7, -0.2, 0.7, 2.0, 0.01, 0.01)[0] == pytest.approx(0.0, abs=1e-14)
    # a2 g^2 + a1 g + a0 with a2 = 1, a1 = 2 P / dt small against a0 > 0: no real root
    _, ok = wp.kutta_root(10.0, 1.0, 0.0, 0.0, 2e-4, 2.0, -1.0 / 1e-4)
    assert not ok


def test_clamp_to_exterior():
    """Angles within half_sector of the bisector are returned unchanged (bit for bit); others
    go to the nearer edge of the sector (or the side given), 1e-15."""
    bis, half = 0.3, 2.5
    for th in (0.3, 1.0, -2.0, 0.3 + 2 * np.pi):
        assert wp.clamp_to_exterior(th, bis, half, math.nan) == th
    out = wp.clamp_to_exterior(bis + 3.0, bis, half, math.nan)
    assert out == pytest.approx(bis + half, abs=1e-15)
    out = wp.clamp_to_exterior(bis - 3.0, bis, half, math.nan)
    assert out == pytest.approx(bis - half, abs=1e-15)
    out = wp.clamp_to_exterior(bis + 3.0, bis, half, bis - 0.1)  # side: below the bisector
    assert out == pytest.approx(bis - half, abs=1e-15)


@pytest.mark.parametrize("seg", [((1.0, -0.5), (2.0, 0.7)), ((0.3, 0.4), (-0.8, 1.1)),
                                 ((-1.0, -2.0), (1.5, -0.3))])
def test_segment_angle_integral_matches_quadrature(seg):
    """Integral of atan2 along a segment (16-point Gauss-Legendre) against scipy.quad, on
    segments that do not cross the branch cut: 1e-10 relative to the segment length."""
    (ax, ay), (bx, by) = seg
    L = math.hypot(bx - ax, by - ay)
    ref = quad(lambda s: math.atan2(ay + s * (by - ay), ax + s * (bx - ax)), 0, 1,
               epsabs=1e-14)[0] * L
    got = wp.segment_angle_integral(ax, ay, bx, by, GLX, GLW)
    assert got == pytest.approx(ref, abs=1e-10 * L)


def test_surface_velocity_matches_matrix_products():
    """The one-pass compiled product against NumPy (1e-12 relative)."""
    rng = np.random.default_rng(4)
    n = 24
    An, At = rng.normal(size=(2, n, n))
    Bn, Bt, Cn, Ct, Fn, Ft, sigma = rng.normal(size=(7, n))
    ang = rng.uniform(0, 2 * np.pi, n)
    tan = np.column_stack([np.cos(ang), np.sin(ang)])
    nrm = np.column_stack([-tan[:, 1], tan[:, 0]])
    Qn, Qt, q = wp.surface_velocity(sigma, 0.7, -0.3, An, At, Bn, Bt, Cn, Ct, Fn, Ft, nrm, tan)
    rn = An @ sigma + 0.7 * Bn - 0.3 * Cn + Fn
    rt = At @ sigma + 0.7 * Bt - 0.3 * Ct + Ft
    np.testing.assert_allclose(Qn, rn, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(Qt, rt, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(q, rn[:, None] * nrm + rt[:, None] * tan, rtol=1e-12, atol=1e-12)


def test_integrate_surface_potential_recovers_a_smooth_potential():
    """Qt = dphi/ds of phi(s) = sin(2 pi s / P) round a 200-panel circle: the integrated
    potential equals phi at the centres to second order (1e-3 of its amplitude) and exactly
    at the starting panel."""
    n = 200
    L = np.full(n, 1.0 / n)
    s = (np.arange(n) + 0.5) / n
    qt = 2 * np.pi * np.cos(2 * np.pi * s)
    i0 = 37
    phi = wp.integrate_surface_potential(np.sin(2 * np.pi * s[i0]), qt, L, i0)
    assert phi[i0] == np.sin(2 * np.pi * s[i0])
    np.testing.assert_allclose(phi, np.sin(2 * np.pi * s), atol=1e-3)
