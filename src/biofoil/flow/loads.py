"""Unsteady Bernoulli pressure on a moving body (the paper's Eq. 5) and loads by pressure
integration. Core module (numpy + numba).

Inertial frame, fluid at rest at infinity. At a surface point moving with velocity V_s (rigid
motion plus deformation), with total flow velocity Q and potential phi followed along the
point,

    Cp = -|Q|^2 / U_ref^2 + 2 (V_s . Q) / U_ref^2 - (2 / U_ref^2) dphi/dt|_s      (Eq. 5)

where V_s = V_0 + Omega x r + V_surf. dphi/dt|_s is the second-order backward difference of
the potential at the same control point over the last three steps (paper, after Eq. 5).
"""

from __future__ import annotations

import numpy as np
from numba import njit


def dphi_dt(phi_hist: list[np.ndarray], dt: float) -> np.ndarray:
    """Backward difference of the surface potential following the surface points.

    ``phi_hist`` holds the latest values last. Second order (3 phi_k - 4 phi_k-1 + phi_k-2)
    / 2 dt with three levels, first order with two, zero with one (the first instant after an
    impulsive start, where dphi/dt is an impulse).
    """
    if len(phi_hist) >= 3:
        return (3.0 * phi_hist[-1] - 4.0 * phi_hist[-2] + phi_hist[-3]) / (2.0 * dt)
    if len(phi_hist) == 2:
        return (phi_hist[-1] - phi_hist[-2]) / dt
    return np.zeros_like(phi_hist[-1])


def pressure_coefficient(q: np.ndarray, v_surface: np.ndarray, dphidt: np.ndarray,
                         u_ref: float) -> np.ndarray:
    """Cp at the control points by the paper's Eq. 5 (all vectors inertial)."""
    q2 = np.einsum("ik,ik->i", q, q)
    vq = np.einsum("ik,ik->i", v_surface, q)
    return (-q2 + 2.0 * vq - 2.0 * dphidt) / u_ref**2


def integrate_loads(cp: np.ndarray, normal: np.ndarray, length: np.ndarray, mid: np.ndarray,
                    moment_point: np.ndarray) -> tuple[float, float, float]:
    """Force and moment coefficients from Cp: c_x, c_y = -sum Cp n l / l_ref and
    c_m = sum (r x f)_z / l_ref^2, returned *per unit reference length* (multiply by l_ref,
    resp. l_ref^2, outside). Counter-clockwise moment positive."""
    f = -(cp * length)[:, None] * normal
    r = mid - moment_point
    return float(f[:, 0].sum()), float(f[:, 1].sum()), float(np.sum(r[:, 0] * f[:, 1]
                                                                     - r[:, 1] * f[:, 0]))


@njit(cache=True, error_model="numpy")
def pressure_and_loads(q, v_surface, dphidt, u_ref, normal, length, mid, mx, my):
    """:func:`pressure_coefficient` then :func:`integrate_loads` about (mx, my) in one pass
    (the same formulas, Eq. 5 and F = -sum Cp n l); returns (cp, fx, fy, m)."""
    n = q.shape[0]
    cp = np.empty(n)
    fx = 0.0
    fy = 0.0
    m = 0.0
    u2 = u_ref * u_ref
    for i in range(n):
        qx = q[i, 0]
        qy = q[i, 1]
        c = (-(qx * qx + qy * qy) + 2.0 * (v_surface[i, 0] * qx + v_surface[i, 1] * qy)
             - 2.0 * dphidt[i]) / u2
        cp[i] = c
        f0 = -c * length[i] * normal[i, 0]
        f1 = -c * length[i] * normal[i, 1]
        fx += f0
        fy += f1
        m += (mid[i, 0] - mx) * f1 - (mid[i, 1] - my) * f0
    return cp, fx, fy, m


@njit(cache=True, error_model="numpy")
def surface_integrals(v_cp, normal, length, cp, phi, mid, x0, y0, u0, v0, omega):
    """The closed integrals over the panels (midpoint rule) of sim.record's power and energy
    diagnostics in one pass, compiled: (sum cp (V . n) l, sum phi (V . n) l, sum cp
    ((V - V_rigid) . n) l), V the control points' velocity, V_rigid = (u0 - omega (y - y0),
    v0 + omega (x - x0)) the rigid motion about (x0, y0). sim.record's NumPy formulas are the
    reference (tests/unit/test_record_kernels.py)."""
    s_p = 0.0
    s_e = 0.0
    s_d = 0.0
    for i in range(length.shape[0]):
        vn = v_cp[i, 0] * normal[i, 0] + v_cp[i, 1] * normal[i, 1]
        vrx = u0 - omega * (mid[i, 1] - y0)
        vry = v0 + omega * (mid[i, 0] - x0)
        vdn = (v_cp[i, 0] - vrx) * normal[i, 0] + (v_cp[i, 1] - vry) * normal[i, 1]
        s_p += cp[i] * vn * length[i]
        s_e += phi[i] * vn * length[i]
        s_d += cp[i] * vdn * length[i]
    return s_p, s_e, s_d
