"""Far field of the body's panels on distant points: the body's multipole expansion beyond
FAR_RADIUS body radii and each panel's own expansion beyond PANEL_FAR of its lengths (the
wake-on-body's counterpart, body-on-wake, is the step's largest cost). Error bounds below;
measured by tests/unit/test_singularities.py and ``biofoil bench``.

Core module: numpy + numba.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .singularities import TWO_PI, panel_uv, panels_velocity_np

# --------------------------------------------------------------------------------------------
# Panels acting on distant points: multipole expansion of the whole body (issue [speed])
# --------------------------------------------------------------------------------------------
# With q_j = sigma_j - i gamma_j the complex velocity w = u - i v of the panels is
#     w(z) = sum_j q_j / 2pi  int_j ds / (z - z'),
# and for |z - z_c| > R = max |z' - z_c| (z_c the node centroid),
#     1 / (z - z') = sum_k (z' - z_c)^k / (z - z_c)^(k+1),
# so w(z) = sum_{k<p} a_k / (z - z_c)^(k+1) with the exact panel moments
#     a_k = sum_j q_j l_j / (2 pi (b_j - a_j)) [(b_j - z_c)^(k+1) - (a_j - z_c)^(k+1)] / (k+1)
# (Greengard & Rokhlin 1987, the 2-D multipole expansion). The truncation error is at most
#     sum_j |q_j| l_j / 2pi  (R / r)^p / (r - R),   r = |z - z_c|,
# i.e. (1 / 1.5)^48 = 3.5e-9 of the monopole scale for r >= FAR_RADIUS R at FAR_ORDER = 48
# terms; a point at r takes p = 48 ln 1.5 / ln(r / R) terms for the same bound (measured
# on NACA 0012, 40 panels: 1.0e-10 of the largest velocity on r = 1.5 R). Points nearer than
# FAR_RADIUS R are summed panel by panel (below).
FAR_RADIUS = 1.5
FAR_ORDER = 48
# Nearer points: panels farther than PANEL_FAR lengths from the point use their own
# five-term expansion (truncation (l / 2 |zeta|)^10 / 11 relative: 1.4e-11 at 6 l), the
# others the exact integrals.
PANEL_FAR = 6.0


@njit(cache=True, error_model="numpy")
def _panels_velocity_far_kernel(nodes, sigma, gamma, points, far_radius, order, out):
    n = nodes.shape[0] - 1
    zc = 0.0 + 0.0j
    for j in range(n):
        zc += nodes[j, 0] + 1j * nodes[j, 1]
    zc /= n
    R = 0.0
    for j in range(n):
        R = max(R, abs(nodes[j, 0] + 1j * nodes[j, 1] - zc))
    a = np.zeros(order, dtype=np.complex128)
    for j in range(n):
        za = nodes[j, 0] + 1j * nodes[j, 1] - zc
        zb = nodes[j + 1, 0] + 1j * nodes[j + 1, 1] - zc
        dz = zb - za
        f = (sigma[j] - 1j * gamma[j]) * abs(dz) / (TWO_PI * dz)
        pa = za
        pb = zb
        for k in range(order):
            a[k] += f * (pb - pa) / (k + 1)
            pa *= za
            pb *= zb
    # the same bound (R / r)^p as at r_far with p terms: fewer terms farther out; p terms
    # suffice beyond r2_min[p] = (R far_radius^(order / p))^2
    r2_min = np.empty(order + 1)
    for p in range(1, order + 1):
        r2_min[p] = (R * far_radius ** (order / p)) ** 2
    r2_far = r2_min[order]
    for i in range(points.shape[0]):
        px = points[i, 0]
        py = points[i, 1]
        zr = px - zc.real
        zi = py - zc.imag
        d2 = zr * zr + zi * zi
        if d2 >= r2_far:
            p = order
            while p > 1 and d2 >= r2_min[p - 1]:
                p -= 1
            k = 1.0 / d2
            inv = zr * k - 1j * (zi * k)
            w = a[p - 1]
            for k in range(p - 2, -1, -1):
                w = w * inv + a[k]
            w *= inv
            out[i, 0] = w.real
            out[i, 1] = -w.imag
            continue
        u = 0.0
        v = 0.0
        wx = 0.0 + 0.0j
        for j in range(n):
            ax = nodes[j, 0]
            ay = nodes[j, 1]
            dx = nodes[j + 1, 0] - ax
            dy = nodes[j + 1, 1] - ay
            l2 = dx * dx + dy * dy
            zr = px - ax - 0.5 * dx
            zi = py - ay - 0.5 * dy
            d2 = zr * zr + zi * zi
            if d2 >= PANEL_FAR * PANEL_FAR * l2:
                # this panel's own expansion about its centre (odd moments vanish):
                # int ds / (zeta - s e) = l/zeta + e^2 l^3 / (12 zeta^3) + e^4 l^5 / (80 zeta^5)
                #   + e^6 l^7 / (448 zeta^7) + e^8 l^9 / (2304 zeta^9), e = (dx + i dy) / l
                k = 1.0 / d2
                inv = zr * k - 1j * (zi * k)
                l = math.sqrt(l2)
                e2 = (dx + 1j * dy) * (dx + 1j * dy) * inv * inv
                ser = 1.0 + e2 * (1.0 / 12.0 + e2 * (1.0 / 80.0 + e2 * (1.0 / 448.0
                                                                        + e2 / 2304.0)))
                wx += (sigma[j] - 1j * gamma[j]) * l * inv * ser
                continue
            du, dv = panel_uv(px, py, ax, ay, nodes[j + 1, 0], nodes[j + 1, 1], sigma[j],
                              gamma[j])
            u += du
            v += dv
        out[i, 0] = (u + wx.real) / TWO_PI
        out[i, 1] = (v - wx.imag) / TWO_PI


def panels_velocity_far(nodes, sigma, gamma, points, far_radius: float = FAR_RADIUS,
                        order: int = FAR_ORDER, backend: str = "numba"):
    """:func:`panels_velocity` with the body's multipole expansion for points beyond
    ``far_radius`` times the body radius (error bound above; measured in tests and
    `biofoil bench`). Serial; the NumPy reference is :func:`panels_velocity_np`."""
    if not far_radius > 1.0 or order < 1:
        raise ValueError(f"far_radius must be > 1 and order >= 1, got {far_radius}, {order}")
    if backend == "numpy":
        return panels_velocity_np(nodes, np.asarray(sigma, float), np.asarray(gamma, float),
                                  points)
    out = np.empty((len(points), 2))
    if len(points):
        _panels_velocity_far_kernel(np.ascontiguousarray(nodes), np.ascontiguousarray(sigma, float),
                                    np.ascontiguousarray(gamma, float),
                                    np.ascontiguousarray(points), float(far_radius), int(order),
                                    out)
    return out
