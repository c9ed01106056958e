"""The shed wake: free point vortices, shedding from the wake panel, convection.

Core module (numpy + numba kernels from :mod:`biofoil.flow.singularities`).

At the end of step k the wake panel (strength gamma_w Delta_k = Gamma_{k-1} - Gamma_k)
becomes a point vortex placed at the panel midpoint advanced by the local velocity times dt
(Basu & Hancock 1978, eq. 14 as implemented in public codes); every earlier vortex moves with
the local flow velocity (first-order Euler, as the paper integrates the body). On return the
sum of bound circulation and wake circulation is unchanged (zero from rest).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from ..body.geometry import Panels
from .farfield import panels_velocity_far
from .panel import Instant
from .singularities import (
    blob_velocity,
    panels_velocity,
    vortex_panel_velocity,
)


@dataclass
class Wake:
    """Free vortices, inertial frame: positions (M, 2) [m], circulations (M,) [m^2/s]
    (counter-clockwise positive) and the unwrapped body-frame angles used for the potential
    (M,) [rad] (NaN until first seen by a solve)."""

    pos: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    gamma: np.ndarray = field(default_factory=lambda: np.zeros(0))
    beta: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def m(self) -> int:
        return len(self.gamma)

    @property
    def circulation(self) -> float:
        return float(self.gamma.sum())


def flow_velocity(panels: Panels, sol: Instant, wake: Wake, core: float,
                  points: np.ndarray, backend: str = "numba") -> np.ndarray:
    """Total velocity (P, 2) at off-body ``points``: source and bound-vortex panels, the wake
    panel and the free vortices (Krasny blobs)."""
    n = panels.n
    u = panels_velocity(panels.nodes, sol.sigma, np.full(n, sol.gamma), points, backend)
    if sol.delta > 0.0 and sol.gamma_w != 0.0:
        a, b = sol.wake_panel
        u += vortex_panel_velocity(a, b, sol.gamma_w, points, backend)
    if wake.m:
        u += blob_velocity(wake.pos, wake.gamma, core, points, backend)
    return u


def shed_and_convect(panels: Panels, sol: Instant, wake: Wake, core: float, dt: float,
                     backend: str = "numba") -> Wake:
    """Convect the free vortices with the local velocity and append the vortex shed from the
    wake panel (returns a new Wake; inputs are not modified)."""
    if sol.delta == 0.0:  # non-lifting: nothing is shed
        if wake.m == 0:
            return wake
        u = flow_velocity(panels, sol, wake, core, wake.pos, backend)
        return Wake(wake.pos + dt * u, wake.gamma.copy(), sol.beta.copy())
    a, b = sol.wake_panel
    mid = 0.5 * (a + b)
    pts = np.vstack([wake.pos, mid[None, :]])
    # the wake panel induces no velocity at its own midpoint (principal value), so it acts on
    # the earlier vortices only
    # distant vortices see the body's multipole expansion (singularities.py, error < 1e-8
    # of the local velocity)
    u = panels_velocity_far(panels.nodes, sol.sigma, np.full(panels.n, sol.gamma), pts,
                            backend=backend)
    if wake.m:
        u += blob_velocity(wake.pos, wake.gamma, core, pts, backend)
        u[:-1] += vortex_panel_velocity(a, b, sol.gamma_w, wake.pos, backend)
    return Wake(pts + dt * u, np.append(wake.gamma, sol.wake_panel_circulation),
                np.append(sol.beta, np.nan))


def keep_out_of_body(wake: Wake, panels: Panels, margin: float) -> tuple[Wake, int]:
    """Move every free vortex that lies inside the body (or closer than ``margin`` to its
    surface from inside) to the nearest surface point plus ``margin`` along the outward
    normal, so no vortex ever sits inside the body and spikes the surface velocities. Its
    circulation is unchanged (Kelvin holds). Returns the new wake and how many moved."""
    if wake.m == 0:
        return wake, 0
    nodes = panels.nodes
    cand = _in_bounding_box(np.ascontiguousarray(wake.pos), nodes)
    if len(cand) == 0:
        return wake, 0
    p = wake.pos[cand]
    a, b = nodes[:-1], nodes[1:]
    # crossing-number point-in-polygon test
    ya, yb = a[:, 1], b[:, 1]
    py = p[:, 1][:, None]
    straddle = (ya <= py) != (yb <= py)
    with np.errstate(divide="ignore", invalid="ignore"):
        xint = a[:, 0] + (py - ya) * (b[:, 0] - a[:, 0]) / (yb - ya)
    inside = (np.sum(straddle & (p[:, 0][:, None] < xint), axis=1) % 2) == 1
    if not inside.any():
        return wake, 0
    q = p[inside]
    d = b - a
    tt = np.clip(np.einsum("pnk,nk->pn", q[:, None, :] - a[None], d) / np.einsum("nk,nk->n",
                                                                                d, d), 0, 1)
    proj = a[None] + tt[..., None] * d[None]
    j = np.argmin(np.sum((q[:, None, :] - proj) ** 2, axis=2), axis=1)
    k = np.arange(len(q))
    new = wake.pos.copy()
    new[cand[inside]] = proj[k, j] + margin * panels.normal[j]
    return Wake(new, wake.gamma, wake.beta), int(inside.sum())


@njit(cache=True, error_model="numpy")
def _in_bounding_box(pos, nodes):
    """Indices of the points inside the nodes' axis-aligned bounding box (closed)."""
    lox = hix = nodes[0, 0]
    loy = hiy = nodes[0, 1]
    for k in range(1, nodes.shape[0]):
        lox = min(lox, nodes[k, 0])
        hix = max(hix, nodes[k, 0])
        loy = min(loy, nodes[k, 1])
        hiy = max(hiy, nodes[k, 1])
    out = np.empty(pos.shape[0], dtype=np.int64)
    n = 0
    for i in range(pos.shape[0]):
        if lox <= pos[i, 0] <= hix and loy <= pos[i, 1] <= hiy:
            out[n] = i
            n += 1
    return out[:n]


def fluid_impulse(panels: Panels, sol: Instant, wake: Wake, rho: float,
                  backend: str = "numba") -> np.ndarray:
    """Impulse of the fluid per unit span [kg m/s per m], inertial frame: the body's part in
    Lamb's potential form, -rho (closed integral of phi n ds) (Lamb, *Hydrodynamics*, 1932,
    art. 119) plus, for a lifting body, its bound circulation at the trailing edge where the
    potential jumps, rho Gamma_k (y_TE, -x_TE); and the vortex impulse rho Gamma_j (y_j, -x_j)
    of the wake panel and the shed vortices (Saffman, *Vortex Dynamics*, 1992, 3.2).

    The potential form equals the vortex-sheet form rho (closed integral of x cross (n cross
    q) ds) by parts, but it integrates the bounded potential instead of the velocity, which is
    singular at a sharp trailing edge without a Kutta condition: against the exact impulse of
    Joukowski and Karman-Trefftz sections (studies/validation/conformal.py) it converges at
    order ~1.2-1.6 in N where the velocity form did not converge (docs/validation.md)."""
    gb = sol.gamma_bound
    if sol.delta > 0.0:
        a, b = sol.wake_panel
        wm, wg = 0.5 * (a + b), sol.wake_panel_circulation
    else:
        wm, wg = np.zeros(2), 0.0
    if backend != "numpy":
        px, py = impulse_sums(panels.normal, sol.phi, panels.length,
                                 np.ascontiguousarray(wake.pos), wake.gamma, wm[0], wm[1], wg,
                                 sol.te[0], sol.te[1], gb)
        return rho * np.array([px, py])
    p = -np.sum(sol.phi[:, None] * panels.normal * panels.length[:, None], axis=0)
    p += gb * np.array([sol.te[1], -sol.te[0]])
    if wake.m:
        p += np.array([np.sum(wake.gamma * wake.pos[:, 1]), -np.sum(wake.gamma * wake.pos[:, 0])])
    p += wg * np.array([wm[1], -wm[0]])
    return rho * p


@njit(cache=True, error_model="numpy")
def impulse_sums(normal, phi, length, pos, gamma, wmx, wmy, wg, tex, tey, gb):
    """fluid_impulse / rho in one pass (the same sums)."""
    px = 0.0
    py = 0.0
    for i in range(normal.shape[0]):
        px -= phi[i] * normal[i, 0] * length[i]
        py -= phi[i] * normal[i, 1] * length[i]
    px += gb * tey
    py -= gb * tex
    for j in range(gamma.shape[0]):
        px += gamma[j] * pos[j, 1]
        py -= gamma[j] * pos[j, 0]
    return px + wg * wmy, py - wg * wmx


def amalgamate(wake: Wake, center: np.ndarray, d_far: float, frac: float,
               parity: int = 0, backend: str = "numba", keep: int = 0) -> tuple[Wake, int]:
    """Far-wake amalgamation (compiled; :func:`amalgamate_np` is the reference and documents
    the rule). The first ``keep`` vortices (the ambient ones, which head the wake) are never
    merged: the rule runs on the shed vortices after them."""
    if keep > 0:
        head = Wake(wake.pos[:keep], wake.gamma[:keep], wake.beta[:keep])
        tail, n = amalgamate(Wake(wake.pos[keep:], wake.gamma[keep:], wake.beta[keep:]),
                             center, d_far, frac, parity, backend)
        if n == 0:
            return wake, 0
        return Wake(np.vstack([head.pos, tail.pos]), np.concatenate([head.gamma, tail.gamma]),
                    np.concatenate([head.beta, tail.beta])), n
    if backend == "numpy" or wake.m < 2:
        return amalgamate_np(wake, center, d_far, frac, parity)
    pos, gam, beta, n = amalgamate_kernel(np.ascontiguousarray(wake.pos),
                                           np.ascontiguousarray(wake.gamma),
                                           np.ascontiguousarray(wake.beta), float(center[0]),
                                           float(center[1]), float(d_far), float(frac),
                                           int(parity) % 2)
    if n == 0:
        return wake, 0
    return Wake(pos, gam, beta), int(n)


@njit(cache=True, error_model="numpy")
def amalgamate_kernel(p, g, beta, cx, cy, d_far, frac, parity):
    m = g.shape[0]
    merge = np.zeros(m, dtype=np.bool_)
    n = 0
    for j in range(parity, m - 1, 2):
        r1 = math.hypot(p[j, 0] - cx, p[j, 1] - cy)
        r2 = math.hypot(p[j + 1, 0] - cx, p[j + 1, 1] - cy)
        sep = math.hypot(p[j + 1, 0] - p[j, 0], p[j + 1, 1] - p[j, 1])
        if (r1 > d_far and r2 > d_far and g[j] * g[j + 1] > 0.0 and sep < frac * 0.5 * (r1 + r2)
                and math.isfinite(beta[j]) and math.isfinite(beta[j + 1])):
            merge[j] = True
            n += 1
    pos = np.empty((m - n, 2))
    gam = np.empty(m - n)
    bet = np.empty(m - n)
    k = 0
    j = 0
    while j < m:
        if merge[j]:
            gs = g[j] + g[j + 1]
            w1 = g[j] / gs
            w2 = g[j + 1] / gs
            pos[k, 0] = w1 * p[j, 0] + w2 * p[j + 1, 0]
            pos[k, 1] = w1 * p[j, 1] + w2 * p[j + 1, 1]
            gam[k] = gs
            bet[k] = w1 * beta[j] + w2 * beta[j + 1]
            j += 2
        else:
            pos[k, 0] = p[j, 0]
            pos[k, 1] = p[j, 1]
            gam[k] = g[j]
            bet[k] = beta[j]
            j += 1
        k += 1
    return pos, gam, bet, n


def amalgamate_np(wake: Wake, center: np.ndarray, d_far: float, frac: float,
                  parity: int = 0) -> tuple[Wake, int]:
    """Merge neighbouring shed vortices of the far wake (a controlled approximation, off by
    default): vortices j, j+1 (consecutive in shedding order, j of the given parity) are
    replaced by one of circulation Gamma_j + Gamma_j+1 at their circulation-weighted centroid
    (circulation and its first moment conserved) when both are farther than ``d_far`` from
    ``center``, have the same sign, and lie closer together than ``frac`` times their distance
    from ``center``. The potential's unwrapped angle is averaged the same way, so the surface
    potential stays continuous to first order. Returns the new wake and the number of merges."""
    m = wake.m
    if m < 2:
        return wake, 0
    p, g = wake.pos, wake.gamma
    r = np.hypot(p[:, 0] - center[0], p[:, 1] - center[1])
    j = np.arange(parity % 2, m - 1, 2)
    sep = np.hypot(*(p[j + 1] - p[j]).T)
    rr = 0.5 * (r[j] + r[j + 1])
    ok = ((r[j] > d_far) & (r[j + 1] > d_far) & (g[j] * g[j + 1] > 0) & (sep < frac * rr)
          & np.isfinite(wake.beta[j]) & np.isfinite(wake.beta[j + 1]))
    j = j[ok]
    if len(j) == 0:
        return wake, 0
    gs = g[j] + g[j + 1]
    w1, w2 = g[j] / gs, g[j + 1] / gs
    pos, gam, beta = p.copy(), g.copy(), wake.beta.copy()
    pos[j] = w1[:, None] * p[j] + w2[:, None] * p[j + 1]
    gam[j] = gs
    beta[j] = w1 * wake.beta[j] + w2 * wake.beta[j + 1]
    keep = np.ones(m, dtype=bool)
    keep[j + 1] = False
    return Wake(pos[keep], gam[keep], beta[keep]), int(len(j))
