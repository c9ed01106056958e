"""The fluid-impulse diagnostic (flow.wake.fluid_impulse) at a sharp trailing edge, against the
exact impulse of Joukowski and Karman-Trefftz sections from their conformal maps
(studies/validation/conformal.py, itself checked on the ellipse) -- issue [fidelity] 1."""

import numpy as np
import pytest

from biofoil.body.geometry import Panels
from biofoil.flow.panel import BodyInstant, body_matrices, solve_instant
from biofoil.flow.wake import Wake, fluid_impulse
from biofoil.studies.validation.conformal import Section, joukowski, karman_trefftz

N2, N0 = np.zeros((0, 2)), np.zeros(0)
KT16 = karman_trefftz(0.12, 16.0)   # NACA 0012's thickness and trailing-edge angle
JOUK = joukowski(0.12)              # a cusp


@pytest.mark.parametrize("R, c", [(1.0, 0.5), (1.0, 0.9)])
def test_conformal_reference_gives_the_exact_ellipse(R, c):
    """mu = 0 maps the circle onto an ellipse with semi-axes a, b = R +- c^2 / R: impulses
    rho pi b^2 U_x, rho pi a^2 U_y (Lamb art. 72), and for a turn about the left vertex the
    centre's velocity (0, Omega a) times rho pi a^2."""
    S = Section(c, 0j, 0.0, R)
    a, b = R + c * c / R, R - c * c / R
    ix = S.impulse(np.array([1.0, 0.0]), chord=2 * a)
    iy = S.impulse(np.array([0.0, 1.0]), chord=2 * a)
    ir = S.impulse(np.zeros(2), omega=1.0, chord=2 * a)
    np.testing.assert_allclose(ix, [np.pi * b * b, 0.0], rtol=1e-7, atol=1e-12)
    np.testing.assert_allclose(iy, [0.0, np.pi * a * a], rtol=1e-7, atol=1e-12)
    np.testing.assert_allclose(ir, [0.0, np.pi * a ** 3], rtol=1e-7, atol=1e-12)


def test_conformal_kutta_circulation_is_joukowskis():
    """Symmetric Joukowski section moving at U with incidence alpha: Gamma = 4 pi U R' sin
    alpha with R' the circle radius in the body frame's scale (Milne-Thomson 7.2)."""
    al = np.radians(5.0)
    U = -np.array([np.cos(al), -np.sin(al)])
    s, _ = JOUK.frame()
    g = JOUK.kutta_circulation(U)
    assert g == pytest.approx(4 * np.pi * s * JOUK.radius * np.sin(al), rel=1e-9)


def _nonlifting(S, n, case):
    p = Panels.from_nodes(S.contour(n))
    if case == "rot":
        v = np.column_stack([-p.mid[:, 1], p.mid[:, 0]])
        exact, k, vte = S.impulse(np.zeros(2), omega=1.0), 1, np.array([0.0, 1.0])
    else:
        u = np.array([1.0, 0.0]) if case == "x" else np.array([0.0, 1.0])
        v, vte = np.tile(u, (p.n, 1)), u
        exact, k = S.impulse(u), 0 if case == "x" else 1
    sol = solve_instant(BodyInstant(p, v, vte, np.eye(2)), body_matrices(p), N2, N0, N0, 0.0,
                        0.01, 0.002, None, lifting=False)
    return fluid_impulse(p, sol, Wake(), 1.0)[k] / exact[k] - 1.0


@pytest.mark.parametrize("section, case, tol40, order", [
    (KT16, "y", 0.03, 1.4), (KT16, "rot", 0.035, 1.4), (KT16, "x", 0.005, 1.6),
    (JOUK, "y", 0.04, 1.1), (JOUK, "rot", 0.045, 1.1)])
def test_nonlifting_impulse_converges_at_a_sharp_edge(section, case, tol40, order):
    """Added-mass impulse of a section without circulation, whose velocity is singular at the
    sharp edge: measured +2.3 % (KT16, sideways), +2.8 % (turning), -0.26 % (chordwise) at 40
    panels, falling at order 1.5-1.7 (Joukowski cusp: +3.1 %, order 1.2-1.3); the velocity
    form it replaced gave +44 % (KT16) and +127 % (cusp) at 40 panels."""
    e = [_nonlifting(section, n, case) for n in (40, 80, 160)]
    assert abs(e[0]) < tol40
    assert np.log2(abs(e[1] / e[2])) > order
    assert abs(e[2]) < abs(e[1]) < abs(e[0])


def _steady_lifting(S, n):
    """The unsteady solver iterated to its steady state (Gamma_{k-1} = Gamma_k, no shedding)."""
    al = np.radians(5.0)
    u = -np.array([np.cos(al), -np.sin(al)])
    p = Panels.from_nodes(S.contour(n))
    mats = body_matrices(p)
    body = BodyInstant(p, np.tile(u, (p.n, 1)), u, np.eye(2))
    g = 0.0
    for _ in range(600):
        sol = solve_instant(body, mats, N2, N0, N0, g, 0.05, 0.002, None)
        if abs(sol.gamma_bound - g) < 1e-12:
            break
        g = sol.gamma_bound
    else:
        raise AssertionError("the steady iteration did not converge")
    exact = S.impulse(u, gamma=S.kutta_circulation(u))
    return (fluid_impulse(p, sol, Wake(), 1.0) - exact) / np.abs(exact).max()


def test_lifting_impulse_at_a_finite_angle_edge_converges():
    """Steady lifting KT16 section at 5 deg: impulse (added mass plus the Kutta circulation at
    the conformal centre) within 2.1 % at 40 panels, 0.35 % at 160 (measured 2.06, 0.82,
    0.33 %)."""
    e = [np.abs(_steady_lifting(KT16, n)).max() for n in (40, 80, 160)]
    assert e[0] < 0.021 and e[2] < 0.0035
    assert e[2] < e[1] < e[0]
