"""Kernels against quadrature, analytic limits, and numba against NumPy."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from biofoil.flow import farfield
from biofoil.flow import singularities as sg
from biofoil.flow.bodymatrix import dense_solve


def _panel(a, b):
    return np.array([a, b], dtype=float)


def _quad_velocity(a, b, p, kind):
    a, b, p = map(np.asarray, (a, b, p))
    ln = np.hypot(*(b - a))

    def f(s, k):
        d = p - (a + (b - a) * s)
        r2 = d @ d
        v = d / r2 if kind == "source" else np.array([-d[1], d[0]]) / r2
        return v[k] * ln / (2 * np.pi)

    return np.array([quad(f, 0, 1, args=(k,), epsabs=1e-13, epsrel=1e-12)[0] for k in (0, 1)])


@pytest.mark.parametrize("p", [(0.3, 0.5), (1.2, -0.1), (-0.4, -0.7), (0.35, 0.02)])
def test_panel_velocity_matches_quadrature(p):
    a, b = (0.1, 0.2), (0.7, -0.1)
    us, uv = sg.panel_influence(_panel(a, b), np.array([p]))
    np.testing.assert_allclose(us[0, 0], _quad_velocity(a, b, p, "source"), atol=1e-10)
    np.testing.assert_allclose(uv[0, 0], _quad_velocity(a, b, p, "vortex"), atol=1e-10)


def test_source_potential_matches_quadrature():
    a, b = np.array([0.1, 0.2]), np.array([0.7, -0.1])
    ln = np.hypot(*(b - a))
    for p in [(0.3, 0.5), (1.0, 0.0), (0.2, -0.3)]:
        p = np.array(p)
        ref = quad(lambda s, p=p: np.log(np.hypot(*(p - (a + (b - a) * s)))) * ln / (2 * np.pi),
                   0, 1)[0]
        assert sg.source_potential(_panel(a, b), p[None])[0, 0] == pytest.approx(ref, abs=1e-12)


def test_far_field_is_point_source_and_point_vortex():
    nodes = _panel((0.0, 0.0), (0.01, 0.0))
    p = np.array([[3.0, 4.0]])
    us, uv = sg.panel_influence(nodes, p)
    c = np.array([0.005, 0.0])
    d = p[0] - c
    r2 = d @ d
    np.testing.assert_allclose(us[0, 0], 0.01 * d / (2 * np.pi * r2), rtol=1e-5)
    np.testing.assert_allclose(uv[0, 0], 0.01 * np.array([-d[1], d[0]]) / (2 * np.pi * r2),
                               rtol=1e-5)


def test_jump_across_sheet_equals_strength():
    nodes = _panel((0.0, 0.0), (1.0, 0.0))
    eps = 1e-9
    pts = np.array([[0.4, eps], [0.4, -eps]])
    us, uv = sg.panel_influence(nodes, pts)
    # source: normal velocity jumps by sigma; vortex: tangential velocity jumps by -gamma
    assert us[0, 0, 1] - us[1, 0, 1] == pytest.approx(1.0, abs=1e-6)
    assert uv[0, 0, 0] - uv[1, 0, 0] == pytest.approx(-1.0, abs=1e-6)


def test_self_influence_is_exterior_limit():
    nodes = _panel((0.0, 0.0), (1.0, 0.0))
    us, uv = sg.panel_influence(nodes, np.array([[0.5, 0.0]]), self_panels=np.array([0]))
    np.testing.assert_allclose(us[0, 0], [0.0, 0.5], atol=1e-15)
    np.testing.assert_allclose(uv[0, 0], [-0.5, 0.0], atol=1e-15)


@settings(max_examples=25, deadline=None)
@given(st.integers(1, 60), st.integers(1, 40), st.integers(0, 2**31 - 1))
def test_numba_blob_matches_numpy(m, p, seed):
    rng = np.random.default_rng(seed)
    src = rng.normal(size=(m, 2))
    g = rng.normal(size=m)
    tgt = rng.normal(size=(p, 2))
    a = sg.blob_velocity(src, g, 0.05, tgt)
    b = sg.blob_velocity_np(src, g, 0.05, tgt)
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * np.abs(b).max())


@settings(max_examples=25, deadline=None)
@given(st.integers(3, 50), st.integers(1, 30), st.integers(0, 2**31 - 1))
def test_numba_panels_match_numpy(n, p, seed):
    rng = np.random.default_rng(seed)
    ang = -np.linspace(0, 2 * np.pi, n + 1)
    nodes = np.column_stack([np.cos(ang), 0.3 * np.sin(ang)])
    sigma = rng.normal(size=n)
    gamma = rng.normal(size=n)
    pts = rng.normal(size=(p, 2)) * 3 + np.array([3.0, 0.0])
    a = sg.panels_velocity(nodes, sigma, gamma, pts)
    b = sg.panels_velocity_np(nodes, sigma, gamma, pts)
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * np.abs(b).max())


@settings(max_examples=15, deadline=None)
@given(st.integers(1, 40), st.integers(0, 2**31 - 1))
def test_numba_vortex_panel_matches_numpy(p, seed):
    rng = np.random.default_rng(seed)
    a, b = rng.normal(size=2), rng.normal(size=2)
    pts = rng.normal(size=(p, 2)) * 2
    g = float(rng.normal())
    ref = sg.vortex_panel_velocity_np(a, b, g, pts)
    np.testing.assert_allclose(sg.vortex_panel_velocity(a, b, g, pts), ref, rtol=1e-12,
                               atol=1e-12 * np.abs(ref).max())


@pytest.mark.parametrize("n", [8, 40, 120])
def test_compiled_self_matrices_match_numpy(n):
    from biofoil.body.geometry import Panels, naca4
    from biofoil.flow.bodymatrix import self_influence

    pan = Panels.from_nodes(naca4("0012", n, 0.612))
    An, At, Bn, Bt, S, TH = sg.self_matrices(pan.nodes, pan.mid, pan.normal, pan.tangent)
    ref = self_influence(pan)
    for got, want in zip((An, At, Bn, Bt), ref, strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(S, sg.source_potential(pan.nodes, pan.mid), rtol=1e-12,
                               atol=1e-14)
    x, y, ln, _ = sg.local_coords(pan.nodes, pan.mid)
    th = np.arctan2(y * ln, x * (x - ln) + y * y) / (2 * np.pi)
    np.fill_diagonal(th, 0.0)
    np.testing.assert_allclose(TH, th, rtol=1e-12, atol=1e-15)
    X = dense_solve(An, np.eye(n))
    np.testing.assert_allclose(X @ An, np.eye(n), atol=1e-12)


def test_dense_solve_pivots_and_rejects_singular():
    A = np.array([[0.0, 1.0], [2.0, 0.0]])
    np.testing.assert_allclose(dense_solve(A, np.eye(2)), np.linalg.inv(A), atol=1e-15)
    with pytest.raises(ZeroDivisionError):
        dense_solve(np.zeros((2, 2)), np.eye(2))


@pytest.mark.parametrize("ratio", [1.5, 2.0, 4.0])
def test_body_multipole_within_its_error_bound(ratio):
    """Far-field velocity of the panels against direct summation on circles r = ratio R, and
    the truncation bound sum |q| l / 2pi (R / r)^p / (r - R) (singularities.py)."""
    from biofoil.body.geometry import naca4

    nodes = naca4("0012", 40, 0.612)
    rng = np.random.default_rng(1)
    sigma, gamma = rng.normal(size=40), np.full(40, 0.7)
    zc = nodes[:-1].mean(axis=0)
    R = np.hypot(*(nodes[:-1] - zc).T).max()
    ang = np.linspace(0.0, 2 * np.pi, 97)
    pts = zc + ratio * R * 1.0001 * np.column_stack([np.cos(ang), np.sin(ang)])
    got = farfield.panels_velocity_far(nodes, sigma, gamma, pts)
    ref = sg.panels_velocity_np(nodes, sigma, gamma, pts)
    err = np.hypot(*(got - ref).T)
    length = np.hypot(*np.diff(nodes, axis=0).T)
    mono = np.sum(np.abs(sigma - 1j * gamma) * length) / (2 * np.pi)
    r = ratio * R * 1.0001
    # farther points take fewer terms for the same (R / r)^p as at FAR_RADIUS R
    bound = (mono * (1 / farfield.FAR_RADIUS) ** farfield.FAR_ORDER / (r - R)
             + 1e-14 * np.abs(ref).max())
    assert err.max() <= bound
    assert err.max() <= 1e-8 * np.abs(ref).max()
    # nearer points: per-panel expansions beyond PANEL_FAR lengths, exact integrals inside
    near = np.column_stack([rng.uniform(-0.2, 1.0, 4000), rng.uniform(-0.4, 0.4, 4000)])
    got = farfield.panels_velocity_far(nodes, sigma, gamma, near)
    ref = sg.panels_velocity_np(nodes, sigma, gamma, near)
    assert np.abs(got - ref).max() <= 1e-9 * np.abs(ref).max()


def test_compiled_body_matrices_match_reference():
    from biofoil.body.geometry import Panels, naca4
    from biofoil.flow.panel import body_matrices

    pan = Panels.from_nodes(naca4("0012", 40, 0.612))
    a = body_matrices(pan)
    b = body_matrices(pan, backend="numpy")
    for name in ("An", "At", "Bn", "Bt", "S", "phi_src", "phi_rigid", "Ainv", "Ainv_Bn", "Ginv"):
        x, y = getattr(a, name), getattr(b, name)
        np.testing.assert_allclose(x, y, rtol=1e-11, atol=1e-13 * np.abs(y).max(), err_msg=name)
    assert a.phi_bound == pytest.approx(b.phi_bound, rel=1e-12, abs=1e-15)
