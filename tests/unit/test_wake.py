"""flow.wake: Kelvin's theorem through shedding, free-vortex dynamics against the analytic
motion of point vortices, the keep-out rule, the added-mass impulse of a translating
cylinder, and the compiled kernels against their NumPy references (1e-12)."""

import numpy as np
import pytest

from biofoil.body.geometry import Panels, cylinder, naca4
from biofoil.flow.panel import BodyInstant, body_matrices, solve_instant
from biofoil.flow.wake import (
    Wake,
    amalgamate,
    amalgamate_np,
    flow_velocity,
    fluid_impulse,
    keep_out_of_body,
    shed_and_convect,
)

CORE = 0.002
NONE2, NONE = np.zeros((0, 2)), np.zeros(0)


def _far_body(wake: Wake, offset=1.0e3):
    """A small cylinder at rest, ``offset`` m away, solved (non-lifting) in the vortices' flow:
    its influence on them is O(Gamma R^2 / offset^3), below 1e-10."""
    p = Panels.from_nodes(cylinder(16, 0.1) + np.array([offset, 0.0]))
    body = BodyInstant(p, np.zeros((p.n, 2)), np.zeros(2), np.eye(2))
    sol = solve_instant(body, body_matrices(p), wake.pos, wake.gamma,
                        np.full(wake.m, np.nan), 0.0, 0.01, CORE, None, lifting=False)
    return p, sol


def _two_vortices(d=0.2, g=0.3):
    return Wake(np.array([[-d / 2, 0.1], [d / 2, 0.1]]), np.array([g, g]),
                np.full(2, np.nan))


def test_single_blob_does_not_move_itself():
    """The self term of a Krasny blob is zero: alone in (practically) still fluid it stays put
    (displacement < 1e-10 dt)."""
    w = Wake(np.array([[0.3, -0.2]]), np.array([1.0]), np.full(1, np.nan))
    p, sol = _far_body(w)
    dt = 0.05
    new = shed_and_convect(p, sol, w, CORE, dt)
    assert np.max(np.abs(new.pos - w.pos)) < 1e-10 * dt
    np.testing.assert_array_equal(new.gamma, w.gamma)


def test_two_equal_vortices_rotate_about_their_midpoint():
    """Two equal vortices Gamma at separation d: each moves perpendicular to the line joining
    them at Gamma / (2 pi d) = Gamma / (4 pi r), r = d / 2 the distance to the midpoint
    (counter-clockwise rotation at Gamma / (pi d^2)). Against the Krasny-regularised value
    Gamma d / (2 pi (d^2 + delta^2)) to 1e-9 relative, against the point vortex to 2 delta^2
    / d^2 = 2e-4; the midpoint is fixed (1e-12)."""
    d, g = 0.2, 0.3
    w = _two_vortices(d, g)
    p, sol = _far_body(w)
    u = flow_velocity(p, sol, w, CORE, w.pos)
    krasny = g * d / (2 * np.pi * (d * d + CORE * CORE))
    np.testing.assert_allclose(u, [[0.0, -krasny], [0.0, krasny]], rtol=0, atol=1e-9 * krasny)
    assert krasny == pytest.approx(g / (4 * np.pi * (d / 2)), rel=2 * CORE**2 / d**2)
    dt = 1e-3
    new = shed_and_convect(p, sol, w, CORE, dt)
    np.testing.assert_allclose(new.pos.mean(axis=0), w.pos.mean(axis=0), atol=1e-12)
    omega = np.arctan2(*(new.pos[1] - new.pos[0])[::-1]) / dt  # angle of the joining line
    assert omega == pytest.approx(g / (np.pi * d * d), rel=1e-3)


def _lifting(m=6, seed=2):
    """NACA 0012 at 0.1 rad moving at -1 m/s with m earlier vortices and a Kelvin-consistent
    history: Gamma_{k-1} = -sum of the wake."""
    rng = np.random.default_rng(seed)
    pa = Panels.from_nodes(naca4("0012", 40, 1.0))
    c, s = np.cos(-0.1), np.sin(-0.1)
    R = np.array([[c, -s], [s, c]])
    pi = Panels.from_nodes(pa.nodes @ R.T)
    v = np.array([-1.0, 0.0])
    w = Wake(np.column_stack([rng.uniform(1.1, 2.0, m), rng.uniform(-0.3, 0.3, m)]),
             rng.normal(scale=0.01, size=m), np.full(m, np.nan))
    sol = solve_instant(BodyInstant(pi, np.tile(v, (pa.n, 1)), v, R), body_matrices(pa),
                        w.pos, w.gamma, w.beta, -w.circulation, 0.01, CORE, None)
    return pi, sol, w


def test_shedding_conserves_total_circulation():
    """Kelvin: after shed_and_convect the wake holds the old vortices (same circulations) plus
    the wake panel's, so bound + wake = 0 (1e-15), starting from rest or with a history."""
    for m in (0, 6):
        pan, sol, w = _lifting(m)
        new = shed_and_convect(pan, sol, w, CORE, 0.01)
        assert new.m == w.m + 1
        np.testing.assert_array_equal(new.gamma[:-1], w.gamma)
        assert new.gamma[-1] == sol.wake_panel_circulation
        assert new.circulation + sol.gamma_bound == pytest.approx(0.0, abs=1e-15)
        a, b = sol.wake_panel  # the new vortex starts downstream of the trailing edge
        assert np.hypot(*(new.pos[-1] - 0.5 * (a + b))) < 0.05


def test_keep_out_of_body_moves_only_the_vortices_inside():
    """Cylinder of radius 0.5 centred at (0.5, 0): a vortex inside ends margin outside the
    surface (its distance from the centre >= R cos(pi / N), the polygon's inradius), the
    others are untouched; circulations unchanged (exact)."""
    p = Panels.from_nodes(cylinder(32, 1.0))
    pos = np.array([[0.5, 0.1], [2.0, 0.0], [0.5, 0.9], [0.3, -0.2]])
    w = Wake(pos, np.array([0.1, -0.2, 0.3, 0.4]), np.zeros(4))
    new, n = keep_out_of_body(w, p, 0.01)
    assert n == 2
    r = np.hypot(new.pos[:, 0] - 0.5, new.pos[:, 1])
    assert np.all(r[[0, 3]] > 0.5 * np.cos(np.pi / 32))
    np.testing.assert_array_equal(new.pos[[1, 2]], pos[[1, 2]])
    np.testing.assert_array_equal(new.gamma, w.gamma)


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_impulse_of_a_translating_cylinder_is_added_mass_times_velocity(backend):
    """Potential flow, no wake: the fluid impulse is m_a V with m_a = rho pi R^2 the added
    mass of a circular cylinder (64 panels: 0.5 %)."""
    p = Panels.from_nodes(cylinder(64, 1.0))
    V = np.array([-1.3, 0.4])
    body = BodyInstant(p, np.tile(V, (p.n, 1)), V, np.eye(2))
    sol = solve_instant(body, body_matrices(p), NONE2, NONE, NONE, 0.0, 0.01, CORE, None,
                        lifting=False)
    rho = 1000.0
    imp = fluid_impulse(p, sol, Wake(), rho, backend=backend)
    np.testing.assert_allclose(imp, rho * np.pi * 0.25 * V, rtol=5e-3)


def test_fluid_impulse_compiled_matches_numpy():
    pan, sol, w = _lifting()
    a = fluid_impulse(pan, sol, w, 1000.0, backend="numba")
    b = fluid_impulse(pan, sol, w, 1000.0, backend="numpy")
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * np.max(np.abs(b)))


def test_amalgamate_compiled_matches_reference_and_conserves_moments():
    """Far-wake merging: the compiled kernel equals amalgamate_np (1e-12); total circulation
    and its first moment are conserved (1e-12 relative); something is merged."""
    rng = np.random.default_rng(5)
    m = 60
    pos = np.column_stack([np.linspace(5, 12, m), 0.05 * rng.normal(size=m)])
    g = np.abs(rng.normal(size=m)) * np.where(np.arange(m) % 8 < 4, 1.0, -1.0)
    w = Wake(pos, g, rng.uniform(-1, 1, m))
    a, na = amalgamate(w, np.zeros(2), 4.0, 0.2, parity=1, backend="numba")
    b, nb = amalgamate_np(w, np.zeros(2), 4.0, 0.2, parity=1)
    assert na == nb > 0 and a.m == w.m - na
    for x, y in ((a.pos, b.pos), (a.gamma, b.gamma), (a.beta, b.beta)):
        np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-12)
    assert a.circulation == pytest.approx(w.circulation, rel=1e-12)
    np.testing.assert_allclose(a.gamma @ a.pos, w.gamma @ w.pos, rtol=1e-12)
