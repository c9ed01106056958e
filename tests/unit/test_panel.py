"""flow.panel: the steady Hess-Smith solve and one unsteady instant against exact potential
flow (circular cylinder), the solver's own conditions (no penetration, Kelvin, Kutta) checked
from its output, thin-airfoil lift, and the compiled path against the NumPy reference."""

import numpy as np
import pytest

from biofoil.body.geometry import Panels, cylinder, naca4
from biofoil.flow.panel import (
    BodyInstant,
    body_matrices,
    solve_instant,
    steady_solve,
    unwrap_angles,
)

NONE2, NONE = np.zeros((0, 2)), np.zeros(0)


def _angle(p: Panels) -> np.ndarray:
    c = p.nodes[:-1].mean(axis=0)  # the cylinder's centre (regular polygon)
    return np.arctan2(p.mid[:, 1] - c[1], p.mid[:, 0] - c[0])


def test_steady_cylinder_surface_speed_is_2U_sin_theta():
    """|q_t| = 2 U |sin theta| and Cp = 1 - 4 sin^2 theta at the panel centres. Constant
    source panels on a regular polygon reproduce the circle's values there to round-off;
    tolerance 1e-10. No circulation on a symmetric body at zero incidence (1e-12)."""
    p = Panels.from_nodes(cylinder(64, 1.0))
    s = steady_solve(p, 0.0, 1.5)
    th = _angle(p)
    np.testing.assert_allclose(np.abs(s.qt), 2 * 1.5 * np.abs(np.sin(th)), atol=1e-10)
    np.testing.assert_allclose(s.cp, 1 - 4 * np.sin(th) ** 2, atol=1e-10)
    assert abs(s.gamma) < 1e-12


def test_steady_naca0012_lift_slope_and_kutta_joukowski():
    """NACA 0012 at 2 deg, 160 panels: the lift slope is the thick-section potential-flow value
    2 pi (1 + 0.77 t/c) = 6.86 / rad (2 %), and the pressure-integrated lift agrees with
    Kutta-Joukowski -2 Gamma / (U c) to 1 %; the moment about the LE is about -cl / 4 (5 %)."""
    p = Panels.from_nodes(naca4("0012", 160, 1.0))
    a = np.radians(2.0)
    s = steady_solve(p, a)
    assert s.cl / a == pytest.approx(2 * np.pi * (1 + 0.77 * 0.12), rel=0.02)
    assert s.cl == pytest.approx(s.cl_circulation, rel=0.01)
    assert s.cm_le == pytest.approx(-s.cl / 4, rel=0.05)


def _translating_cylinder(U=1.3, n=64):
    p = Panels.from_nodes(cylinder(n, 1.0))
    v = np.array([-U, 0.0])
    return p, BodyInstant(p, np.tile(v, (p.n, 1)), v, np.eye(2))


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_translating_cylinder_is_the_exact_dipole(backend):
    """A cylinder moving at -U through fluid at rest (non-lifting instant): the normal velocity
    of the fluid equals that of the wall (residual < 1e-13 U, recomputed from sol.q), and the
    absolute surface speed of the dipole flow is U everywhere (1e-10)."""
    U = 1.3
    p, body = _translating_cylinder(U)
    mats = body_matrices(p, backend=backend)
    sol = solve_instant(body, mats, NONE2, NONE, NONE, 0.0, 0.01, 0.02, None,
                        lifting=False, backend=backend)
    vn = np.einsum("ik,ik->i", sol.q - body.v_cp, p.normal)
    assert np.max(np.abs(vn)) < 1e-13 * U
    assert sol.residual_normal < 1e-13
    np.testing.assert_allclose(np.hypot(*sol.q.T), U, atol=1e-10)
    # the exact dipole: q = 2 (W . e_r) e_r - W with W the body velocity
    th = _angle(p)
    er = np.column_stack([np.cos(th), np.sin(th)])
    W = body.v_cp
    np.testing.assert_allclose(sol.q, 2 * np.sum(W * er, 1)[:, None] * er - W, atol=1e-10)


def _lifting_instant(backend, n=40):
    """NACA 0012 at 0.1 rad incidence, moving at -1 m/s, with five earlier vortices; Gamma_{k-1}
    chosen so the body is not in its steady state."""
    pa = Panels.from_nodes(naca4("0012", n, 1.0))
    c, s = np.cos(-0.1), np.sin(-0.1)
    R = np.array([[c, -s], [s, c]])
    mats = body_matrices(pa, backend=backend)
    pi = Panels.from_nodes(pa.nodes @ R.T)
    v = np.array([-1.0, 0.0])
    body = BodyInstant(pi, np.tile(v, (pa.n, 1)), v, R)
    rng = np.random.default_rng(1)
    pos = np.column_stack([rng.uniform(1.2, 2.0, 5), rng.uniform(-0.3, 0.3, 5)])
    g = rng.normal(scale=0.01, size=5)
    gamma_prev = -g.sum() - 0.002
    sol = solve_instant(body, mats, pos, g, np.full(5, np.nan), gamma_prev, 0.01,
                        0.02, None, lifting=True, backend=backend)
    return body, gamma_prev, sol


def test_lifting_instant_conditions():
    """From the solution alone: no penetration (1e-13 of the speed), Kelvin gamma_w Delta =
    Gamma_{k-1} - Gamma_k (1e-14 absolute), the unsteady Kutta condition (Eq. 2) q_0^2 -
    q_{N-1}^2 = -2 (Gamma_k - Gamma_{k-1}) / dt with q relative to the surface (1e-9 of its
    terms), and a wake panel leaving the trailing edge."""
    body, gp, sol = _lifting_instant("numba")
    pan = body.panels
    vn = np.einsum("ik,ik->i", sol.q - body.v_cp, pan.normal)
    assert np.max(np.abs(vn)) < 1e-13
    assert sol.wake_panel_circulation == pytest.approx(gp - sol.gamma_bound, abs=1e-14)
    assert sol.gamma_bound == pytest.approx(sol.gamma * pan.perimeter, rel=1e-14)
    qt = np.einsum("ik,ik->i", sol.q - body.v_cp, pan.tangent)
    lhs, rhs = qt[0] ** 2 - qt[-1] ** 2, -2 * (sol.gamma_bound - gp) / 0.01
    assert lhs == pytest.approx(rhs, abs=1e-9 * (abs(lhs) + abs(rhs)))
    a, b = sol.wake_panel
    np.testing.assert_array_equal(a, pan.nodes[0])
    assert np.hypot(*(b - a)) == pytest.approx(sol.delta) and sol.delta > 0


def test_impulsive_start_kelvin_total_is_zero():
    """From rest (no earlier vortices, Gamma_{k-1} = 0): bound + wake-panel circulation = 0
    (1e-15 absolute) and the bound circulation is clockwise (lift up at positive incidence)."""
    p = Panels.from_nodes(naca4("0012", 40, 1.0))
    c, s = np.cos(-0.1), np.sin(-0.1)
    R = np.array([[c, -s], [s, c]])
    pi = Panels.from_nodes(p.nodes @ R.T)
    v = np.array([-1.0, 0.0])
    sol = solve_instant(BodyInstant(pi, np.tile(v, (p.n, 1)), v, R), body_matrices(p), NONE2,
                        NONE, NONE, 0.0, 0.01, 0.02, None)
    assert sol.gamma_bound + sol.wake_panel_circulation == pytest.approx(0.0, abs=1e-15)
    assert sol.gamma_bound < 0


def test_compiled_instant_matches_numpy_reference():
    """The compiled wake-panel iteration against the NumPy loop: both converge to 1e-10 in
    the wake panel, so the unknowns agree to 1e-9 relative."""
    _, _, a = _lifting_instant("numba")
    _, _, b = _lifting_instant("numpy")
    for f in ("sigma", "gamma", "delta", "theta_w", "gamma_w", "q", "phi"):
        x, y = np.asarray(getattr(a, f), float), np.asarray(getattr(b, f), float)
        assert np.max(np.abs(x - y)) <= 1e-9 * np.max(np.abs(y)), f


def test_unwrap_angles_continues_previous():
    """The result equals raw modulo 2 pi (1e-12) and lies within pi of previous."""
    rng = np.random.default_rng(3)
    prev = rng.uniform(-20, 20, 200)
    raw = rng.uniform(-np.pi, np.pi, 200)
    out = unwrap_angles(raw, prev)
    k = (out - raw) / (2 * np.pi)
    np.testing.assert_allclose(k, np.round(k), atol=1e-12)
    assert np.all(np.abs(out - prev) <= np.pi + 1e-12)
