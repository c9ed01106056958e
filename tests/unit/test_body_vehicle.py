"""body.vehicle: the undeformed skin is NACA 0012, the vertebra chain keeps the centreline
length equal to the chord at any deflection, the fifth-order ramp's end conditions, the
schedules' rate is the derivative of their angle, and the compiled skin against its NumPy
reference (1e-12)."""

import math

import numpy as np
import pytest

from biofoil.body.geometry import Panels, naca4, naca4_thickness
from biofoil.body.vehicle import Schedule, VertebraBody, paper_schedule, ramp5


@pytest.mark.parametrize("n, chord", [(40, 0.612), (80, 1.0)])
def test_undeformed_skin_is_naca0012(n, chord):
    """theta_TE = 0: the contour equals geometry.naca4("0012") node for node (1e-14 c); the
    thickness at x/c = 0.3 is the NACA value 0.12 c (to the 1e-3 c of the cosine stations)."""
    vb = VertebraBody(chord=chord, n_panels=n)
    c = vb.contour(0.0)
    np.testing.assert_allclose(c, naca4("0012", n, chord), rtol=0, atol=1e-14 * chord)
    up = c[n // 2:]
    y = np.interp(0.3 * chord, up[:, 0], up[:, 1])
    assert 2 * y == pytest.approx(chord * 2 * naca4_thickness(np.array([0.3]), 0.12)[0],
                                  abs=1e-3 * chord)
    assert 2 * y == pytest.approx(0.12 * chord, abs=1e-3 * chord)


@pytest.mark.parametrize("deg", [-30.0, -7.5, 0.0, 12.0, 30.0])
def test_centreline_length_is_the_chord(deg):
    """Rigid vertebrae of length c / n: the skeleton's length is c (1e-12 relative) and it
    starts at the LE (0, 0); the tail turns toward +y for theta_TE > 0."""
    vb = VertebraBody()
    sk = vb.skeleton(np.radians(deg))
    assert sk[0].tolist() == [0.0, 0.0]
    seg = np.hypot(*np.diff(sk, axis=0).T)
    np.testing.assert_allclose(seg, vb.chord / vb.n_vertebrae, rtol=1e-12)
    assert seg.sum() == pytest.approx(vb.chord, rel=1e-12)
    assert np.sign(sk[-1, 1]) == np.sign(deg)
    # the skin closes at the end of the spline through the joints, near the last joint
    te = vb.contour(np.radians(deg))[0]
    assert np.hypot(*(te - sk[-1])) < 1e-3 * vb.chord


def test_ramp5_end_conditions():
    """0 and 1 at the ends, 1/2 in the middle, odd symmetry about (1/2, 1/2) (1e-15), zero
    slope and curvature at both ends (central differences, 1e-6), clipped outside [0, 1]."""
    x = np.linspace(0, 1, 11)
    np.testing.assert_allclose(ramp5(1 - x), 1 - ramp5(x), atol=1e-15)
    assert ramp5(np.array(0.0)) == 0.0 and ramp5(np.array(1.0)) == 1.0
    assert ramp5(np.array(0.5)) == pytest.approx(0.5, abs=1e-15)
    h = 1e-4
    for e in (h, 1 - h):
        f = ramp5(np.array([e - h, e, e + h]))
        assert abs((f[2] - f[0]) / (2 * h)) < 1e-6
        assert abs((f[2] - 2 * f[1] + f[0]) / h**2) < 1e-2  # 60 h near the ends
    np.testing.assert_array_equal(ramp5(np.array([-1.0, 2.0])), [0.0, 1.0])
    # slope at the middle: 30 x^2 (1 - x)^2 = 15 / 8
    f = ramp5(np.array([0.5 - h, 0.5 + h]))
    assert (f[1] - f[0]) / (2 * h) == pytest.approx(15 / 8, rel=1e-7)


def test_deflected_skin_keeps_panel_count_and_area():
    """A deflected skin has the same node count, is still closed and clockwise, and keeps the
    section's area to 1 % (thickness laid normal to a bent centreline)."""
    vb = VertebraBody()
    a0 = vb.area(0.0)
    for deg in (-30, 20):
        c = vb.contour(np.radians(deg))
        assert c.shape == (vb.n_panels + 1, 2)
        np.testing.assert_array_equal(c[0], c[-1])
        assert Panels.from_nodes(c).area() == pytest.approx(a0, rel=0.01)
        assert vb.area(np.radians(deg)) > 0


def test_compiled_skin_matches_numpy_reference():
    """The numba skin against the NumPy one at several deflections: 1e-12 relative to c."""
    angles = np.radians([-30.0, -4.0, 0.0, 17.0, 30.0])
    compiled = VertebraBody()
    ref = VertebraBody(backend="numpy")
    refs = [ref.contour(a) for a in angles]
    for a, r in zip(angles, refs, strict=True):
        np.testing.assert_allclose(compiled.contour(a), r, rtol=0, atol=1e-12 * compiled.chord)


def test_contour_rate_is_the_derivative_of_the_contour():
    """contour_rate(theta, rate) = d contour / d theta * rate: against a wider central
    difference (2nd order, 1e-6 of the largest node speed)."""
    vb = VertebraBody()
    th, rate, h = np.radians(10.0), 2.0, 1e-4
    ref = (vb.contour(th + h) - vb.contour(th - h)) / (2 * h) * rate
    got = vb.contour_rate(th, rate)
    np.testing.assert_allclose(got, ref, atol=1e-6 * np.abs(ref).max())
    assert not vb.contour_rate(th, 0.0).any()


def test_schedule_rate_is_the_derivative_of_angle():
    """On each ramp rate(t) = d angle / dt (central difference, 1e-9); 0 before the first
    and after the last knot; paper_schedule: 0 before t_cmd0 - Delta_T2, the commanded angles
    at the command times (1e-15)."""
    s = paper_schedule(10.0, -20.0, 30.0)
    h = 1e-6
    for t in (0.3, 0.6, 0.8, 0.95):
        assert s.rate(t) == pytest.approx((s.angle(t + h) - s.angle(t - h)) / (2 * h),
                                          rel=1e-9)
    assert s.rate(0.1) == 0.0 and s.rate(2.0) == 0.0 and s.angle(0.1) == 0.0
    for t, a in ((0.5, 10.0), (0.75, -20.0), (1.0, 30.0)):
        assert s.angle(t) == pytest.approx(math.radians(a), abs=1e-15)
    assert s.check_limits(math.radians(30), math.radians(240)) == ""
    assert "rate" in s.check_limits(math.radians(30), math.radians(100))
    with pytest.raises(ValueError):
        Schedule((0.0, 0.0), (0.0, 1.0))
