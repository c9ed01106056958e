import numpy as np
import pytest

from biofoil.body.geometry import (
    GeometryError,
    Panels,
    cylinder,
    dat_contour,
    make_contour,
    naca4,
    naca4_thickness,
    read_selig,
)


def _signed_area(nodes):
    x, y = nodes[:, 0], nodes[:, 1]
    return 0.5 * np.sum(x[:-1] * y[1:] - x[1:] * y[:-1])


@pytest.mark.parametrize("n", [8, 40, 120])
def test_naca_is_closed_clockwise_from_te(n):
    p = naca4("0012", n, chord=0.612)
    assert p.shape == (n + 1, 2)
    np.testing.assert_array_equal(p[0], p[-1])
    assert p[0, 0] == pytest.approx(0.612)
    assert _signed_area(p) < 0  # clockwise
    pan = Panels.from_nodes(p)
    assert pan.nodes[pan.i_le, 0] == pytest.approx(0.0, abs=1e-15)
    assert pan.mid[0, 1] < 0 < pan.mid[-1, 1]  # panel 0 lower, panel N-1 upper
    # outward normal: points away from the centroid
    c = p[:-1].mean(axis=0)
    assert np.all(np.einsum("ik,ik->i", pan.mid - c, pan.normal) > 0)


def test_naca_max_thickness():
    x = np.linspace(0, 1, 2001)
    assert 2 * naca4_thickness(x, 0.12).max() == pytest.approx(0.12, rel=2e-3)


@pytest.mark.parametrize("n", [7, 6, 9])
def test_bad_panel_count(n):
    with pytest.raises(GeometryError):
        naca4("0012", n)


def test_cylinder_area():
    pan = Panels.from_nodes(cylinder(400, 2.0))
    assert pan.area() == pytest.approx(np.pi, rel=1e-3)


def _write(tmp_path, text, name="a.dat"):
    f = tmp_path / name
    f.write_text(text)
    return f


def test_selig_roundtrip(tmp_path):
    p = naca4("0012", 40)[::-1]  # Selig order
    f = _write(tmp_path, "NACA 0012\n" + "\n".join(f"{x:.8f} {y:.8f}" for x, y in p))
    c = dat_contour(f, 2.0)
    assert _signed_area(c) < 0
    assert np.ptp(c[:, 0]) == pytest.approx(2.0, rel=1e-6)
    r = make_contour(str(f), 60, 1.0)
    assert r.shape == (61, 2)


@pytest.mark.parametrize("text,msg", [
    ("title\n1 0\n0.5 abc\n", "non-numeric"),
    ("title\n1 0\n0.5 0.1\n0 0\n0.5 -0.1\n1 0\n", "at least 8"),
    ("title\n" + "\n".join(["1 0", "0.8 0.05", "0.8 0.05", "0.5 0.08", "0.2 0.06", "0 0",
                             "0.2 -0.06", "0.5 -0.08", "0.8 -0.05", "1 0"]), "duplicated"),
    ("title\n" + "\n".join(f"{x} 0" for x in np.linspace(1, 0, 10)), "zero-area"),
    ("title\n" + "\n".join(["0 0", "1 1", "1 0", "0 1", "0.2 0.5", "0.1 0.6", "0.05 0.4",
                             "0.01 0.2"]), "self-intersecting"),
])
def test_bad_dat_files(tmp_path, text, msg):
    f = _write(tmp_path, text)
    with pytest.raises(GeometryError, match=msg):
        dat_contour(f)


def test_missing_dat(tmp_path):
    with pytest.raises(GeometryError, match="cannot read"):
        read_selig(tmp_path / "nope.dat")


def test_vortex_inside_body_is_moved_out():
    from biofoil.flow.wake import Wake, keep_out_of_body

    pan = Panels.from_nodes(naca4("0012", 40))
    pos = np.array([[0.3, 0.0], [0.3, 0.2], [0.5, 0.01], [-0.1, 0.0]])
    w, moved = keep_out_of_body(Wake(pos, np.array([1.0, -2.0, 3.0, 4.0]), np.zeros(4)), pan, 0.01)
    assert moved == 2
    np.testing.assert_array_equal(w.pos[[1, 3]], pos[[1, 3]])  # outside: untouched
    np.testing.assert_array_equal(w.gamma, [1.0, -2.0, 3.0, 4.0])  # circulation kept
    w2, again = keep_out_of_body(w, pan, 0.01)
    assert again == 0  # now all outside


def test_compiled_amalgamation_matches_numpy():
    from biofoil.flow.wake import Wake, amalgamate, amalgamate_np

    rng = np.random.default_rng(3)
    m = 400
    pos = np.column_stack([np.linspace(0.1, 12.0, m), 0.3 * rng.normal(size=m)])
    g = np.abs(rng.normal(size=m)) * np.sign(np.sin(np.arange(m) / 7.0) + 0.1)
    beta = rng.normal(size=m)
    beta[-3:] = np.nan
    w = Wake(pos, g, beta)
    for parity in (0, 1):
        a, na = amalgamate(w, np.zeros(2), 3.0, 0.1, parity)
        b, nb = amalgamate_np(w, np.zeros(2), 3.0, 0.1, parity)
        assert na == nb > 0
        np.testing.assert_allclose(a.pos, b.pos, rtol=1e-14, atol=1e-15)
        np.testing.assert_array_equal(a.gamma, b.gamma)
        np.testing.assert_allclose(a.beta, b.beta, rtol=1e-14, atol=1e-15)
        assert a.gamma.sum() == pytest.approx(g.sum(), rel=1e-13)
