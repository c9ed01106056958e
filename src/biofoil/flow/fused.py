"""The compiled instant in one call (issue [rl] item 1): after the placement, everything
:func:`panel.solve_instant` and ``sim.model.UnsteadyFlow.loads`` do on the compiled path for
a lifting body, and after the instant the shedding, convection and far-wake amalgamation of
``wake.shed_and_convect`` and ``wake.amalgamate``, each in one numba function on plain
arrays.

The equations are the compiled path's, called in the same order on the same kernels, so the
results are the same bit for bit (tests/test_fused.py runs whole cases both ways):

* the free vortices on the control points and the surface velocity there
  (``wakepanel.control_point_velocities``);
* the Kutta condition's terms (flow/kutta.py: the paper's Eq. 2a, or Eq. 5's equal
  trailing-edge pressures with J's backward difference (c_k J_k - h) / dt) and the
  precomputed s0 = A^-1 (V_n - F_n) of wakepanel.py's docstring;
* the Basu-Hancock double iteration (Eqs. 1-4, Fig. 2; ``wakepanel.iterate``);
* the exterior surface velocity, the residuals, the surface potential (after Eq. 5,
  ``wakepanel.lifting_potential``);
* Eq. 5's pressures with dphi/dt by its second-order backward difference, the force and
  moment by pressure integration (``loads.pressure_and_loads``), and for loads = "impulse"
  the fluid's impulse (Lamb art. 119; Saffman 3.2; ``wake.impulse_sums``) and F = -dP/dt by
  the same backward difference.

The matrix-vector products go through ``np.dot`` (the BLAS that NumPy's ``@`` calls in the
phase-by-phase path: the same sums in the same order). Two scalars stay with NumPy because
its arctan2 / arccos differ from libm's in the last bit on this hardware: the trailing-edge
bisector's angle and the wedge's half-sector, which the caller passes in.

Anything unusual (a free vortex inside the body, an iteration that did not converge, a
Kutta quadratic without a real root, non-finite values) returns a status other than
CONVERGED, and the caller solves the instant phase by phase instead
(``sim.model.UnsteadyFlow._solve_fused`` returns None, and ``UnsteadyFlow.solve`` runs the
phases).

Core module: numpy + numba.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import wakepanel
from .loads import pressure_and_loads
from .singularities import TWO_PI, panel_log_angle, unit_panel_velocities
from .wake import amalgamate_kernel, impulse_sums

# statuses of :func:`instant` beyond wakepanel's (CONVERGED, NOT_CONVERGED, NON_FINITE,
# NO_KUTTA_ROOT)
VORTEX_INSIDE = 4


@njit(cache=True, error_model="numpy")
def _clamp(theta, bisector, half_sector):
    """panel._clamp_to_exterior without a side, with Python's float remainder (its
    defaults.wrap_angle)."""
    d = (theta - bisector + math.pi) % TWO_PI - math.pi
    if abs(d) <= half_sector:
        return theta
    return bisector + math.copysign(half_sector, d)


@njit(cache=True, error_model="numpy")
def any_inside(pos, nodes):
    """Whether a free vortex lies inside the body (the crossing-number test of
    wake.keep_out_of_body on the points inside the nodes' bounding box)."""
    n = nodes.shape[0] - 1
    lox = hix = nodes[0, 0]
    loy = hiy = nodes[0, 1]
    for k in range(1, nodes.shape[0]):
        lox = min(lox, nodes[k, 0])
        hix = max(hix, nodes[k, 0])
        loy = min(loy, nodes[k, 1])
        hiy = max(hiy, nodes[k, 1])
    for i in range(pos.shape[0]):
        px = pos[i, 0]
        py = pos[i, 1]
        if not (lox <= px <= hix and loy <= py <= hiy):
            continue
        c = 0
        for j in range(n):
            ya = nodes[j, 1]
            yb = nodes[j + 1, 1]
            if (ya <= py) != (yb <= py):
                xint = nodes[j, 0] + (py - ya) * (nodes[j + 1, 0] - nodes[j, 0]) / (yb - ya)
                if px < xint:
                    c += 1
        if c % 2 == 1:
            return True
    return False


def backward(h1, h2, h3, n_hist, dt):
    """loads.dphi_dt of the history (h3, h2, h1) (latest first), ``n_hist`` levels of it."""
    if n_hist >= 3:
        return (3.0 * h1 - 4.0 * h2 + h3) / (2.0 * dt)
    if n_hist == 2:
        return (h1 - h2) / dt
    return np.zeros_like(h1)


backward_nb = njit(cache=True, error_model="numpy")(backward)


@njit(cache=True, error_model="numpy")
def instant(nodes, mid, tan, nrm, length, v_cp, v_te, R, x0, y0, bis, half_ext,
            Ainv, An, At, Bn, Bt, Ainv_Bn, P, i_le, le_node, anchor, path, path_w, phi_src,
            phi_bound, pos, sg, sbeta, core2, gamma_prev, dt, has_guess, g_delta, g_theta,
            tol, max_iter, c_k, h_k, glx, glw, phi1, phi2, n_phi, u_ref, qref, impulse, rho,
            imp1, imp2, n_imp):
    """One solved instant of a placed lifting body (module docstring). ``c_k`` = 0: the
    paper's Eq. 2a, else Eq. 5's equal pressures with J's history term ``h_k``; ``phi1``,
    ``phi2`` the last surface potentials (``n_phi`` of them are valid), ``imp1``, ``imp2``
    the last impulses (``impulse``: loads = "impulse"). Returns (status, sigma, gamma, q,
    phi, beta, delta, theta_w, gamma_w, iterations, res_n, (q0, qN, L1, L0, wl . Q_t) of the
    Kutta residual, res_w, cp, fx, fy, moment, P_impulse)."""
    n = mid.shape[0]
    e0 = np.zeros(0)
    e2 = np.zeros((0, 2))
    if any_inside(pos, nodes):
        return (VORTEX_INSIDE, e0, 0.0, e2, e0, e0, 0.0, 0.0, 0.0, 0, 0.0, e0, 0.0, e0, 0.0,
                0.0, 0.0, e0)
    sx = pos[:, 0].copy()
    sy = pos[:, 1].copy()
    Fn, Ft, Vn, Vt, vscale = wakepanel.control_point_velocities(sx, sy, sg, core2, mid, nrm,
                                                                tan, v_cp)
    te = nodes[0].copy()
    if has_guess:
        delta = g_delta
        theta_w = g_theta
    else:
        delta = max(math.hypot(v_te[0], v_te[1]) * dt, 1e-6 * P)
        theta_w = bis
    theta_w = _clamp(theta_w, bis, half_ext)
    dref = max(delta, 1e-12)
    # the Kutta equation's terms (kutta.terms)
    wl = length.copy()
    wl[0] *= 0.5
    wl[n - 1] *= 0.5
    if c_k == 0.0:
        L1 = 2.0 * P / dt
        L0 = -2.0 * gamma_prev / dt
    else:
        L1 = 0.0
        L0 = -(np.dot(v_cp[0], v_cp[0]) - np.dot(v_cp[n - 1], v_cp[n - 1])) - 2.0 * h_k / dt
    u = np.dot(At.T, wl)
    s0 = np.dot(Ainv, Vn - Fn)
    kt = np.array([L1, L0, c_k, np.dot(u, s0), np.dot(wl, Ft), np.dot(u, Ainv_Bn),
                   np.dot(wl, Bt)])
    Cn = np.empty(n)
    Ct = np.empty(n)
    c = np.empty(n)
    sigma = np.empty(n)
    status, it, delta, theta_w, gamma, gamma_w, res_w = wakepanel.iterate(
        delta, theta_w, dref, bis, half_ext, te, v_te, nodes, mid, nrm, tan, Ainv, At, Bt, s0,
        Ainv_Bn, Ft, Vt, sx, sy, sg, core2, gamma_prev, P, dt, tol, max_iter, Cn, Ct, c,
        sigma, kt, u, wl)
    if status != wakepanel.CONVERGED:
        return (status, e0, 0.0, e2, e0, e0, 0.0, 0.0, 0.0, 0, 0.0, e0, 0.0, e0, 0.0, 0.0,
                0.0, e0)
    Qn, Qt, q = wakepanel.surface_velocity(sigma, gamma, gamma_w, An, At, Bn, Bt, Cn, Ct, Fn,
                                           Ft, nrm, tan)
    # the Kutta residual's parts (kutta.residual, evaluated by the caller)
    kres = np.array([Qt[0] - Vt[0], Qt[n - 1] - Vt[n - 1], L1, L0, np.dot(wl, Qt)])
    res_n = np.abs(Qn - Vn).max() / vscale
    phi, beta = wakepanel.lifting_potential(
        nodes, i_le, R, le_node, anchor, path, path_w, phi_src, phi_bound, sigma, gamma, Qt,
        length, sx, sy, sg, sbeta, core2, te, delta, theta_w, gamma_w, glx, glw)
    # Eq. 5 with dphi/dt by the backward difference of the potentials (loads.dphi_dt)
    dpdt = backward_nb(phi, phi1, phi2, n_phi + 1, dt)
    cp, fx, fy, m = pressure_and_loads(q, v_cp, dpdt, u_ref, nrm, length, mid, x0, y0)
    fx = qref * fx
    fy = qref * fy
    m = qref * m
    imp = np.zeros(2)
    if impulse:
        # the fluid's impulse (wake.fluid_impulse) and F = -dP/dt (model._impulse_force)
        ex = math.cos(theta_w)
        ey = math.sin(theta_w)
        wmx = 0.5 * (te[0] + (te[0] + delta * ex))
        wmy = 0.5 * (te[1] + (te[1] + delta * ey))
        px, py = impulse_sums(nrm, phi, length, pos, sg, wmx, wmy, gamma_w * delta, te[0],
                              te[1], gamma * P)
        imp[0] = rho * px
        imp[1] = rho * py
        d = backward_nb(imp, imp1, imp2, n_imp + 1, dt)
        fx = -d[0]
        fy = -d[1]
    return (status, sigma, gamma, q, phi, beta, delta, theta_w, gamma_w, it, res_n, kres,
            res_w, cp, fx, fy, m, imp)


@njit(cache=True, error_model="numpy")
def shed_convect(pts, u, pos, g, beta, te, delta, theta_w, gamma_w, dt, amalgamate, cx, cy,
                 d_far, frac, parity):
    """wake.shed_and_convect after its two kernels, then wake.amalgamate: ``u`` (M+1, 2) is
    the body's velocity (panels_velocity_far) plus the blobs' at ``pts`` (the M free
    vortices ``pos`` and the wake panel's midpoint); the wake panel's own velocity acts on
    the earlier vortices, every point moves by dt u (Euler), the shed vortex carries the
    wake panel's circulation gamma_w delta and a NaN angle. Returns (pos, gamma, beta,
    merges)."""
    m = pos.shape[0]
    ex = math.cos(theta_w)
    ey = math.sin(theta_w)
    bx = te[0] + delta * ex
    by = te[1] + delta * ey
    dx = bx - te[0]
    dy = by - te[1]
    l = math.sqrt(dx * dx + dy * dy)
    tx = dx / l
    ty = dy / l
    new = np.empty((m + 1, 2))
    for i in range(m + 1):
        ux = u[i, 0]
        uy = u[i, 1]
        if i < m:
            # vortex_panel_velocity (singularities._vortex_panel_kernel's formulas)
            L, th = panel_log_angle(pos[i, 0], pos[i, 1], te[0], te[1], tx, ty, l)
            L /= TWO_PI
            th /= TWO_PI
            _, _, vx, vy = unit_panel_velocities(L, th, tx, ty)
            ux += gamma_w * vx
            uy += gamma_w * vy
        new[i, 0] = pts[i, 0] + dt * ux
        new[i, 1] = pts[i, 1] + dt * uy
    gam = np.empty(m + 1)
    gam[:m] = g
    gam[m] = gamma_w * delta
    bet = np.empty(m + 1)
    bet[:m] = beta
    bet[m] = np.nan
    if amalgamate and m + 1 >= 2:
        p2, g2, b2, k = amalgamate_kernel(new, gam, bet, cx, cy, d_far, frac, parity)
        if k > 0:
            return p2, g2, b2, k
    return new, gam, bet, 0
