"""The deformable vehicle: NACA thickness laid normal to a skeleton of rigid vertebrae, and
trailing-edge deflection schedules (the paper's "Vehicle Geometry" section, Figs. 3 and 7).

Body frame as in geometry.py (LE at the origin, chord along +x, clockwise nodes from the TE).
The centreline slope is 0 from the LE to x1, rises through a fifth-order ramp (zero first and
second derivatives at both ends) to tan(theta_TE) between x1 and x2, and stays tan(theta_TE)
from x2 to the TE. The centreline is a chain of ``n_vertebrae`` rigid vertebrae of equal
length c / n_vertebrae, each turned to the slope at its middle, so the centreline length is
the chord whatever the deflection. The skin is a cubic spline (in arc length) through the
vertebra ends, with the NACA 4-digit thickness laid normal to it at the same cosine-spaced
stations as the undeformed section, so the panel count never changes. theta_TE > 0 turns the
tail toward +y_body (docs/conventions.md).

Core module: numpy / scipy / numba.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numba import njit

from ..defaults import PAPER, check_n_panels
from .geometry import GeometryError, naca4_thickness
from .schedule import Schedule

__all__ = ["Schedule", "VertebraBody", "paper_schedule"]


def ramp5(xi: np.ndarray) -> np.ndarray:
    """Fifth-order ramp 10 xi^3 - 15 xi^4 + 6 xi^5 on [0, 1] (0 outside below, 1 above):
    value, slope and curvature continuous at both ends."""
    x = np.clip(xi, 0.0, 1.0)
    return x**3 * (10.0 - 15.0 * x + 6.0 * x**2)


def spline_operators(x: np.ndarray, s: np.ndarray,
                     scipy: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(value, derivative) matrices (len(s), len(x)) of the not-a-knot cubic spline through
    knots ``x`` (increasing) at points ``s`` in [x[0], x[-1]]: scipy's CubicSpline(x, eye)
    to round-off, without importing scipy.interpolate (a third of a one-step run's start-up;
    issue [rl] 3). With ``scipy`` (the NumPy reference's skin) or fewer than 4 knots:
    CubicSpline itself.

    The equations (C. de Boor, A Practical Guide to Splines, Springer, 1978, ch. IV, "Piecewise
    cubic interpolation", and its CUBSPL routine; scipy's CubicSpline solves the same system):
    the knot slopes m_i from the tridiagonal rows dx_i m_(i-1) + 2 (dx_(i-1) + dx_i) m_i +
    dx_(i-1) m_(i+1) = 3 (dx_i [x_(i-1), x_i] + dx_(i-1) [x_i, x_(i+1)]) (dx_i = x_(i+1) - x_i,
    [.,.] the divided difference), closed by the not-a-knot ends (the third derivative
    continuous across x_1 and x_(n-2)); on each interval the cubic in Hermite form,
    y_k + m_k z + c1 z^2 + c0 z^3 with t = (m_k + m_(k+1) - 2 [x_k, x_(k+1)]) / dx_k,
    c0 = t / dx_k, c1 = ([x_k, x_(k+1)] - m_k) / dx_k - t."""
    n = len(x)
    if scipy or n < 4:
        from scipy.interpolate import CubicSpline

        sp = CubicSpline(x, np.eye(n))
        return np.ascontiguousarray(sp(s)), np.ascontiguousarray(sp(s, 1))
    dx = np.diff(x)
    slope = np.diff(np.eye(n), axis=0) / dx[:, None]           # (n - 1, n): data = eye
    A = np.zeros((n, n))
    b = np.zeros((n, n))
    i = np.arange(1, n - 1)
    A[i, i] = 2.0 * (dx[:-1] + dx[1:])
    A[i, i + 1] = dx[:-1]
    A[i, i - 1] = dx[1:]
    b[1:-1] = 3.0 * (dx[1:, None] * slope[:-1] + dx[:-1, None] * slope[1:])
    d = x[2] - x[0]                                             # not-a-knot ends
    A[0, 0], A[0, 1] = dx[1], d
    b[0] = ((dx[0] + 2.0 * d) * dx[1] * slope[0] + dx[0] ** 2 * slope[1]) / d
    d = x[-1] - x[-3]
    A[-1, -1], A[-1, -2] = dx[-2], d
    b[-1] = (dx[-1] ** 2 * slope[-2] + (2.0 * d + dx[-1]) * dx[-2] * slope[-1]) / d
    m = np.linalg.solve(A, b)                                   # knot slopes (n, n)
    k = np.clip(np.searchsorted(x, s, side="right") - 1, 0, n - 2)
    t = (m[:-1] + m[1:] - 2.0 * slope) / dx[:, None]
    c0, c1 = t / dx[:, None], (slope - m[:-1]) / dx[:, None] - t
    z = (s - x[k])[:, None]
    y0 = np.eye(n)[k]
    val = ((c0[k] * z + c1[k]) * z + m[k]) * z + y0
    der = (3.0 * c0[k] * z + 2.0 * c1[k]) * z + m[k]
    return np.ascontiguousarray(val), np.ascontiguousarray(der)


@dataclass(frozen=True)
class VertebraBody:
    """Shape generator of the deformable vehicle.

    chord [m]; thickness t/c (0.12: NACA 0012); n_panels even; x1_c < x2_c the ends of the
    camber ramp as fractions of the chord; n_vertebrae rigid vertebrae.
    """

    chord: float = PAPER.chord
    thickness: float = PAPER.thickness
    n_panels: int = PAPER.n_panels
    x1_c: float = PAPER.x1_c
    x2_c: float = PAPER.x2_c
    n_vertebrae: int = PAPER.n_vertebrae
    backend: str = "numba"      # "numba": the compiled skin; "numpy": its NumPy reference

    def __post_init__(self):
        check_n_panels(self.n_panels, error=GeometryError)
        if not 0.0 <= self.x1_c < self.x2_c <= 1.0:
            raise GeometryError(f"need 0 <= x1_c < x2_c <= 1, got {self.x1_c}, {self.x2_c}")
        if self.n_vertebrae < 2:
            raise GeometryError("n_vertebrae must be >= 2")

    def slope(self, s_c: np.ndarray, theta_te: float) -> np.ndarray:
        """Centreline slope dy/dx at arc-length fraction s/c (paper Fig. 3)."""
        xi = (np.asarray(s_c) - self.x1_c) / (self.x2_c - self.x1_c)
        return np.tan(theta_te) * ramp5(xi)

    def skeleton(self, theta_te: float) -> np.ndarray:
        """Vertebra end points (n_vertebrae + 1, 2) [m], starting at the LE (0, 0)."""
        nv = self.n_vertebrae
        return self._joints(self.slope((np.arange(nv) + 0.5) / nv, theta_te))

    def stations(self) -> np.ndarray:
        """Arc-length fractions of the surface nodes on each side (cosine spacing, LE..TE)."""
        return self._stations.copy()

    @cached_property
    def _stations(self) -> np.ndarray:
        nh = self.n_panels // 2
        return 0.5 * (1.0 - np.cos(np.linspace(0.0, np.pi, nh + 1)))

    @cached_property
    def _half_thickness(self) -> np.ndarray:
        return self.chord * naca4_thickness(self._stations, self.thickness)

    @cached_property
    def _spline_operators(self) -> tuple[np.ndarray, np.ndarray]:
        """The not-a-knot cubic spline through the vertebra ends is linear in their
        coordinates: (value, derivative) matrices from the joints to the skin stations."""
        return spline_operators(np.linspace(0.0, 1.0, self.n_vertebrae + 1), self._stations,
                                scipy=self.backend == "numpy")

    @cached_property
    def _contours(self) -> dict:
        return {}

    def contour(self, theta_te: float) -> np.ndarray:
        """Closed clockwise contour (n_panels + 1, 2) [m] for a TE deflection [rad] (the last
        few are memoised: a step asks for the same deflection several times)."""
        key = float(theta_te)
        memo = self._contours
        hit = memo.get(key)
        if hit is None:
            if len(memo) >= 8:
                memo.pop(next(iter(memo)))
            hit = memo[key] = self._contour(key)
            hit.setflags(write=False)
        return hit

    @cached_property
    def _ramp_mid(self) -> np.ndarray:
        """ramp5 at the middle of each vertebra (the slope there is tan(theta_TE) times it)."""
        mid = (np.arange(self.n_vertebrae) + 0.5) / self.n_vertebrae
        return np.ascontiguousarray(ramp5((mid - self.x1_c) / (self.x2_c - self.x1_c)))

    def _contour(self, theta_te: float) -> np.ndarray:
        if self.backend != "numpy":
            val, der = self._spline_operators
            return _skin(math.tan(theta_te) * self._ramp_mid, self.chord / self.n_vertebrae,
                         val, der, self._half_thickness)
        return self._contour_np(theta_te)

    @property
    def ramp_mid(self) -> np.ndarray:
        """The camber ramp (ramp5) at each vertebra's middle: the slope there is
        tan(theta_TE) times it (a copy)."""
        return self._ramp_mid.copy()

    def contour_slopes(self, slopes: np.ndarray) -> np.ndarray:
        """Closed clockwise contour (n_panels + 1, 2) [m] with the vertebrae turned to
        arctan(``slopes``) (one per vertebra, from the nose): any centreline, e.g. a gait's
        travelling wave (body.gait.Undulation). ``contour(theta)`` is the case
        slopes = tan(theta) ramp_mid."""
        slopes = np.ascontiguousarray(slopes, dtype=float)
        if slopes.shape != (self.n_vertebrae,):
            raise GeometryError(f"need {self.n_vertebrae} vertebra slopes, got {slopes.shape}")
        if self.backend != "numpy":
            val, der = self._spline_operators
            return _skin(slopes, self.chord / self.n_vertebrae, val, der,
                         self._half_thickness)
        return self._skin_np(self._joints(slopes))

    def _contour_np(self, theta_te: float) -> np.ndarray:
        """NumPy reference of the compiled :func:`_skin`."""
        return self._skin_np(self.skeleton(theta_te))

    def _joints(self, slopes: np.ndarray) -> np.ndarray:
        """Vertebra end points (n_vertebrae + 1, 2) [m] of vertebrae at arctan(slopes)."""
        ang = np.arctan(slopes)
        seg = (self.chord / self.n_vertebrae) * np.column_stack([np.cos(ang), np.sin(ang)])
        return np.vstack([[0.0, 0.0], np.cumsum(seg, axis=0)])

    def _skin_np(self, joints: np.ndarray) -> np.ndarray:
        """The skin on the vertebra ends ``joints`` (NumPy reference of :func:`_skin`)."""
        val, der = self._spline_operators
        cx, cy = val @ joints[:, 0], val @ joints[:, 1]
        dx, dy = der @ joints[:, 0], der @ joints[:, 1]
        nrm = np.hypot(dx, dy)
        nx, ny = -dy / nrm, dx / nrm
        yt = self._half_thickness
        xu, yu = cx + yt * nx, cy + yt * ny
        xl, yl = cx - yt * nx, cy - yt * ny
        xs = np.concatenate([xl[::-1], xu[1:]])
        ys = np.concatenate([yl[::-1], yu[1:]])
        xs[0] = xs[-1] = cx[-1]
        ys[0] = ys[-1] = cy[-1]
        return np.column_stack([xs, ys])

    def contour_rate(self, theta_te: float, rate: float, h: float = 1e-6) -> np.ndarray:
        """Body-frame node velocities (n_panels + 1, 2) [m/s] for a deflection rate [rad/s]:
        d contour / d theta_TE (central difference) times the rate."""
        if rate == 0.0:
            return np.zeros((self.n_panels + 1, 2))
        d = (self.contour(theta_te + h) - self.contour(theta_te - h)) / (2.0 * h)
        return d * rate

    def perimeter(self, theta_te: float = 0.0) -> float:
        """Length of the panelled contour [m] (the wetted perimeter)."""
        return float(np.sum(np.hypot(*np.diff(self.contour(theta_te), axis=0).T)))

    def area(self, theta_te: float = 0.0) -> float:
        p = self.contour(theta_te)
        x, y = p[:, 0], p[:, 1]
        return float(-0.5 * np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]))


def paper_schedule(prev_deg: float, cur_deg: float, next_deg: float,
                   t_cmd: tuple[float, float, float] = (0.5, 0.75, 1.0)) -> Schedule:
    """A training schedule after the paper's Fig. 7 and example: undeformed until
    t_cmd[0] - Delta_T2, then linear ramps reaching theta_TE = prev, cur, next at the three
    command times (Delta_T2 = 0.25 s apart), held afterwards. A 60 deg swing in 0.25 s is the
    paper's 240 deg/s limit."""
    dt2 = t_cmd[1] - t_cmd[0]
    t = (t_cmd[0] - dt2, *t_cmd)
    a = tuple(np.radians([0.0, prev_deg, cur_deg, next_deg]))
    return Schedule(t, a)


@njit(cache=True, error_model="numpy")
def _skin(slope_mid, seg_len, val, der, yt):
    """VertebraBody.contour in one pass: vertebrae turned to arctan(slope_mid), their
    ends through the spline operators (value ``val``, derivative ``der``), half thickness
    ``yt`` laid along the normal; closed clockwise from the TE."""
    nv = slope_mid.shape[0]
    jx = np.empty(nv + 1)
    jy = np.empty(nv + 1)
    jx[0] = 0.0
    jy[0] = 0.0
    for k in range(nv):
        a = math.atan(slope_mid[k])
        jx[k + 1] = jx[k] + seg_len * math.cos(a)
        jy[k + 1] = jy[k] + seg_len * math.sin(a)
    ns = val.shape[0]
    out = np.empty((2 * ns - 1, 2))
    cxe = 0.0
    cye = 0.0
    for i in range(ns):
        cx = 0.0
        cy = 0.0
        dx = 0.0
        dy = 0.0
        for k in range(nv + 1):
            cx += val[i, k] * jx[k]
            cy += val[i, k] * jy[k]
            dx += der[i, k] * jx[k]
            dy += der[i, k] * jy[k]
        h = math.hypot(dx, dy)
        nx = -dy / h
        ny = dx / h
        # lower surface reversed (TE .. LE) then upper (LE .. TE)
        out[ns - 1 - i, 0] = cx - yt[i] * nx
        out[ns - 1 - i, 1] = cy - yt[i] * ny
        out[ns - 1 + i, 0] = cx + yt[i] * nx
        out[ns - 1 + i, 1] = cy + yt[i] * ny
        cxe = cx
        cye = cy
    out[0, 0] = cxe
    out[0, 1] = cye
    out[2 * ns - 2, 0] = cxe
    out[2 * ns - 2, 1] = cye
    return out
