"""Power and efficiency (issue [swim] 3-4, first part): ``biofoil validate swim``.

The NetCDF ``power`` is the rate of work of the body surface on the fluid, closed integral of
p (V . n) ds (Eq. 5 pressures, surface velocity in the frame where the fluid is at rest far
away). For a body heaving while it translates at U, that is Garrick's input power (the work
against the lift, -hdot L) less the thrust's work U T: the wake's share. Garrick (NACA Rep.
567, 1936), pure heave h = h0 cos(w t), per 1/2 rho U^3 c: input power C_P = pi (w h0 / U)^2 F,
thrust C_T = pi (w h0 / U)^2 (F^2 + G^2), Froude efficiency C_T / C_P = (F^2 + G^2) / F, with
Theodorsen's C(k) = F + i G (0.531 at k = 1.5).
"""

from __future__ import annotations

import numpy as np

from ...config import parse_case
from ...sim.simulation import run_case
from . import references as ref
from .cases import CaseResult


def heave_power(n: int, k: float = 1.5, amp_c: float = 0.1, ncyc: int = 4) -> dict:
    """Mean input power and thrust coefficients of the paper's plunge (NACA 0012, U = 1 m/s,
    c = 1 m) over the last half of ``ncyc`` periods."""
    period = np.pi / k  # c = 1, U = 1: omega = 2 k U / c
    case = parse_case({"body": {"shape": "naca0012", "n_panels": n},
                       "motion": {"kind": "plunge", "amplitude_c": amp_c, "reduced_frequency": k},
                       "solver": {"dt": period / 100, "t_end": ncyc * period}})
    rec = run_case(case)
    a, c = rec.arrays(), rec.coefficients()
    sel = a["time"] > 0.5 * ncyc * period
    q = 0.5 * case.solver.rho * case.u_ref**3 * case.body.chord
    ct = float(-c["cx"][sel].mean())  # thrust toward -x, the direction of motion
    surface = float(a["power"][sel].mean()) / q
    return {"n_panels": n, "surface_power": surface, "ct": ct, "cp_input": surface + ct,
            "efficiency": ct / (surface + ct)}


def swim(quick: bool = False) -> CaseResult:
    res = CaseResult("swim", "heave power and Froude efficiency vs Garrick (k = 1.5, h0 = "
                     "0.1 c, NACA 0012)")
    k, amp = 1.5, 0.1
    C = ref.theodorsen(k)
    F, G = float(C.real), float(C.imag)
    cp_ref = np.pi * (k * 2 * amp) ** 2 * F
    eta_ref = (F * F + G * G) / F
    rows = [heave_power(n, k, amp) for n in ((40, 80) if quick else (40, 80, 120))]
    res.tables["heave"] = rows
    best = rows[-1]
    nb = best["n_panels"]
    res.check(f"heave input power C_P, {nb} panels vs Garrick (relative)", best["cp_input"],
              cp_ref, best["cp_input"] / cp_ref - 1.0, 0.10,
              "power + U x thrust: the NetCDF power is the surface's work in the still-fluid "
              "frame")
    res.check(f"Froude efficiency, {nb} panels vs Garrick (F^2 + G^2) / F (relative)",
              best["efficiency"], eta_ref, best["efficiency"] / eta_ref - 1.0, 0.10,
              "thick section, free wake: below thin-airfoil theory as the thrust is")
    return res
