"""The unsteady Kutta condition's two forms (the paper's Eq. 2), for flow.panel.

Unsteady Kutta condition (Eq. 2), equal pressure on the two trailing-edge panels. With our
ordering (panel 0 on the lower surface at the TE, panel N-1 on the upper) and
counter-clockwise Gamma, the paper's Eq. 2a reads  q_0^2 - q_{N-1}^2 = -2 (Gamma_k -
Gamma_{k-1}) / dt, q the tangential velocity relative to the surface (docs/conventions.md
derives the sign; the paper's Gamma is clockwise-positive): ``kutta = None`` in
``flow.panel.solve_instant``. Eq. 5 then leaves a pressure jump across the trailing edge:
its dphi/dt is of second order, and the surface potential's jump J = phi_0 - phi_{N-1}
between the two trailing-edge control points is not Gamma_k (it is the discrete circulation
plus the half-panel integrals, and moves differently while the tail deforms: 0.2-0.5 of
max |Cp| on the paper's example). With ``kutta = (c_k, h)`` the condition is Eq. 5's own
equal pressures,

    q_0^2 - q_{N-1}^2 - (|V_0|^2 - |V_{N-1}|^2) + 2 (c_k J_k - h) / dt = 0,

J linear in gamma (the tangential velocities integrated as for flow.panel's surface
potential) and (c_k J_k - h) / dt Eq. 5's backward difference of J (the caller's history):
no jump is left (docs/method.md). Either condition is a quadratic in gamma for a given wake
panel.

:func:`terms` gives the equation's linear part, :func:`root` its root nearest the previous
step's (None if it has none), :func:`residual` what is left of it.

Core module: numpy only.
"""

from __future__ import annotations

import numpy as np

NO_KUTTA_ROOT = "unsteady Kutta condition has no real root (discriminant < 0)"


def residual(q0, qN, lin) -> float:
    """|Eq. 2| relative to its terms, for the relative tangential speeds q0, qN at the two
    trailing-edge panels and the equation's remaining (linear) part ``lin``."""
    return abs(q0**2 - qN**2 + lin) / max(q0**2 + qN**2 + abs(lin), 1e-300)


def terms(kutta, body, pan, P, gamma_prev, dt):
    """(L1, L0, wl): the Kutta equation is (q_0)^2 - (q_N-1)^2 + L1 gamma + L0 + (pressure
    form) 2 c_k (ja + gamma jb) / dt with J = -wl . Q_t (module docstring)."""
    wl = pan.length.copy()
    wl[0] *= 0.5
    wl[-1] *= 0.5
    if kutta is None:
        return 2.0 * P / dt, -2.0 * gamma_prev / dt, wl
    c_k, h = kutta
    v0, vn = body.v_cp[0], body.v_cp[-1]
    return 0.0, -float(v0 @ v0 - vn @ vn) - 2.0 * h / dt, wl


def root(qa0, qb0, qaN, qbN, l1, l0, g_prev) -> float | None:
    """Root of (qa0 + g qb0)^2 - (qaN + g qbN)^2 + l1 g + l0 = 0 (Eq. 2a: l1 = 2 P / dt,
    l0 = -2 Gamma_prev / dt) nearest to the previous bound-vortex density g_prev = Gamma_prev / P
    (continuity in time; the other root is the spurious one). Stable form of the quadratic
    formula (Numerical Recipes 5.6)."""
    a2 = qb0 * qb0 - qbN * qbN
    a1 = 2.0 * (qa0 * qb0 - qaN * qbN) + l1
    a0 = qa0 * qa0 - qaN * qaN + l0
    disc = a1 * a1 - 4.0 * a2 * a0
    if disc < 0.0:
        return None
    qq = -0.5 * (a1 + np.copysign(np.sqrt(disc), a1))
    if qq == 0.0:
        return 0.0
    roots = [a0 / qq] + ([qq / a2] if a2 != 0.0 else [])
    return float(min(roots, key=lambda g: abs(g - g_prev)))
