"""Velocity and potential of the method's singularities: constant-strength source and vortex
panels and desingularised point vortices.

All kernels are pure functions of arrays. Signs (docs/conventions.md): counter-clockwise
circulation is positive; a panel's local frame has x along its tangent t (node j -> j+1) and
y along n = (-t_y, t_x). For a panel of length l and a point at local (x, y)

    r1 = |(x, y)|,  r2 = |(x - l, y)|,  L = ln(r1 / r2),  Theta = atan2(y l, x (x - l) + y^2)

(Theta is the angle the panel subtends at the point, theta2 - theta1 in Katz & Plotkin's
notation). Katz & Plotkin, *Low-Speed Aerodynamics*, 2nd ed. (2001), eqs. 10.17-10.18
(constant source) and 10.39-10.40 (constant vortex), written with counter-clockwise-positive
vortex strength:

    source sigma:  u_l = sigma L / 2pi,        v_l = sigma Theta / 2pi
    vortex gamma:  u_l = -gamma Theta / 2pi,   v_l = gamma L / 2pi
    source potential: phi = sigma / 2pi [x ln r1 - (x - l) ln r2 - l + y Theta]

At a panel's own centre the exterior (n-side) limit is used: Theta = pi, L = 0, so a source
panel induces sigma/2 along n and a vortex panel -gamma/2 along t on its own outer face.

Point vortices use the Krasny blob (J. Comput. Phys. 65, 1986):
    (u, v) = Gamma (-(y - y_j), x - x_j) / (2 pi (r^2 + delta^2)).

Each hot kernel has a NumPy reference (``*_np``) and a numba version; tests assert they agree.
"""

from __future__ import annotations

import math
import os
import types

import numpy as np
from numba import njit, prange

from .threads import AUTO_MIN_PANEL_WORK, PARALLEL_MIN_WORK, parallel  # noqa: F401

TWO_PI = 2.0 * np.pi
_JIT = dict(cache=True, fastmath=True, error_model="numpy")
BACKENDS = ("numba", "numpy")


class BackendError(ValueError):
    """An unknown backend name (one line naming it)."""


def resolve_backend(backend: str | None = None) -> str:
    """The backend to run: ``backend`` if given, else the environment variable
    ``BIOFOIL_BACKEND`` (``numba`` | ``numpy``), else ``numba`` (the compiled kernels)."""
    src = "backend" if backend is not None else "BIOFOIL_BACKEND"
    name = backend if backend is not None else os.environ.get("BIOFOIL_BACKEND", "numba")
    name = str(name).strip().lower() or "numba"
    if name not in BACKENDS:
        raise BackendError(f"{src}: {name!r} is not one of {', '.join(BACKENDS)}")
    return name




# --------------------------------------------------------------------------------------------
# Dense panel influence (body matrices)
# --------------------------------------------------------------------------------------------
def local_coords(nodes: np.ndarray, points: np.ndarray):
    """Local coordinates of every point relative to every panel: arrays of shape (P, N)."""
    a = nodes[:-1]
    d = nodes[1:] - a
    l = np.hypot(d[:, 0], d[:, 1])
    t = d / l[:, None]
    rel = points[:, None, :] - a[None, :, :]
    x = rel[..., 0] * t[:, 0] + rel[..., 1] * t[:, 1]
    y = -rel[..., 0] * t[:, 1] + rel[..., 1] * t[:, 0]
    return x, y, l, t


def panel_influence(nodes: np.ndarray, points: np.ndarray, self_panels: np.ndarray | None = None):
    """Velocity at ``points`` (P, 2) induced by unit-strength source and vortex panels.

    Returns ``(us, uv)``, each (P, N, 2): global velocity per unit sigma_j and per unit
    gamma_j. ``self_panels`` (P,) gives, for points that are panel centres, the index of their
    own panel (-1 otherwise); there the exterior limit is used.
    """
    x, y, l, t = local_coords(nodes, points)
    n = np.column_stack([-t[:, 1], t[:, 0]])
    r1sq = x * x + y * y
    r2sq = (x - l) ** 2 + y * y
    L = 0.5 * np.log(r1sq / r2sq)
    th = np.arctan2(y * l, x * (x - l) + y * y)
    if self_panels is not None:
        p = np.nonzero(self_panels >= 0)[0]
        L[p, self_panels[p]] = 0.0
        th[p, self_panels[p]] = np.pi
    L /= TWO_PI
    th /= TWO_PI
    us = L[..., None] * t[None] + th[..., None] * n[None]
    uv = -th[..., None] * t[None] + L[..., None] * n[None]
    return us, uv


def source_potential(nodes: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Potential at ``points`` (P, 2) of unit-strength source panels: (P, N)."""
    x, y, l, _ = local_coords(nodes, points)
    r1sq = x * x + y * y
    r2sq = (x - l) ** 2 + y * y
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = np.where(r1sq > 0, 0.5 * x * np.log(np.where(r1sq > 0, r1sq, 1.0)), 0.0)
        t2 = np.where(r2sq > 0, 0.5 * (x - l) * np.log(np.where(r2sq > 0, r2sq, 1.0)), 0.0)
    th = np.arctan2(y * l, x * (x - l) + y * y)
    return (t1 - t2 - l + y * th) / TWO_PI


# --------------------------------------------------------------------------------------------
# Panels acting on many points (body-on-wake): NumPy reference and numba kernel
# --------------------------------------------------------------------------------------------
def panels_velocity_np(nodes, sigma, gamma, points):
    """Velocity (P, 2) at off-body ``points`` from source panels ``sigma`` (N,) and a vortex
    density ``gamma`` (N,) per panel. NumPy reference for :func:`panels_velocity`."""
    if len(points) == 0:
        return np.zeros((0, 2))
    us, uv = panel_influence(nodes, points)
    return np.einsum("pnk,n->pk", us, sigma) + np.einsum("pnk,n->pk", uv, gamma)


@njit(cache=True, error_model="numpy", inline="always")
def unit_panel_velocities(L, th, tx, ty):
    """Global velocity (times 2 pi when L, Theta are) of unit source and unit vortex density
    on a panel with unit tangent (tx, ty), from its (L, Theta): the module docstring's
    source u_l = L, v_l = Theta and vortex u_l = -Theta, v_l = L, with n = (-ty, tx).
    Returns (source_x, source_y, vortex_x, vortex_y)."""
    return (L * tx - th * ty, L * ty + th * tx, -th * tx - L * ty, -th * ty + L * tx)


@njit(cache=True, error_model="numpy", inline="always")
def panel_frame(nodes, j):
    """(a_x, a_y, t_x, t_y, l): start node, unit tangent and length of panel j."""
    ax = nodes[j, 0]
    ay = nodes[j, 1]
    dx = nodes[j + 1, 0] - ax
    dy = nodes[j + 1, 1] - ay
    l = math.sqrt(dx * dx + dy * dy)
    return ax, ay, dx / l, dy / l, l


@njit(cache=True, error_model="numpy", inline="always")
def panel_log_angle(px, py, ax, ay, tx, ty, l):
    """(L, Theta) of the module docstring at (px, py) for the panel from (ax, ay) along the
    unit tangent (tx, ty), of length l."""
    rx = px - ax
    ry = py - ay
    x = rx * tx + ry * ty
    y = -rx * ty + ry * tx
    xm = x - l
    return (0.5 * math.log((x * x + y * y) / (xm * xm + y * y)),
            math.atan2(y * l, x * xm + y * y))


@njit(cache=True, error_model="numpy", inline="always")
def panel_source_terms(px, py, ax, ay, tx, ty, l):
    """(x, xm, y, log r1^2, log r2^2, Theta) of (px, py) in the frame of the panel from
    (ax, ay) along (tx, ty), of length l (a log of zero, on a panel end, taken as 0): the
    terms of the source-panel potential :func:`source_panel_potential` and of L = (log r1^2
    - log r2^2) / 2 (Katz & Plotkin eqs. 10.17-10.21)."""
    rx = px - ax
    ry = py - ay
    x = rx * tx + ry * ty
    y = -rx * ty + ry * tx
    xm = x - l
    r1sq = x * x + y * y
    r2sq = xm * xm + y * y
    th = math.atan2(y * l, x * xm + y * y)
    lg1 = math.log(r1sq) if r1sq > 0.0 else 0.0
    lg2 = math.log(r2sq) if r2sq > 0.0 else 0.0
    return x, xm, y, lg1, lg2, th


@njit(cache=True, error_model="numpy", inline="always")
def source_panel_potential(x, xm, y, lg1, lg2, th, l):
    """Potential of a unit-strength source panel from :func:`panel_source_terms`:
    (x log r1 - xm log r2 - l + y Theta) / 2 pi."""
    return (0.5 * x * lg1 - 0.5 * xm * lg2 - l + y * th) / TWO_PI


@njit(cache=True, error_model="numpy", inline="always")
def panel_uv(px, py, ax, ay, bx, by, sigma, gamma):
    """2 pi times the velocity at (px, py) of the straight panel a -> b with uniform source
    density ``sigma`` and vortex density ``gamma`` (the formulas of the module docstring)."""
    dx = bx - ax
    dy = by - ay
    l = math.sqrt(dx * dx + dy * dy)
    tx = dx / l
    ty = dy / l
    L, th = panel_log_angle(px, py, ax, ay, tx, ty, l)
    ul = sigma * L - gamma * th
    vl = sigma * th + gamma * L
    return ul * tx - vl * ty, ul * ty + vl * tx


def _panels_velocity_kernel(nodes, sigma, gamma, points, out):
    n = nodes.shape[0] - 1
    p = points.shape[0]
    for i in prange(p):
        px = points[i, 0]
        py = points[i, 1]
        u = 0.0
        v = 0.0
        for j in range(n):
            du, dv = panel_uv(px, py, nodes[j, 0], nodes[j, 1], nodes[j + 1, 0],
                              nodes[j + 1, 1], sigma[j], gamma[j])
            u += du
            v += dv
        out[i, 0] = u / (2.0 * math.pi)
        out[i, 1] = v / (2.0 * math.pi)


def _compiled(fn, parallel: bool):
    """numba-compile a kernel, under its own name for each variant (distinct cache entries)."""
    name = fn.__name__ + ("_parallel" if parallel else "_serial")
    clone = types.FunctionType(fn.__code__, fn.__globals__, name, fn.__defaults__,
                               fn.__closure__)
    clone.__qualname__ = name
    return njit(parallel=parallel, **_JIT)(clone)


# Which variant runs is threads.parallel's choice (BIOFOIL_THREADS; serial below a measured
# size and whenever no other core is idle): docs/performance.md.
_panels_velocity_par = _compiled(_panels_velocity_kernel, True)
_panels_velocity_ser = _compiled(_panels_velocity_kernel, False)


def panels_velocity(nodes, sigma, gamma, points, backend: str = "numba"):
    """Velocity (P, 2) at off-body ``points`` from source panels and per-panel vortex density
    (numba; see :func:`panels_velocity_np` for the reference and the formulas above;
    ``backend="numpy"`` runs the reference)."""
    if backend == "numpy":
        return panels_velocity_np(nodes, np.asarray(sigma, float), np.asarray(gamma, float),
                                  points)
    out = np.empty((len(points), 2))
    if len(points):
        k = (_panels_velocity_par if parallel(len(points) * (len(nodes) - 1),
                                              AUTO_MIN_PANEL_WORK) else _panels_velocity_ser)
        k(np.ascontiguousarray(nodes), np.ascontiguousarray(sigma, float),
                            np.ascontiguousarray(gamma, float), np.ascontiguousarray(points),
                            out)
    return out


# --------------------------------------------------------------------------------------------
# Desingularised point vortices (wake-on-wake, wake-on-body)
# --------------------------------------------------------------------------------------------
@njit(cache=True, error_model="numpy", inline="always")
def blob_sum(px, py, sx, sy, sg, core2):
    """2 pi times the velocity at (px, py) of the Krasny blobs (sx, sy, sg), core^2 = core2
    (serial; the module docstring's formula)."""
    u = 0.0
    v = 0.0
    for j in range(sx.shape[0]):
        dx = px - sx[j]
        dy = py - sy[j]
        w = sg[j] / (dx * dx + dy * dy + core2)
        u -= w * dy
        v += w * dx
    return u, v


def blob_velocity_np(src, strength, core, targets):
    """Velocity (P, 2) at ``targets`` from Krasny blobs at ``src`` (M, 2) with circulations
    ``strength`` (M,) and core radius ``core`` [m]. NumPy reference."""
    if len(src) == 0 or len(targets) == 0:
        return np.zeros((len(targets), 2))
    out = np.empty((len(targets), 2))
    step = max(1, 2**20 // max(len(src), 1))  # bounded temporaries
    for k in range(0, len(targets), step):
        t = targets[k:k + step]
        dx = t[:, None, 0] - src[None, :, 0]
        dy = t[:, None, 1] - src[None, :, 1]
        w = strength[None, :] / (TWO_PI * (dx * dx + dy * dy + core * core))
        out[k:k + step, 0] = -(w * dy).sum(axis=1)
        out[k:k + step, 1] = (w * dx).sum(axis=1)
    return out


def _blob_velocity_kernel(sx, sy, strength, core2, tx, ty, ou, ov):
    # structure of arrays and no stores in the inner loop, so that it vectorises (SIMD)
    m = sx.shape[0]
    for i in prange(tx.shape[0]):
        xi = tx[i]
        yi = ty[i]
        u = 0.0
        v = 0.0
        for j in range(m):
            dx = xi - sx[j]
            dy = yi - sy[j]
            d = dx * dx + dy * dy + core2
            # 1/d: a single-precision divide (twice the double rate) refined by one Newton
            # step, y (2 - d y), to a relative error ~1e-14 (the kernel is divide-bound)
            y = np.float64(np.float32(1.0) / np.float32(d))
            w = strength[j] * (y * (2.0 - d * y))
            u -= w * dy
            v += w * dx
        ou[i] = u / (2.0 * math.pi)
        ov[i] = v / (2.0 * math.pi)


_blob_velocity_par = _compiled(_blob_velocity_kernel, True)
_blob_velocity_ser = _compiled(_blob_velocity_kernel, False)


def blob_velocity(src, strength, core, targets, backend: str = "numba"):
    """Velocity (P, 2) at ``targets`` from Krasny blobs (numba; see :func:`blob_velocity_np`).
    With ``targets is src`` this is the wake acting on itself (the self term is zero)."""
    p = len(targets)
    if len(src) == 0 or p == 0:
        return np.zeros((p, 2))
    if backend == "numpy":
        return blob_velocity_np(src, strength, core, targets)
    ou = np.empty(p)
    ov = np.empty(p)
    k = _blob_velocity_par if parallel(p * len(src)) else _blob_velocity_ser
    k(np.ascontiguousarray(src[:, 0]), np.ascontiguousarray(src[:, 1]),
                      np.ascontiguousarray(strength, float), float(core) ** 2,
                      np.ascontiguousarray(targets[:, 0]), np.ascontiguousarray(targets[:, 1]),
                      ou, ov)
    return np.column_stack([ou, ov])


def vortex_panel_velocity_np(a, b, gamma, points):
    """Velocity (P, 2) at ``points`` of one straight vortex panel from ``a`` to ``b`` with
    uniform counter-clockwise density ``gamma`` (Katz & Plotkin eq. 10.39-10.40). NumPy
    reference for :func:`vortex_panel_velocity`."""
    nodes = np.array([a, b], dtype=float)
    _, uv = panel_influence(nodes, np.atleast_2d(points))
    return gamma * uv[:, 0, :]


@njit(cache=True, error_model="numpy")
def _vortex_panel_kernel(ax, ay, bx, by, gamma, points, out):
    dx = bx - ax
    dy = by - ay
    l = math.sqrt(dx * dx + dy * dy)
    tx = dx / l
    ty = dy / l
    for i in range(points.shape[0]):
        L, th = panel_log_angle(points[i, 0], points[i, 1], ax, ay, tx, ty, l)
        L /= TWO_PI
        th /= TWO_PI
        _, _, vx, vy = unit_panel_velocities(L, th, tx, ty)
        out[i, 0] = gamma * vx
        out[i, 1] = gamma * vy


def vortex_panel_velocity(a, b, gamma, points, backend: str = "numba"):
    """Velocity (P, 2) at ``points`` of one straight vortex panel from ``a`` to ``b`` with
    uniform counter-clockwise density ``gamma`` (numba; reference
    :func:`vortex_panel_velocity_np`)."""
    if backend == "numpy":
        return vortex_panel_velocity_np(a, b, gamma, points)
    pts = np.ascontiguousarray(np.atleast_2d(points), dtype=float)
    out = np.empty((len(pts), 2))
    _vortex_panel_kernel(float(a[0]), float(a[1]), float(b[0]), float(b[1]), float(gamma), pts,
                         out)
    return out



# --------------------------------------------------------------------------------------------
# Body matrices (panels on their own centres), compiled; NumPy reference: panel_influence,
# source_potential and local_coords above (panel._self_influence, panel.body_matrices)
# --------------------------------------------------------------------------------------------
@njit(cache=True, error_model="numpy")
def self_matrices(nodes, mid, nrm, tan):
    """(An, At, Bn, Bt, S, TH) of a closed body: normal / tangential velocity at centre i per
    unit sigma_j and per unit uniform gamma (exterior limit on the own panel: L = 0,
    Theta = pi), the source-panel potential S_ij, and the subtended angle TH_ij / 2pi with a
    zero diagonal (principal value, the doublet-panel potential of Green's identity)."""
    n = mid.shape[0]
    An = np.empty((n, n))
    At = np.empty((n, n))
    S = np.empty((n, n))
    TH = np.empty((n, n))
    Bn = np.zeros(n)
    Bt = np.zeros(n)
    for j in range(n):
        ax, ay, tx, ty, l = panel_frame(nodes, j)
        for i in range(n):
            x, xm, y, lg1, lg2, th = panel_source_terms(mid[i, 0], mid[i, 1], ax, ay, tx, ty, l)
            S[i, j] = source_panel_potential(x, xm, y, lg1, lg2, th, l)
            if i == j:
                L = 0.0
                TH[i, j] = 0.0
                th = math.pi
            else:
                L = 0.5 * (lg1 - lg2)
                TH[i, j] = th / TWO_PI
            L /= TWO_PI
            th /= TWO_PI
            usx, usy, uvx, uvy = unit_panel_velocities(L, th, tx, ty)
            An[i, j] = usx * nrm[i, 0] + usy * nrm[i, 1]
            At[i, j] = usx * tan[i, 0] + usy * tan[i, 1]
            Bn[i] += uvx * nrm[i, 0] + uvy * nrm[i, 1]
            Bt[i] += uvx * tan[i, 0] + uvy * tan[i, 1]
    return An, At, Bn, Bt, S, TH


@njit(cache=True, error_model="numpy")
def anchor_potentials(nodes, anchor, path, path_w, glx, glw):
    """(phi_src (N,), phi_bound) of panel.body_matrices: the potential at the anchor A per
    unit sigma_j (source_potential) plus the line integral of the velocity along ``path``
    (Gauss points, weights ``path_w`` (G, 2) times the segment), and the same per unit
    uniform gamma with the vortex potential from the body-frame angle of z - A integrated
    along each panel (Gauss-Legendre ``glx``, ``glw`` on [-1, 1])."""
    n = nodes.shape[0] - 1
    phi_src = np.zeros(n)
    phi_bound = 0.0
    for j in range(n):
        ax, ay, tx, ty, l = panel_frame(nodes, j)
        # source potential at the anchor
        x, xm, y, lg1, lg2, th = panel_source_terms(anchor[0], anchor[1], ax, ay, tx, ty, l)
        acc = source_panel_potential(x, xm, y, lg1, lg2, th, l)
        # angle integral of the bound vortex along the panel
        ang = 0.0
        for k in range(glx.shape[0]):
            s = 0.5 * (glx[k] + 1.0) * l
            ang += glw[k] * math.atan2(ay + s * ty - anchor[1], ax + s * tx - anchor[0])
        phi_bound += 0.5 * l * ang / TWO_PI
        # line integral of the panel velocities from A to the centre
        for g in range(path.shape[0]):
            L, th = panel_log_angle(path[g, 0], path[g, 1], ax, ay, tx, ty, l)
            L /= TWO_PI
            th /= TWO_PI
            usx, usy, uvx, uvy = unit_panel_velocities(L, th, tx, ty)
            acc += usx * path_w[g, 0] + usy * path_w[g, 1]
            phi_bound += uvx * path_w[g, 0] + uvy * path_w[g, 1]
        phi_src[j] = acc
    return phi_src, phi_bound
