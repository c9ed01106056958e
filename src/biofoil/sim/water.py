"""Uniform currents (issue [flow] part 1): the water moves as a whole at C(t), inertial axes.

The flow is solved in the *water frame*, the frame that moves with the current and coincides
with the inertial frame at t = 0: there the fluid is at rest at infinity and the flow code
(sim.model.UnsteadyFlow, flow/*) runs unchanged (Galilean invariance, REFERENCES.md
section 7). A point at x_w in the water frame is at

    x = x_w + X_c(t),   X_c(t) = integral_0^t C(s) ds,   velocities u = u_w + C(t)

in the inertial frame (:meth:`Current.to_inertial`); a prescribed (inertial) motion is placed at
pose_w = pose - (X_c(t), C(t)) (:class:`WaterMotion`), a free swimmer's state is kept in the
water frame (its velocity is relative to the water).

A time-varying current makes the water frame accelerate at a = dC/dt: the fluid there feels
the fictitious body force -a per unit mass, a potential force whose pressure is the
undisturbed accelerating stream's, p = -rho a . (x - x_ref) (Euler's equation in a
translating frame; the Froude-Krylov pressure, Newman, *Marine Hydrodynamics*, 1977,
sec. 4.13 and 4.15), referred to the stream's pressure at the body's reference point x_ref.
Eq. 5's water-frame Cp gains

    Cp_FK = -2 a . (x - x_ref) / U_ref^2                                    (:func:`froude_krylov`)

whose integral over the closed polygon, -sum p n l, is exactly rho A a per unit span (the
divergence theorem; the midpoint rule is exact for a linear pressure on straight panels; A the
polygon's area), and a moment about x_ref. A free body in the water frame feels beside it the
fictitious -m a, so the coupling sees (rho A span - m) a net: nothing for a neutrally buoyant
body, which then keeps pace with the water.

``current_of(case)`` is None without a current: such cases run exactly the code they ran
before (the no-current fast path; tests/regression bit for bit).

Orchestration level: numpy.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np

from ..body.kinematics import Pose


class Current:
    """A uniform current C(t) [m/s], inertial axes: piecewise linear through (``times``,
    ``values``), held constant outside them; one value: steady."""

    def __init__(self, times, values):
        self.times = np.asarray(times, dtype=float).reshape(-1)
        self.values = np.asarray(values, dtype=float).reshape(-1, 2)
        if len(self.times) != len(self.values) or len(self.times) == 0:
            raise ValueError("a current needs as many times as [u, v] values (at least one)")
        if np.any(np.diff(self.times) <= 0.0):
            raise ValueError("the current's times must increase")
        dt = np.diff(self.times)
        self.slopes = np.diff(self.values, axis=0) / dt[:, None]      # (K-1, 2) [m/s^2]
        # the antiderivative F at the knots, F(t_0) = 0 (trapezoids: exact for linear C)
        seg = 0.5 * (self.values[1:] + self.values[:-1]) * dt[:, None]
        self.f_knots = np.vstack([np.zeros((1, 2)), np.cumsum(seg, axis=0)])
        self.steady = len(self.times) == 1 or not np.any(self.slopes)
        self.f0 = self._antiderivative(0.0)

    @classmethod
    def steady_at(cls, u: float, v: float) -> Current:
        return cls([0.0], [[u, v]])

    def _interval(self, t: float) -> int:
        """Index i of the knot interval [t_i, t_i+1) holding t; -1 before, K-1 after."""
        return int(np.searchsorted(self.times, t, side="right")) - 1

    def velocity(self, t: float) -> np.ndarray:
        """C(t) [m/s]."""
        if len(self.times) == 1:
            return self.values[0].copy()
        i = self._interval(t)
        if i < 0:
            return self.values[0].copy()
        if i >= len(self.times) - 1:
            return self.values[-1].copy()
        return self.values[i] + self.slopes[i] * (t - self.times[i])

    def acceleration(self, t: float) -> np.ndarray:
        """dC/dt [m/s^2], piecewise constant (the slope of the interval [t_i, t_i+1) holding
        t; zero outside the knots)."""
        i = self._interval(t)
        if self.steady or i < 0 or i >= len(self.times) - 1:
            return np.zeros(2)
        return self.slopes[i].copy()

    def _antiderivative(self, t: float) -> np.ndarray:
        i = self._interval(t)
        if i < 0:
            return self.values[0] * (t - self.times[0])
        if i >= len(self.times) - 1:
            return self.f_knots[-1] + self.values[-1] * (t - self.times[-1])
        s = t - self.times[i]
        return self.f_knots[i] + self.values[i] * s + 0.5 * self.slopes[i] * s * s

    def displacement(self, t: float) -> np.ndarray:
        """X_c(t) = integral_0^t C(s) ds [m], exact (piecewise quadratic); C t when steady."""
        if len(self.times) == 1:
            return self.values[0] * t
        return self._antiderivative(t) - self.f0

    def offsets(self, t: float) -> tuple[float, float, float, float]:
        """(X_c, Y_c, C_x, C_y) at t: what turns water-frame positions and velocities into
        inertial ones."""
        d, c = self.displacement(t), self.velocity(t)
        return float(d[0]), float(d[1]), float(c[0]), float(c[1])

    def to_water(self, pose: Pose, t: float) -> Pose:
        """An inertial pose at t in the water frame: position - X_c(t), velocity - C(t)."""
        dx, dy, cu, cv = self.offsets(t)
        return type(pose)(pose.x - dx, pose.y - dy, pose.theta, pose.u - cu, pose.v - cv,
                          pose.omega)

    def attributes(self) -> dict:
        """What the NetCDF says of the current: ``current_u``, ``current_v`` [m/s] when
        steady, else ``current_table``, JSON [[t, u, v], ...] (s, m/s)."""
        if len(self.times) == 1:
            return {"current_u": float(self.values[0, 0]), "current_v": float(self.values[0, 1])}
        rows = np.column_stack([self.times, self.values]).tolist()
        return {"current_table": json.dumps(rows)}


def current_of(case) -> Current | None:
    """The case's [flow] current, or None (no [flow], or one without a current: the fast
    path that runs the still-water code unchanged)."""
    fc = getattr(case, "flow", None)
    if fc is None:
        return None
    if fc.current is not None:
        return Current.steady_at(*fc.current)
    if fc.current_times is not None:
        return Current(fc.current_times, fc.current_values)
    return None


class WaterMotion:
    """A prescribed (inertial) motion seen in the water frame: pose_w(t) = pose(t) - (X_c(t),
    C(t)) (module docstring)."""

    def __init__(self, motion, current: Current):
        self.motion, self.current = motion, current

    def pose(self, t: float) -> Pose:
        return self.current.to_water(self.motion.pose(t), t)


def froude_krylov(r, accel: np.ndarray, rho: float, u_ref: float):
    """The StepResult ``r`` (water frame) with the accelerating stream's pressure added
    (module docstring): Cp += -2 a . (x - x_ref) / U_ref^2 at the panel centres, x_ref the
    pose's reference point, and its loads per unit span, -sum p n l (= rho A a exactly) and
    the moment about x_ref. ``r`` itself when a = 0."""
    a = np.asarray(accel, dtype=float)
    if not np.any(a):
        return r
    pan = r.panels
    d = pan.mid - np.array([r.pose.x, r.pose.y])
    p = -rho * (d @ a)                                     # p - p_ref [Pa]
    f = -(p * pan.length)[:, None] * pan.normal            # per unit span
    m = float(np.sum(d[:, 0] * f[:, 1] - d[:, 1] * f[:, 0]))
    return replace(r, cp=r.cp + p / (0.5 * rho * u_ref**2), fx=r.fx + float(f[:, 0].sum()),
                   fy=r.fy + float(f[:, 1].sum()), moment=r.moment + m)


def inertial_state(sw, state=None):
    """The Swimmer ``sw``'s state (or ``state``, a water-frame RigidState at ``sw.t``) in the
    inertial frame: x, y + X_c(t), u, v + C(t), theta and omega unchanged (module docstring).
    Without a current (``sw.current`` None) the state object itself, so that still-water runs
    compute exactly what they did (what navigation and the Gym env observe, issue [flow]
    part 6)."""
    st = sw.state if state is None else state
    cur = getattr(sw, "current", None)
    if cur is None:
        return st
    dx, dy, cu, cv = cur.offsets(sw.t)
    return type(st)(st.x + dx, st.y + dy, st.theta, st.u + cu, st.v + cv, st.omega)


def inertial_outline_wake(sw) -> tuple[np.ndarray, np.ndarray]:
    """(outline (N, 2), free-vortex positions (M, 2)) [m] of the Swimmer ``sw`` at ``sw.t``
    in the inertial frame (+ X_c(t), sim.record.inertial_points; copies), what a picture
    drawn over the inertial path needs (apps.gym_env's render; navigation's final snapshot
    the same way). In still water the same numbers as ``sw.outline()`` and the wake's."""
    from .record import frame_at, inertial_points

    fr = frame_at(getattr(sw, "current", None), sw.t)
    return inertial_points(sw.outline(), fr), inertial_points(sw.flow.wake.pos, fr)
