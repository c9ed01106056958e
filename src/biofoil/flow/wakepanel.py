"""The Basu & Hancock wake-panel iteration of one instant, compiled (issue [speed]).

This is the inner double iteration of the paper's Fig. 2 (Eqs. 1-4) in one numba function:
for a trial wake panel (length Delta, angle theta) the no-penetration condition is linear in
the bound-vortex density gamma, sigma = sa + gamma sb, and the unsteady Kutta condition is a
quadratic in gamma solved exactly (``panel._kutta_root``); the panel is then re-aligned with
the relative velocity at its midpoint (Eq. 3) and re-sized to that speed times dt (Eq. 4),
Aitken-relaxed (Irons & Tuck 1969) until the relative change is below ``tol``.

Precomputation (per instant, in :func:`panel.solve_instant`): with A^-1 the inverse of the
normal-influence matrix of the source panels,

    s0 = A^-1 (V_n - F_n),   b0 = A^-1 B_n,

so a pass costs one N x N product A^-1 C_n (C the unit wake panel's velocity at the control
points), the Kutta quadratic from rows 0 and N-1 of A_t, and the N-panel + M-vortex velocity at
the panel midpoint: no allocation and no Python inside the loop.

The NumPy reference is the Python loop in :func:`panel.solve_instant` (``backend="numpy"``
selects it); tests assert both give the same instant.

Core module: numpy + numba.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .bodymatrix import panel_arrays
from .singularities import TWO_PI, blob_sum, panel_log_angle, panel_uv, unit_panel_velocities

# status codes of :func:`iterate`
CONVERGED, NOT_CONVERGED, NON_FINITE, NO_KUTTA_ROOT = 0, 1, 2, 3


@njit(cache=True, error_model="numpy")
def _wrap(a):
    """a wrapped into [-pi, pi) (numpy.remainder semantics)."""
    return a + math.pi - TWO_PI * math.floor((a + math.pi) / TWO_PI) - math.pi


@njit(cache=True, error_model="numpy")
def clamp_to_exterior(theta, bisector, half_sector, side):
    """panel._clamp_to_exterior; ``side`` NaN means no side."""
    d = _wrap(theta - bisector)
    if abs(d) <= half_sector:
        return theta
    if not math.isnan(side):
        ds = _wrap(side - bisector)
        if ds != 0.0:
            d = ds
    return bisector + math.copysign(half_sector, d)


@njit(cache=True, error_model="numpy")
def kutta_root(qa0, qb0, qaN, qbN, l1, l0, g_prev):
    """panel._kutta_root; returns (gamma, ok)."""
    a2 = qb0 * qb0 - qbN * qbN
    a1 = 2.0 * (qa0 * qb0 - qaN * qbN) + l1
    a0 = qa0 * qa0 - qaN * qaN + l0
    disc = a1 * a1 - 4.0 * a2 * a0
    if disc < 0.0:
        return 0.0, False
    qq = -0.5 * (a1 + math.copysign(math.sqrt(disc), a1))
    if qq == 0.0:
        return 0.0, True
    r1 = a0 / qq
    if a2 != 0.0:
        r2 = qq / a2
        if abs(r2 - g_prev) < abs(r1 - g_prev):
            return r2, True
    return r1, True


@njit(cache=True, error_model="numpy")
def kutta_pass(delta, theta_w, te, mid, nrm, tan, Ainv, At, Bt, s0, b0, Ft, Vt, gamma_prev,
               P, dt, Cn, Ct, c, sigma, kt, u, wl):
    """Eqs. 1-2 for the wake panel (Delta, theta): fills Cn, Ct (velocity of the unit-density
    wake panel at the control points, normal / tangential), c = A^-1 Cn and sigma; returns
    (gamma, gamma_w, ok). ``kt`` = (L1, L0, c_k, u.s0, wl.Ft, u.b0, wl.Bt) with u = At^T wl:
    the Kutta equation's terms (panel._kutta_terms; c_k = 0 for Eq. 2a)."""
    n = mid.shape[0]
    ex = math.cos(theta_w)
    ey = math.sin(theta_w)
    for i in range(n):
        L, th = panel_log_angle(mid[i, 0], mid[i, 1], te[0], te[1], ex, ey, delta)
        L /= TWO_PI
        th /= TWO_PI
        # unit vortex panel: u_l = -Theta / 2pi, v_l = L / 2pi (singularities.py)
        _, _, ux, uy = unit_panel_velocities(L, th, ex, ey)
        Cn[i] = ux * nrm[i, 0] + uy * nrm[i, 1]
        Ct[i] = ux * tan[i, 0] + uy * tan[i, 1]
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += Ainv[i, j] * Cn[j]
        c[i] = acc
    ga = gamma_prev / delta
    gb = P / delta
    # sa = s0 - ga c, sb = -b0 + gb c; q = At s + ...
    qa0 = Ft[0] - Vt[0] + ga * Ct[0]
    qaN = Ft[n - 1] - Vt[n - 1] + ga * Ct[n - 1]
    qb0 = Bt[0] - gb * Ct[0]
    qbN = Bt[n - 1] - gb * Ct[n - 1]
    for j in range(n):
        sa = s0[j] - ga * c[j]
        sb = -b0[j] + gb * c[j]
        qa0 += At[0, j] * sa
        qaN += At[n - 1, j] * sa
        qb0 += At[0, j] * sb
        qbN += At[n - 1, j] * sb
    l1 = kt[0]
    l0 = kt[1]
    if kt[2] != 0.0:
        # Eq. 5's equal pressures: J = ja + gamma jb = -wl . Q_t (panel._kutta_terms)
        uc = 0.0
        wc = 0.0
        for j in range(n):
            uc += u[j] * c[j]
            wc += wl[j] * Ct[j]
        ja = -(kt[3] - ga * uc + ga * wc + kt[4])
        jb = -(-kt[5] + gb * uc + kt[6] - gb * wc)
        l1 += 2.0 * kt[2] * jb / dt
        l0 += 2.0 * kt[2] * ja / dt
    gamma, ok = kutta_root(qa0, qb0, qaN, qbN, l1, l0, gamma_prev / P)
    for j in range(n):
        sigma[j] = s0[j] - ga * c[j] + gamma * (-b0[j] + gb * c[j])
    return gamma, (gamma_prev - gamma * P) / delta, ok


@njit(cache=True, error_model="numpy")
def _velocity_at(px, py, nodes, sigma, gamma, sx, sy, sg, core2):
    """Velocity at (px, py) of the source panels, the uniform bound vortex and the blobs."""
    n = nodes.shape[0] - 1
    u = 0.0
    v = 0.0
    for j in range(n):
        du, dv = panel_uv(px, py, nodes[j, 0], nodes[j, 1], nodes[j + 1, 0], nodes[j + 1, 1],
                          sigma[j], gamma)
        u += du
        v += dv
    bu, bv = blob_sum(px, py, sx, sy, sg, core2)
    return (u + bu) / TWO_PI, (v + bv) / TWO_PI


@njit(cache=True, error_model="numpy")
def iterate(delta, theta_w, dref, bis, half_ext, te, v_te, nodes, mid, nrm, tan, Ainv, At, Bt,
            s0, b0, Ft, Vt, sx, sy, sg, core2, gamma_prev, P, dt, tol, max_iter,
            Cn, Ct, c, sigma, kt, u, wl):
    """The wake-panel fixed-point iteration (the loop of panel.solve_instant). Fills Cn, Ct, c,
    sigma for the last pass; returns (status, iterations, delta, theta_w, gamma, gamma_w,
    last relative change)."""
    res_w = math.inf
    relax = 1.0
    r0_old = 0.0
    r1_old = 0.0
    have_old = False
    gamma = 0.0
    gamma_w = 0.0
    it = 0
    for it in range(1, max_iter + 1):
        gamma, gamma_w, ok = kutta_pass(delta, theta_w, te, mid, nrm, tan, Ainv, At, Bt, s0,
                                        b0, Ft, Vt, gamma_prev, P, dt, Cn, Ct, c, sigma, kt,
                                        u, wl)
        if not ok:
            return NO_KUTTA_ROOT, it, delta, theta_w, gamma, gamma_w, res_w
        ex = math.cos(theta_w)
        ey = math.sin(theta_w)
        qx, qy = _velocity_at(te[0] + 0.5 * delta * ex, te[1] + 0.5 * delta * ey, nodes,
                              sigma, gamma, sx, sy, sg, core2)
        wx = qx - v_te[0]
        wy = qy - v_te[1]
        d_new = math.hypot(wx, wy) * dt
        th_raw = math.atan2(wy, wx)
        th_new = clamp_to_exterior(th_raw, bis, half_ext, theta_w)
        clamped = th_new != th_raw
        r0 = (d_new - delta) / dref
        r1 = _wrap(th_new - theta_w)
        res_w = max(abs(r0), abs(r1))
        if not (math.isfinite(r0) and math.isfinite(r1)):
            return NON_FINITE, it, delta, theta_w, gamma, gamma_w, res_w
        if res_w <= tol and not clamped:
            return CONVERGED, it, delta, theta_w, gamma, gamma_w, res_w
        if have_old:
            d0 = r0 - r0_old
            d1 = r1 - r1_old
            den = d0 * d0 + d1 * d1
            if den > 0.0:
                relax = min(max(-relax * (r0_old * d0 + r1_old * d1) / den, 0.05), 1.0)
        r0_old = r0
        r1_old = r1
        have_old = True
        delta = max(delta + relax * r0 * dref, 1e-3 * dref)
        if clamped:
            theta_w = th_new
        else:
            theta_w = clamp_to_exterior(theta_w + relax * r1, bis, half_ext, math.nan)
    return NOT_CONVERGED, it, delta, theta_w, gamma, gamma_w, res_w


def workspace(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Output arrays (Cn, Ct, c, sigma) for :func:`iterate` / :func:`kutta_pass`."""
    return np.empty(n), np.empty(n), np.empty(n), np.empty(n)


@njit(cache=True, error_model="numpy")
def blob_sums(px, py, sx, sy, sg, core2):
    """2 pi times the velocity of the Krasny blobs (sx, sy, sg) at each point (px, py):
    blob_sum for every point, with the loops the other way round (the blobs
    outside, the points inside: it vectorises over the points). Each point's sums take the
    same operations in the same order (blob j ascending), so the values are blob_sum's bit
    for bit. Returns (u, v)."""
    n = px.shape[0]
    u = np.zeros(n)
    v = np.zeros(n)
    for j in range(sx.shape[0]):
        xj = sx[j]
        yj = sy[j]
        gj = sg[j]
        for i in range(n):
            dx = px[i] - xj
            dy = py[i] - yj
            w = gj / (dx * dx + dy * dy + core2)
            u[i] -= w * dy
            v[i] += w * dx
    return u, v


@njit(cache=True, error_model="numpy")
def wake_potential(sx, sy, sg, beta_prev, core2, ax, ay, r00, r01, r10, r11, path, path_w,
                   beta):
    """The free vortices' share of the potential at the centre of panel i_le
    (panel._lifting_potential): sum_j Gamma_j beta_j / 2pi at the anchor A, with beta_j the
    body-frame angle of z_j - A unwrapped against ``beta_prev`` (NaN: new, taken as is), plus
    the line integral of their velocity from A to the centre (Gauss points ``path``, weights
    ``path_w`` (G, 2) times the segment vector). Fills ``beta``; returns the sum."""
    m = sx.shape[0]
    acc = 0.0
    for j in range(m):
        dx = sx[j] - ax
        dy = sy[j] - ay
        raw = math.atan2(r01 * dx + r11 * dy, r00 * dx + r10 * dy)  # body-frame components
        bp = beta_prev[j]
        if math.isnan(bp):
            b = raw
        else:
            b = bp + _wrap(raw - bp)
        beta[j] = b
        acc += sg[j] * b
    acc /= TWO_PI
    U, V = blob_sums(path[:, 0].copy(), path[:, 1].copy(), sx, sy, sg, core2)
    for g in range(path.shape[0]):
        acc += (U[g] * path_w[g, 0] + V[g] * path_w[g, 1]) / TWO_PI
    return acc


@njit(cache=True, error_model="numpy")
def segment_angle_integral(ax, ay, bx, by, glx, glw):
    """Integral of atan2 of the points of the straight segment a -> b (Gauss-Legendre
    ``glx``, ``glw`` on [-1, 1]); panel._angle_integral for one segment about the origin."""
    dx = bx - ax
    dy = by - ay
    acc = 0.0
    for k in range(glx.shape[0]):
        s = 0.5 * (glx[k] + 1.0)
        acc += glw[k] * math.atan2(ay + s * dy, ax + s * dx)
    return 0.5 * math.sqrt(dx * dx + dy * dy) * acc


@njit(cache=True, error_model="numpy")
def surface_velocity(sigma, gamma, gamma_w, An, At, Bn, Bt, Cn, Ct, Fn, Ft, nrm, tan):
    """Normal and tangential exterior velocity at the control points and its inertial
    components: Qn = An sigma + gamma Bn + gamma_w Cn + Fn (likewise Qt), q = Qn n + Qt t."""
    n = sigma.shape[0]
    Qn = np.empty(n)
    Qt = np.empty(n)
    q = np.empty((n, 2))
    for i in range(n):
        a = gamma * Bn[i] + gamma_w * Cn[i] + Fn[i]
        b = gamma * Bt[i] + gamma_w * Ct[i] + Ft[i]
        for j in range(n):
            a += An[i, j] * sigma[j]
            b += At[i, j] * sigma[j]
        Qn[i] = a
        Qt[i] = b
        q[i, 0] = a * nrm[i, 0] + b * tan[i, 0]
        q[i, 1] = a * nrm[i, 1] + b * tan[i, 1]
    return Qn, Qt, q


@njit(cache=True, error_model="numpy")
def integrate_surface_potential(phi_c, Qt, length, i0):
    """panel._integrate_surface_potential: the potential at the panel centres from its value
    at the centre of panel ``i0``, midpoint rule on each half panel, both ways round."""
    n = Qt.shape[0]
    phi = np.empty(n)
    phi[i0] = phi_c
    for i in range(i0 + 1, n):
        phi[i] = phi[i - 1] + 0.5 * (Qt[i - 1] * length[i - 1] + Qt[i] * length[i])
    for i in range(i0 - 1, -1, -1):
        phi[i] = phi[i + 1] - 0.5 * (Qt[i + 1] * length[i + 1] + Qt[i] * length[i])
    return phi


@njit(cache=True, error_model="numpy")
def place(contour, refx, refy, theta, x0, y0, u0, v0, omega, shape_velocity):
    """model.UnsteadyFlow.place in one pass: the inertial nodes of the body-frame ``contour``
    (reference point (refx, refy) at (x0, y0), pitch ``theta``), the panels' centres, unit
    tangents, outward normals (-t_y, t_x) and lengths, and the velocity of every control
    point and of the TE node: rigid motion (u0, v0, omega) plus the body-frame node velocity
    ``shape_velocity`` (N+1, 2; an empty array for none) rotated, averaged to the centres."""
    c = math.cos(theta)
    s = math.sin(theta)
    n1 = contour.shape[0]
    n = n1 - 1
    nodes = np.empty((n1, 2))
    for k in range(n1):
        bx = contour[k, 0] - refx
        by = contour[k, 1] - refy
        nodes[k, 0] = x0 + c * bx - s * by
        nodes[k, 1] = y0 + s * bx + c * by
    mid, tan, nrm, length = panel_arrays(nodes)     # bodymatrix: Panels.from_nodes compiled
    v_cp = np.empty((n, 2))
    deform = shape_velocity.shape[0] == n1
    for k in range(n):
        mx = mid[k, 0]
        my = mid[k, 1]
        vx = u0 - omega * (my - y0)
        vy = v0 + omega * (mx - x0)
        if deform:
            sx = 0.5 * (shape_velocity[k, 0] + shape_velocity[k + 1, 0])
            sy = 0.5 * (shape_velocity[k, 1] + shape_velocity[k + 1, 1])
            vx += c * sx - s * sy
            vy += s * sx + c * sy
        v_cp[k, 0] = vx
        v_cp[k, 1] = vy
    v_te = np.empty(2)
    v_te[0] = u0 - omega * (nodes[0, 1] - y0)
    v_te[1] = v0 + omega * (nodes[0, 0] - x0)
    if deform:
        v_te[0] += c * shape_velocity[0, 0] - s * shape_velocity[0, 1]
        v_te[1] += s * shape_velocity[0, 0] + c * shape_velocity[0, 1]
    return nodes, mid, tan, nrm, length, v_cp, v_te


@njit(cache=True, error_model="numpy")
def control_point_velocities(sx, sy, sg, core2, mid, nrm, tan, v_cp):
    """Normal / tangential components at the control points of the free vortices' velocity
    (Krasny blobs, singularities.blob_velocity, by :func:`blob_sums`) and of the surface
    velocity, and the velocity scale max(|v_cp|, |F|) of the residual: (Fn, Ft, Vn, Vt,
    vscale)."""
    n = mid.shape[0]
    U, V = blob_sums(mid[:, 0].copy(), mid[:, 1].copy(), sx, sy, sg, core2)
    Fn = np.empty(n)
    Ft = np.empty(n)
    Vn = np.empty(n)
    Vt = np.empty(n)
    scale = 1e-300
    for i in range(n):
        u = U[i] / TWO_PI
        v = V[i] / TWO_PI
        Fn[i] = u * nrm[i, 0] + v * nrm[i, 1]
        Ft[i] = u * tan[i, 0] + v * tan[i, 1]
        Vn[i] = v_cp[i, 0] * nrm[i, 0] + v_cp[i, 1] * nrm[i, 1]
        Vt[i] = v_cp[i, 0] * tan[i, 0] + v_cp[i, 1] * tan[i, 1]
        scale = max(scale, abs(u), abs(v), abs(v_cp[i, 0]), abs(v_cp[i, 1]))
    return Fn, Ft, Vn, Vt, scale


@njit(cache=True, error_model="numpy")
def lifting_potential(nodes, i_le, R, le_node, anchor_b, path_b, path_w_b, phi_src, phi_bound,
                      sigma, gamma, Qt, length, sx, sy, sg, beta_prev, core2, te, delta,
                      theta_w, gamma_w, glx, glw):
    """panel._lifting_potential in one pass: the body-frame anchor, path and weights placed by
    the rotation R (body -> inertial) about the body-frame origin, the potential at the
    centre of panel i_le (panel sources and bound vortex, free vortices, wake panel), then the
    surface integration. Returns (phi, unwrapped free-vortex angles)."""
    x0 = nodes[i_le, 0] - (R[0, 0] * le_node[0] + R[0, 1] * le_node[1])
    y0 = nodes[i_le, 1] - (R[1, 0] * le_node[0] + R[1, 1] * le_node[1])
    ax = x0 + R[0, 0] * anchor_b[0] + R[0, 1] * anchor_b[1]
    ay = y0 + R[1, 0] * anchor_b[0] + R[1, 1] * anchor_b[1]
    G = path_b.shape[0]
    path = np.empty((G, 2))
    pw = np.empty((G, 2))
    for g in range(G):
        path[g, 0] = x0 + R[0, 0] * path_b[g, 0] + R[0, 1] * path_b[g, 1]
        path[g, 1] = y0 + R[1, 0] * path_b[g, 0] + R[1, 1] * path_b[g, 1]
        pw[g, 0] = R[0, 0] * path_w_b[g, 0] + R[0, 1] * path_w_b[g, 1]
        pw[g, 1] = R[1, 0] * path_w_b[g, 0] + R[1, 1] * path_w_b[g, 1]
    phi_c = gamma * phi_bound
    for j in range(sigma.shape[0]):
        phi_c += phi_src[j] * sigma[j]
    beta = np.empty(sx.shape[0])
    if sx.shape[0]:
        phi_c += wake_potential(sx, sy, sg, beta_prev, core2, ax, ay, R[0, 0], R[0, 1],
                                R[1, 0], R[1, 1], path, pw, beta)
    if gamma_w != 0.0:
        ex = math.cos(theta_w)
        ey = math.sin(theta_w)
        wx = te[0] + delta * ex
        wy = te[1] + delta * ey
        # body-frame components of te - A and w_end - A
        pa0 = R[0, 0] * (te[0] - ax) + R[1, 0] * (te[1] - ay)
        pa1 = R[0, 1] * (te[0] - ax) + R[1, 1] * (te[1] - ay)
        pb0 = R[0, 0] * (wx - ax) + R[1, 0] * (wy - ay)
        pb1 = R[0, 1] * (wx - ax) + R[1, 1] * (wy - ay)
        phi_c += gamma_w * segment_angle_integral(pa0, pa1, pb0, pb1, glx, glw) / TWO_PI
        for g in range(G):
            L, th = panel_log_angle(path[g, 0], path[g, 1], te[0], te[1], ex, ey, delta)
            _, _, ux, uy = unit_panel_velocities(L, th, ex, ey)
            u = gamma_w * ux / TWO_PI
            v = gamma_w * uy / TWO_PI
            phi_c += u * pw[g, 0] + v * pw[g, 1]
    return integrate_surface_potential(phi_c, Qt, length, i_le), beta
