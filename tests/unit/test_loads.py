"""flow.loads: the paper's Eq. 5 against the steady Bernoulli equation, the backward
difference against exact derivatives, integrated loads against exact integrals on closed
polygons, and the compiled one-pass kernel against the NumPy functions (1e-12 relative)."""

import numpy as np
import pytest

from biofoil.body.geometry import Panels, cylinder, naca4
from biofoil.flow.loads import dphi_dt, integrate_loads, pressure_and_loads, pressure_coefficient

RNG = np.random.default_rng(7)


def test_eq5_is_steady_bernoulli_in_the_body_frame():
    """A body translating at V (|V| = U) through fluid at rest, flow steady in its frame:
    dphi/dt following the surface is 0 and Eq. 5 must equal 1 - |Q - V|^2 / U^2 (Q absolute
    flow velocity, Q - V the velocity relative to the body). Random Q, V; tolerance 1e-13."""
    U = 1.7
    ang = RNG.uniform(0, 2 * np.pi, 50)
    V = U * np.column_stack([np.cos(ang), np.sin(ang)])
    Q = RNG.normal(size=(50, 2))
    cp = pressure_coefficient(Q, V, np.zeros(50), U)
    np.testing.assert_allclose(cp, 1.0 - np.sum((Q - V) ** 2, axis=1) / U**2, rtol=0,
                               atol=1e-13)


def test_eq5_on_a_translating_cylinder_is_1_minus_4_sin2():
    """Cylinder moving at -U x in fluid at rest: the exact (dipole) flow on its surface,
    q = 2 (W . e_r) e_r - W with W = (-U, 0), and the steady-frame Cp = 1 - 4 sin^2(theta)
    (tolerance 1e-13)."""
    U = 2.0  # the surface values do not depend on the radius
    th = np.linspace(0, 2 * np.pi, 37)
    # on r = R that is -U (cos 2 theta, sin 2 theta)
    Q = -U * np.column_stack([np.cos(2 * th), np.sin(2 * th)])
    V = np.tile([-U, 0.0], (len(th), 1))
    cp = pressure_coefficient(Q, V, np.zeros(len(th)), U)
    np.testing.assert_allclose(cp, 1.0 - 4.0 * np.sin(th) ** 2, atol=1e-13)


def test_uniform_flow_unsteady_term():
    """Fluid at rest (Q = 0): Cp is -2 dphi/dt / U^2 exactly."""
    d = RNG.normal(size=8)
    np.testing.assert_allclose(pressure_coefficient(np.zeros((8, 2)), RNG.normal(size=(8, 2)),
                                                    d, 2.0), -2.0 * d / 4.0, rtol=1e-15)


def test_dphi_dt_exact_for_quadratics():
    """Three levels: second order, exact for phi = a + b t + c t^2 (derivative at the last
    level, 1e-9 relative for dt = 1e-3); two levels exact for linear; one level is zero."""
    a, b, c = RNG.normal(size=(3, 5))
    dt, t = 1e-3, 0.7
    hist = [a + b * s + c * s**2 for s in (t - 2 * dt, t - dt, t)]
    np.testing.assert_allclose(dphi_dt(hist, dt), b + 2 * c * t, rtol=1e-9)
    lin = [a + b * s for s in (t - dt, t)]
    np.testing.assert_allclose(dphi_dt(lin, dt), b, rtol=1e-9)
    assert not np.any(dphi_dt(hist[-1:], dt))


@pytest.mark.parametrize("nodes", [cylinder(40), naca4("0012", 60, 0.612)],
                         ids=["cylinder", "naca0012"])
def test_uniform_pressure_on_a_closed_contour_gives_no_load(nodes):
    """Sum n l = 0 and sum r x n l = 0 on any closed polygon: zero force and moment for a
    constant Cp (tolerance 1e-14 per unit Cp)."""
    p = Panels.from_nodes(nodes)
    fx, fy, m = integrate_loads(np.full(p.n, 0.8), p.normal, p.length, p.mid,
                                np.array([0.1, -0.2]))
    assert abs(fx) < 1e-14 and abs(fy) < 1e-14 and abs(m) < 1e-14


def test_hydrostatic_pressure_gives_the_area():
    """Cp = y (linear, so the midpoint rule is exact per panel): F = -closed integral of y n
    ds = (0, -area) by the divergence theorem; the polygon area to 1e-13 relative."""
    p = Panels.from_nodes(naca4("0012", 60, 1.0))
    fx, fy, _ = integrate_loads(p.mid[:, 1], p.normal, p.length, p.mid, np.zeros(2))
    assert abs(fx) < 1e-15
    assert fy == pytest.approx(-p.area(), rel=1e-13)
    assert p.area() == pytest.approx(0.0821, rel=0.01)  # NACA 0012: 0.6851 t c^2


def test_compiled_kernel_matches_numpy():
    """pressure_and_loads (numba, one pass) against pressure_coefficient + integrate_loads:
    1e-12 relative."""
    p = Panels.from_nodes(naca4("0012", 40, 0.612))
    q, v = RNG.normal(size=(p.n, 2)), RNG.normal(size=(p.n, 2))
    d = RNG.normal(size=p.n)
    mp = np.array([0.2, 0.01])
    cp, fx, fy, m = pressure_and_loads(q, v, d, 1.3, p.normal, p.length, p.mid, mp[0], mp[1])
    cp_ref = pressure_coefficient(q, v, d, 1.3)
    np.testing.assert_allclose(cp, cp_ref, rtol=1e-12)
    ref = integrate_loads(cp_ref, p.normal, p.length, p.mid, mp)
    scale = np.sum(np.abs(cp_ref) * p.length)
    np.testing.assert_allclose([fx, fy, m], ref, rtol=1e-12, atol=1e-12 * scale)
