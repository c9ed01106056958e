"""The trailing-edge command theta_TE(t): knots joined by linear ramps (the paper's Fig. 7) or by
smooth C2 ramps (issue [fidelity] 5).

A linear ramp changes the deflection rate in a step at each knot: the tail's acceleration is a
delta there, and so are the Eq. 5 pressures (the dphi/dt term) and the force on the vehicle
(6.8 kN at dt, 13.3 kN at dt/2 on the paper's example schedule, against a median 4.8 N). A
smooth ramp is the quintic Hermite segment (Hermite interpolation with value, first and second
derivative at both ends; e.g. Farin, *Curves and Surfaces for CAGD*, 5th ed., 2002, ch. 7)
that leaves the first knot with the given rate and acceleration (zero at every knot of a case
file's schedule) and arrives at the next at rest: angle, rate and acceleration continuous, so
the pressures are finite and converge in dt. Between knots at rest it is the smoothstep
10 s^3 - 15 s^4 + 6 s^5, whose peak rate is 15/8 of the linear ramp's; a smooth command
(:func:`smooth_command`) takes the shortest duration that keeps the peak within the rate limit.

Core module: numpy only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..defaults import SMOOTH_PEAK  # noqa: F401 (the quintic's peak / mean rate)

RAMPS = ("linear", "smooth")


def _hermite5(a0, r0, c0, a1, h):
    """Coefficients (c_0..c_5, ascending) in s = (t - t_0) / h of the quintic from angle a0,
    rate r0, acceleration c0 at s = 0 to angle a1 at rest (rate 0, acceleration 0) at s = 1."""
    v, d = r0 * h, c0 * h * h
    return np.array([a0, v, 0.5 * d,
                     10.0 * (a1 - a0) - 6.0 * v - 1.5 * d,
                     -15.0 * (a1 - a0) + 8.0 * v + 1.5 * d,
                     6.0 * (a1 - a0) - 3.0 * v - 0.5 * d])


@dataclass(frozen=True)
class Schedule:
    """Trailing-edge command: knots (times [s], angles [rad]) with ``ramp`` ("linear": the
    paper's; "smooth": C2 quintic segments, at rest at every knot but the first, which starts
    with ``start_rate`` [rad/s] and ``start_accel`` [rad/s^2]) between them, the first angle
    held before the first knot and the last after the last (Fig. 7)."""

    times: tuple[float, ...] = (0.0,)
    angles: tuple[float, ...] = (0.0,)
    ramp: str = "linear"
    start_rate: float = 0.0
    start_accel: float = 0.0

    def __post_init__(self):
        if len(self.times) != len(self.angles) or not self.times:
            raise ValueError("schedule: times and angles must have the same non-zero length")
        if np.any(np.diff(self.times) <= 0):
            raise ValueError("schedule: times must be strictly increasing")
        if self.ramp not in RAMPS:
            raise ValueError(f"schedule: ramp must be one of {RAMPS}, got {self.ramp!r}")
        if self.ramp == "smooth":
            tk, a = self.times, self.angles
            segs = [_hermite5(a[i], self.start_rate if i == 0 else 0.0,
                              self.start_accel if i == 0 else 0.0, a[i + 1], tk[i + 1] - tk[i])
                    for i in range(len(tk) - 1)]
            object.__setattr__(self, "_segs", segs)

    def _segment(self, t: float) -> int:
        """Index i of the ramp [t_i, t_{i+1}) holding t; -1 before, len - 1 after."""
        return int(np.searchsorted(np.asarray(self.times), t, side="right")) - 1

    def angle(self, t: float) -> float:
        if self.ramp == "linear":
            return float(np.interp(t, self.times, self.angles))
        i = self._segment(t)
        if i < 0:
            return float(self.angles[0])
        if i >= len(self.times) - 1:
            return float(self.angles[-1])
        s = (t - self.times[i]) / (self.times[i + 1] - self.times[i])
        return float(np.polynomial.polynomial.polyval(s, self._segs[i]))

    def _derivative(self, t: float, order: int) -> float:
        i = self._segment(t)
        if i < 0 or i >= len(self.times) - 1:
            return 0.0
        h = self.times[i + 1] - self.times[i]
        if self.ramp == "linear":
            return float((self.angles[i + 1] - self.angles[i]) / h) if order == 1 else 0.0
        c = np.polynomial.polynomial.polyder(self._segs[i], order)
        return float(np.polynomial.polynomial.polyval((t - self.times[i]) / h, c) / h**order)

    def rate(self, t: float) -> float:
        """Deflection rate [rad/s] at t (linear: on the ramp containing t, right-continuous)."""
        return self._derivative(t, 1)

    def accel(self, t: float) -> float:
        """Deflection acceleration [rad/s^2] at t (linear: 0 between knots, a delta at them)."""
        return self._derivative(t, 2)

    def _segment_extremes(self, i: int) -> tuple[float, float]:
        """(max |rate| [rad/s], max |angle| [rad]) over ramp i, exactly: the polynomials'
        values at the ends and at the real roots of their derivatives inside."""
        if self.ramp == "linear":
            h = self.times[i + 1] - self.times[i]
            return (abs(self.angles[i + 1] - self.angles[i]) / h,
                    max(abs(self.angles[i]), abs(self.angles[i + 1])))
        P = np.polynomial.polynomial
        c = self._segs[i]
        h = self.times[i + 1] - self.times[i]
        out = []
        for poly in (P.polyder(c), c):
            crit = [0.0, 1.0] + [r.real for r in np.roots(P.polyder(poly)[::-1])
                                 if abs(r.imag) < 1e-12 and 0.0 < r.real < 1.0]
            out.append(max(abs(P.polyval(x, poly)) for x in crit))
        return out[0] / h, out[1]

    def peak_rate(self) -> float:
        """max |rate| over the schedule [rad/s]."""
        if len(self.times) < 2:
            return 0.0
        return max(self._segment_extremes(i)[0] for i in range(len(self.times) - 1))

    def peak_angle(self) -> float:
        """max |angle| over the schedule [rad] (a smooth ramp that starts moving can pass
        its end angle)."""
        if len(self.times) < 2:
            return float(abs(self.angles[0]))
        return max(self._segment_extremes(i)[1] for i in range(len(self.times) - 1))

    def check_limits(self, max_angle: float, max_rate: float) -> str:
        """Empty string if within limits, else what breaks them."""
        a = np.asarray(self.angles)
        if np.any(np.abs(a) > max_angle + 1e-12):
            i = int(np.argmax(np.abs(a)))
            return (f"angle {np.degrees(a[i]):.6g} deg at t = {self.times[i]:g} s exceeds "
                    f"+-{np.degrees(max_angle):.6g} deg")
        if len(a) > 1:
            r = np.array([self._segment_extremes(i)[0] for i in range(len(a) - 1)])
            if np.any(np.abs(r) > max_rate * (1 + 1e-12)):
                i = int(np.argmax(np.abs(r)))
                peak = " peak" if self.ramp == "smooth" else ""
                return (f"{self.ramp} ramp:{peak} rate {np.degrees(abs(r[i])):.6g} deg/s between "
                        f"t = {self.times[i]:g} and {self.times[i + 1]:g} s exceeds "
                        f"{np.degrees(max_rate):.6g} deg/s")
        return ""


def smooth_command(t0: float, now: float, rate: float, accel: float, cmd: float,
                   min_duration: float, max_rate: float,
                   max_angle: float = np.inf) -> Schedule:
    """A smooth ramp from the present (angle ``now``, ``rate``, ``accel``) at ``t0`` to ``cmd``
    at rest: C2 at t0 whatever the ramp being left. Its duration is the shortest of at least
    ``min_duration`` [s] whose peak rate stays within ``max_rate`` [rad/s] and whose angle
    within ``max_angle`` [rad] (a geometric search over 1/20 to 20 x min_duration, refined by
    bisection to 1e-4 relative); a shorter one only where the tail must stop sooner to keep
    the angle limit (a ramp left at speed toward it). Where no duration meets both (a ramp
    left while accelerating at the rate limit: the acceleration term grows with the
    duration), a linear ramp at the rate limit from the present angle is returned instead
    (C0 there, but within the limits; at the navigation defaults, whose ramps end before the
    next command, this never happens: tests/unit/test_schedule.py)."""
    def excess(h):
        s = Schedule((t0, t0 + h), (now, cmd), "smooth", rate, accel)
        over = ((s.peak_angle() - max_angle) / max(max_angle, 1e-300)
                if np.isfinite(max_angle) else 0.0)
        return max(s.peak_rate() / max_rate - 1.0, over, 0.0)

    def refine(lo, hi):
        """The boundary between an infeasible ``lo`` and a feasible ``hi``."""
        while abs(hi - lo) > 1e-4 * hi:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if excess(mid) > 1e-9 else (lo, mid)
        return hi

    h0 = max(min_duration, 1e-6)
    if excess(h0) <= 1e-9:  # the usual case: a ramp from rest within the limits
        return Schedule((t0, t0 + h0), (now, cmd), "smooth", rate, accel)
    up = h0 * np.geomspace(1.0, 20.0, 41)
    ok = [i for i in range(1, len(up)) if excess(up[i]) <= 1e-9]
    if ok:
        h = refine(float(up[ok[0] - 1]), float(up[ok[0]]))
    else:
        down = h0 * np.geomspace(1.0, 0.05, 41)
        ok = [i for i in range(1, len(down)) if excess(down[i]) <= 1e-9]
        if not ok:
            return Schedule((t0, t0 + max(h0, abs(cmd - now) / max_rate)), (now, cmd))
        h = refine(float(down[ok[0] - 1]), float(down[ok[0]]))  # the longest below the floor
    return Schedule((t0, t0 + h), (now, cmd), "smooth", rate, accel)
