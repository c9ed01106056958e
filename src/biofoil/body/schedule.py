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

RAMPS = ("linear", "smooth")
SMOOTH_PEAK = 15.0 / 8.0  # peak rate of the rest-to-rest quintic / mean rate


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

    def peak_rate(self) -> float:
        """max |rate| over the schedule [rad/s] (smooth: sampled at 201 points a segment)."""
        if len(self.times) < 2:
            return 0.0
        if self.ramp == "linear":
            return float(np.max(np.abs(np.diff(self.angles) / np.diff(self.times))))
        s = np.linspace(0.0, 1.0, 201)
        return max(float(np.max(np.abs(np.polynomial.polynomial.polyval(
            s, np.polynomial.polynomial.polyder(c))))) / (b - a)
            for c, a, b in zip(self._segs, self.times, self.times[1:], strict=False))

    def check_limits(self, max_angle: float, max_rate: float) -> str:
        """Empty string if within limits, else what breaks them."""
        a = np.asarray(self.angles)
        if np.any(np.abs(a) > max_angle + 1e-12):
            i = int(np.argmax(np.abs(a)))
            return (f"angle {np.degrees(a[i]):.6g} deg at t = {self.times[i]:g} s exceeds "
                    f"+-{np.degrees(max_angle):.6g} deg")
        if len(a) > 1:
            k = SMOOTH_PEAK if self.ramp == "smooth" else 1.0
            r = k * np.diff(a) / np.diff(self.times)
            if self.ramp == "smooth" and (self.start_rate or self.start_accel):
                r[0] = self.peak_rate()
            if np.any(np.abs(r) > max_rate * (1 + 1e-12)):
                i = int(np.argmax(np.abs(r)))
                peak = " peak" if self.ramp == "smooth" else ""
                return (f"{self.ramp} ramp:{peak} rate {np.degrees(abs(r[i])):.6g} deg/s between "
                        f"t = {self.times[i]:g} and {self.times[i + 1]:g} s exceeds "
                        f"{np.degrees(max_rate):.6g} deg/s")
        return ""


def smooth_command(t0: float, now: float, rate: float, accel: float, cmd: float,
                   min_duration: float, max_rate: float) -> Schedule:
    """A smooth ramp from the present (angle ``now``, ``rate``, ``accel``) at ``t0`` to ``cmd``
    at rest: C2 at t0 whatever the ramp being left, over the shortest duration >= min_duration
    whose peak rate stays within ``max_rate`` [rad/s] (1 % steps, then bisection to 0.1 %)."""
    def peak(h):
        return Schedule((t0, t0 + h), (now, cmd), "smooth", rate, accel).peak_rate()

    h = max(min_duration, SMOOTH_PEAK * abs(cmd - now) / max_rate, 1e-9)
    if peak(h) > max_rate and abs(rate) < max_rate:
        lo = h
        while peak(h) > max_rate:
            lo, h = h, h * 1.25
        for _ in range(12):
            mid = 0.5 * (lo + h)
            lo, h = (mid, h) if peak(mid) > max_rate else (lo, mid)
    return Schedule((t0, t0 + h), (now, cmd), "smooth", rate, accel)
