"""body.schedule: linear (the paper's) and smooth C2 trailing-edge ramps (issue [fidelity] 5)."""

import numpy as np
import pytest

from biofoil.body.schedule import SMOOTH_PEAK, Schedule, smooth_command

D = np.radians
EX = (0.25, 0.5, 0.75, 1.0), tuple(D([0.0, 10.0, 20.0, -10.0]))


def _fine(s, t0=0.0, t1=1.2, n=120001):
    t = np.linspace(t0, t1, n)
    return t, np.array([s.angle(x) for x in t]), np.array([s.rate(x) for x in t]), \
        np.array([s.accel(x) for x in t])


def test_linear_is_the_paper_interpolation():
    s = Schedule(*EX)
    assert s.angle(0.375) == pytest.approx(D(5.0))
    assert s.rate(0.3) == pytest.approx(D(40.0)) and s.rate(0.8) == pytest.approx(D(-120.0))
    assert s.rate(0.1) == 0.0 and s.rate(1.1) == 0.0 and s.accel(0.3) == 0.0


def test_smooth_ramps_are_c2_and_meet_every_knot_at_rest():
    """Angle, rate and acceleration continuous (their largest jump between samples 1e-5 s
    apart shrinks with the spacing), the knots' angles kept, rest at every knot; the rate is
    the derivative of the angle and the acceleration that of the rate."""
    s = Schedule(*EX, ramp="smooth")
    for tk, ak in zip(*EX, strict=True):
        assert s.angle(tk) == pytest.approx(ak, abs=1e-15)
        assert abs(s.rate(tk)) < 1e-12 and abs(s.accel(tk)) < 1e-9
    t, a, r, c = _fine(s)
    h = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(a, h)[1:-1], r[1:-1], atol=1e-4)
    np.testing.assert_allclose(np.gradient(r, h)[1:-1], c[1:-1], atol=0.05)
    jumps = [np.abs(np.diff(x)).max() for x in (a, r, c)]
    t2, a2, r2, c2 = _fine(s, n=240001)
    jumps2 = [np.abs(np.diff(x)).max() for x in (a2, r2, c2)]
    assert all(j2 < 0.6 * j for j, j2 in zip(jumps, jumps2, strict=True))
    # linear: the rate jumps at the knots whatever the sampling
    _, _, rl, _ = _fine(Schedule(*EX))
    assert np.abs(np.diff(rl)).max() > D(100.0)


def test_smooth_peak_rate_is_15_8_of_the_linear_and_checked():
    s = Schedule((0.0, 0.1), (0.0, D(10.0)), ramp="smooth")
    assert s.peak_rate() == pytest.approx(SMOOTH_PEAK * D(100.0), rel=1e-4)
    assert s.check_limits(D(30), D(240)) == ""
    msg = Schedule((0.0, 0.1), (0.0, D(20.0)), ramp="smooth").check_limits(D(30), D(240))
    assert "peak rate 375 deg/s" in msg


def test_smooth_command_leaves_a_ramp_c2_and_keeps_the_rate_limit():
    """A new command in the middle of a ramp: angle, rate and acceleration continuous at the
    switch, the target reached at rest, the peak within the limit and as short as allowed."""
    first = smooth_command(0.0, 0.0, 0.0, 0.0, D(20.0), 0.25, D(240.0))
    t0 = 0.12
    a0, r0, c0 = first.angle(t0), first.rate(t0), first.accel(t0)
    assert r0 > D(50.0)
    nxt = smooth_command(t0, a0, r0, c0, D(-25.0), 0.25, D(240.0))
    assert nxt.angle(t0) == pytest.approx(a0, abs=1e-14)
    assert nxt.rate(t0) == pytest.approx(r0, rel=1e-12)
    assert nxt.accel(t0) == pytest.approx(c0, rel=1e-9)
    assert nxt.angle(nxt.times[1]) == pytest.approx(D(-25.0), abs=1e-14)
    assert nxt.peak_rate() <= D(240.0) * (1 + 1e-9)
    shorter = Schedule((t0, t0 + 0.99 * (nxt.times[1] - t0)), (a0, D(-25.0)), "smooth", r0, c0)
    assert shorter.peak_rate() > D(240.0) or nxt.times[1] - t0 == pytest.approx(0.25)
    # from rest, no longer than the 0.25 s floor when that is within the limit
    assert smooth_command(0.0, 0.0, 0.0, 0.0, D(5.0), 0.25, D(240.0)).times[1] == 0.25


def test_bad_ramp_name_is_refused():
    with pytest.raises(ValueError, match="ramp"):
        Schedule((0.0, 1.0), (0.0, 0.1), ramp="cubic")


def test_smooth_command_left_while_accelerating_at_the_limit_stays_bounded():
    """A ramp left at 99.9 % of the rate limit and still accelerating (review: the search
    used to grow the duration without bound, 3.95e153 s, the tail passing 68 deg): the
    duration stays within 20 x the floor and the ramp within both limits, C2 at the start."""
    s = smooth_command(0.0, D(4.936), D(239.79), D(110.0), D(-30.0), 0.25, D(240.0), D(30.0))
    assert s.times[1] - s.times[0] <= 20 * 0.25
    assert s.peak_rate() <= D(240.0) * (1 + 1e-9) and s.peak_angle() <= D(30.0) * (1 + 1e-6)
    assert s.ramp == "smooth" and s.accel(0.0) == pytest.approx(D(110.0))


def test_smooth_command_keeps_the_angle_limit_when_moving_toward_it():
    """Moving at 200 deg/s toward +30 deg from 25 deg: a quintic of the 0.05 s floor would
    pass 30 deg; the chosen ramp keeps within +-30 deg and the rate limit, C2 at the start."""
    s = smooth_command(0.0, D(25.0), D(200.0), 0.0, D(30.0), 0.05, D(240.0), D(30.0))
    assert s.peak_angle() <= D(30.0) * (1 + 1e-6)
    assert s.peak_rate() <= D(240.0) * (1 + 1e-9)
    assert s.ramp == "smooth" and s.rate(0.0) == pytest.approx(D(200.0))


@pytest.mark.parametrize("interval, smooth_min", [(0.25, 1.0), (0.1, 0.9)])
def test_random_command_sequences_stay_within_the_limits(interval, smooth_min):
    """500 random commands every ``interval`` (ramp floor 0.25 s; at 0.1 s each ramp is left
    mid-way): angle within 30 deg and rate within 240 deg/s always; C2 (smooth) at every
    command at the navigation default (0.25 s), and at >= 90 % of them at 0.1 s (measured
    95 %: the rest are linear ramps, a ramp left accelerating near a limit)."""
    rng = np.random.default_rng(3)
    t, sch = 0.0, Schedule((0.0,), (0.0,))
    n_smooth = 0
    for _ in range(500):
        cmd = D(30.0) * rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 1.0)
        sch = smooth_command(t, sch.angle(t), sch.rate(t), sch.accel(t), cmd, 0.25, D(240.0),
                             D(30.0))
        assert sch.peak_angle() <= D(30.0) * (1 + 1e-6)
        assert sch.peak_rate() <= D(240.0) * (1 + 1e-9)
        n_smooth += sch.ramp == "smooth"
        t += interval
    assert n_smooth >= smooth_min * 500
