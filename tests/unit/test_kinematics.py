"""body.kinematics: each prescribed motion's velocity is the time derivative of its pose
(central finite differences, step 1e-5 s: truncation ~1e-10, tolerance 1e-7 absolute), and
the closed forms the module documents (the paper's Eqs. 6 and 8)."""

import numpy as np
import pytest

from biofoil.body.kinematics import (
    Impulsive,
    Pitch,
    Plunge,
    Pose,
    Surge,
    omega_from_reduced_frequency,
)

H = 1e-5
TIMES = (0.0, 0.137, 0.5, 1.91)
MOTIONS = [
    Surge(2.0, 0.2, 3.0),
    Surge(1.5),
    Plunge(1.0, 0.1, omega_from_reduced_frequency(1.5, 1.0, 1.0)),
    Pitch(1.2, np.radians(4.0), np.radians(6.0), 5.0),
    Impulsive(0.8, np.radians(5.0)),
]


def _rate(motion, t):
    a, b = motion.pose(t + H), motion.pose(t - H)
    return np.array([(a.x - b.x), (a.y - b.y), (a.theta - b.theta)]) / (2 * H)


@pytest.mark.parametrize("motion", MOTIONS, ids=lambda m: type(m).__name__)
@pytest.mark.parametrize("t", TIMES)
def test_velocity_is_the_derivative_of_position(motion, t):
    p = motion.pose(t)
    assert isinstance(p, Pose)
    np.testing.assert_allclose([p.u, p.v, p.omega], _rate(motion, t), rtol=0, atol=1e-7)


@pytest.mark.parametrize("t", TIMES)
def test_surge_acceleration_is_the_derivative_of_speed(t):
    m = Surge(2.0, 0.2, 3.0)
    dU = (-m.pose(t + H).u + m.pose(t - H).u) / (2 * H)  # speed is -u (motion toward -x)
    assert m.acceleration(t) == pytest.approx(dU, abs=1e-6)


def test_plunge_is_eq_8():
    """h/c = 0.1 cos(2 k tau), tau = t U / c: at tau = pi / (4 k) the body is at y = 0, moving
    down at the peak speed h0 omega (exact to 1e-15)."""
    k, U, c, h0 = 1.5, 1.0, 1.0, 0.1
    w = omega_from_reduced_frequency(k, U, c)
    assert w == pytest.approx(2 * k * U / c, rel=1e-15)
    p = Plunge(U, h0, w).pose(np.pi / (4 * k) * c / U)
    assert p.y == pytest.approx(0.0, abs=1e-15)
    assert p.v == pytest.approx(-h0 * w, rel=1e-14)
    assert p.x == pytest.approx(-np.pi / (4 * k), rel=1e-14) and p.u == -U


def test_surge_speed_is_eq_6_and_mean_displacement_is_u0_t():
    """U(t) = U0 (1 + A sin(2 pi f t)); over whole periods x = -U0 t (to 1e-12)."""
    m = Surge(30.0, 0.2, 10.0)
    for t in (0.013, 0.07):
        assert -m.pose(t).u == pytest.approx(30.0 * (1 + 0.2 * np.sin(20 * np.pi * t)),
                                             rel=1e-14)
    assert m.pose(0.3).x == pytest.approx(-30.0 * 0.3, rel=1e-12)


def test_pitch_and_impulsive_incidence_is_minus_theta():
    """Nose-up incidence alpha = -theta for motion toward -x (docs/conventions.md)."""
    pm = Pitch(1.0, 0.1, 0.05, 2.0)
    t = 0.3
    assert -pm.pose(t).theta == pytest.approx(0.1 + 0.05 * np.sin(2.0 * t), rel=1e-15)
    assert Impulsive(1.0, 0.2).pose(3.0).theta == -0.2
