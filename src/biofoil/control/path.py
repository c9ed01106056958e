"""The path a vehicle navigates: a cubic spline through the waypoints parameterised by arc
length (:class:`Path2D`), the start check, the circular arcs of the error map and the
paper's look-ahead point (step 2 of :mod:`biofoil.control.navigation`). Moved out of
``navigation`` (issue [swim] 6); ``navigation`` re-exports every name.
"""

from __future__ import annotations

import numpy as np


class PathError(ValueError):
    """Waypoints that cannot make a path, or a start the vehicle cannot fly it from."""


MAX_START_OFFSET_C = 10.0
"""The farthest [chords] the vehicle may start from the path: a start farther away is refused
(the controllers steer onto a path from nearby; they are not a homing law)."""


def check_start(path: Path2D, x: np.ndarray, chord: float) -> None:
    """A PathError (one line naming ``initial``) unless the vehicle at ``x`` [m] can fly the
    path: not at or past its end, and within MAX_START_OFFSET_C chords of it."""
    s, d = path.project(np.asarray(x, dtype=float))
    end = float(np.hypot(*(np.asarray(x) - path.point(path.length))))
    start = float(np.hypot(*(np.asarray(x) - path.point(0.0))))
    # at the end, and nearer the end than the start (a closed path's start is its end too)
    if (s >= path.length - 0.5 * chord and end < max(abs(d), 0.5 * chord) + 1e-12
            and end < start - 0.01 * chord):
        raise PathError(f"initial: the vehicle starts at the end of the path ({end / chord:.2f}"
                        " c from its last waypoint); start it before the end")
    if abs(d) > MAX_START_OFFSET_C * chord:
        raise PathError(f"initial: the vehicle starts {abs(d) / chord:.1f} c from the path, "
                        f"more than {MAX_START_OFFSET_C:g} c; start it near the path")


class Path2D:
    """Cubic spline through the waypoints, parameterised by arc length (chord-length knots,
    then re-parameterised on a dense table)."""

    def __init__(self, points, n_dense: int = 4000):
        p = np.asarray(points, dtype=float)
        if p.ndim != 2 or p.shape[1] != 2:
            raise PathError("waypoints.points: expected a list of [x, y] pairs")
        if len(p) < 2:
            raise PathError(f"waypoints.points: need at least 2 waypoints, got {len(p)}")
        if not np.all(np.isfinite(p)):
            raise PathError("waypoints.points: NaN or infinite coordinate")
        seg = np.hypot(*np.diff(p, axis=0).T)
        if np.any(seg <= 1e-12 * max(1.0, np.abs(p).max())):
            i = int(np.argmin(seg))
            raise PathError(f"waypoints.points: consecutive duplicates at index {i} and {i + 1}")
        from scipy.interpolate import CubicSpline  # here: 0.4 s of imports a run need not pay

        u = np.concatenate([[0.0], np.cumsum(seg)])
        sp = CubicSpline(u, p, bc_type="natural")
        uu = np.linspace(0.0, u[-1], n_dense)
        xy = sp(uu)
        s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
        self.waypoints = p
        self.length = float(s[-1])
        self._s, self._xy = s, xy
        self._u_of_s = np.interp
        self._uu = uu
        self._sp = sp

    def point(self, s) -> np.ndarray:
        u = np.interp(s, self._s, self._uu)
        return self._sp(u)

    def tangent(self, s) -> np.ndarray:
        u = np.interp(s, self._s, self._uu)
        d = self._sp(u, 1)
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def curvature(self, s) -> np.ndarray:
        u = np.interp(s, self._s, self._uu)
        d1, d2 = self._sp(u, 1), self._sp(u, 2)
        return np.abs(d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]) / np.linalg.norm(
            d1, axis=-1) ** 3

    def project(self, x: np.ndarray, s_hint: float | None = None, window: float | None = None):
        """(arc length of the closest path point, distance). Searching near ``s_hint`` keeps
        the projection from jumping to another branch of a self-approaching path."""
        xy, s = self._xy, self._s
        if s_hint is not None and window is not None:
            m = (s >= s_hint - window) & (s <= s_hint + window)
            xy, s = xy[m], s[m]
        d = np.hypot(xy[:, 0] - x[0], xy[:, 1] - x[1])
        i = int(np.argmin(d))
        # refine on the neighbouring segments
        lo, hi = max(i - 1, 0), min(i + 1, len(s) - 1)
        best_s, best_d = s[i], d[i]
        for j in range(lo, hi):
            a, b = xy[j], xy[j + 1]
            ab = b - a
            t = float(np.clip((x - a) @ ab / max(ab @ ab, 1e-300), 0.0, 1.0))
            q = a + t * ab
            dd = float(np.hypot(*(x - q)))
            if dd < best_d:
                best_d, best_s = dd, s[j] + t * (s[j + 1] - s[j])
        return float(best_s), float(best_d)

    def signed_curvature(self, s) -> np.ndarray:
        """Signed curvature [1/m] at arc length ``s`` [m]: positive where the path turns
        counter-clockwise (to its left), inertial frame."""
        u = np.interp(s, self._s, self._uu)
        d1, d2 = self._sp(u, 1), self._sp(u, 2)
        return (d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]) / np.linalg.norm(
            d1, axis=-1) ** 3

    def frame(self, x: np.ndarray, s: float) -> tuple[float, float]:
        """(signed cross-track error [m], path tangent angle [rad]) of the inertial point
        ``x`` [m] relative to the path point at arc length ``s`` [m]. The error is positive
        when ``x`` lies to the left of the path (the side its normal n = (-t_y, t_x) points
        to); the tangent angle is atan2(t_y, t_x), counter-clockwise from +x."""
        p, t = self.point(s), self.tangent(s)
        return (float((x[0] - p[0]) * -t[1] + (x[1] - p[1]) * t[0]),
                float(np.arctan2(t[1], t[0])))

    def tight_segments(self, min_radius: float) -> list[int]:
        """Indices of waypoint segments where the path turns tighter than ``min_radius``."""
        out = []
        w_s = [self.project(w)[0] for w in self.waypoints]
        for i in range(len(w_s) - 1):
            ss = np.linspace(w_s[i], w_s[i + 1], 50)
            if np.any(self.curvature(ss) * min_radius > 1.0):
                out.append(i)
        return out


def arc_points(radius: float, length: float, spacing: float) -> np.ndarray:
    """Points of an arc from the origin heading toward -x, turning toward +y."""
    n = max(3, int(np.ceil(length / spacing)) + 1)
    phi = np.linspace(0.0, length / radius, n)
    return np.column_stack([-radius * np.sin(phi), radius * (1.0 - np.cos(phi))])


def lookahead_point(path: Path2D, X, fwd, s_now, dist) -> np.ndarray:
    """The path point beyond ``s_now`` whose forward coordinate (X + d fwd) is ``dist``; the
    path end if none."""
    ss = np.linspace(s_now, min(path.length, s_now + 4.0 * dist + 1e-9), 400)
    pts = path.point(ss)
    f = (pts - X) @ fwd - dist
    i = np.nonzero(f >= 0)[0]
    if len(i) == 0:
        return path.point(min(path.length, s_now + dist))
    j = int(i[0])
    if j == 0:
        return pts[0]
    a = f[j - 1] / (f[j - 1] - f[j])
    return pts[j - 1] + a * (pts[j] - pts[j - 1])
