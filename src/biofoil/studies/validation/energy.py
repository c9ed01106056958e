"""The fluid's whole kinetic energy, independently of the solver's energy bookkeeping (issue
[swim] 4): E_f = (rho / 2) (area integral of |u|^2) over the fluid outside the body (Lamb,
*Hydrodynamics*, 1932, art. 44), the velocity u the solution's own field -- source and
bound-vortex panels, the wake panel and the Krasny blobs (flow.wake.flow_velocity) -- at the
centres of a tensor-product grid: uniform cells of side h over the box holding the body and
the wake plus a margin, then cells growing geometrically (ratio ``growth``) out to ``far``
beyond the box (the midpoint rule; cells whose centre lies inside the body polygon are
dropped). Beyond that the field of a body and wake with no net circulation or source is a
dipole of moment 2 P / rho (P the fluid's impulse per span, flow.wake.fluid_impulse: the
far field of a translating cylinder, Lamb art. 68, 119), |u| = |P| / (pi rho r^2), whose
energy outside a circle of radius R is P^2 / (2 pi rho R^2) per span: the tail correction,
reported beside the sum.

Exact references (``ellipse_energy``, ``blob_pair_energy``):

* a translating and rotating ellipse (semi-axes a, b) in still fluid: E = (1/2) (m_11 u^2 +
  m_22 v^2 + m_66 omega^2), m_11 = rho pi b^2, m_22 = rho pi a^2, m_66 = rho pi (a^2 - b^2)^2
  / 8 (Lamb art. 72; Newman, *Marine Hydrodynamics*, 1977, 4.13);
* a pair of Krasny blobs +-Gamma a distance d apart (velocity Gamma (-y, x) / (2 pi (r^2 +
  delta^2)), stream function -(Gamma / 4 pi) log(r^2 + delta^2), vorticity Gamma delta^2 /
  (pi (r^2 + delta^2)^2)): E = rho (self - cross), the self energy integral of psi omega =
  Gamma^2 (2 log(delta) + 1) / (-4 pi) (closed form), the cross term by its Hankel transform,
  (Gamma^2 / 2 pi) integral of J0(k d) (k delta K1(k delta))^2 / k dk, so that E = (rho
  Gamma^2 / 2 pi) [integral of (1 - J0(k d)) (k delta K1(k delta))^2 / k dk] (the blob's
  vorticity has the Fourier transform k delta K1(k delta); -> log(d / delta) - 1/2 for d >>
  delta).

Orchestration level: numpy / scipy.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import integrate, special

from ...body.geometry import inside_polygon
from ...config import parse_case
from ...flow.singularities import blob_velocity
from ...flow.wake import Wake, flow_velocity, fluid_impulse
from ...sim.freeswim import Swimmer, run_free
from ...sim.record import deformation_power, surface_power
from ..swimmap_report import ST_BAND


def axis_cells(lo: float, hi: float, h: float, far: float, growth: float = 1.08):
    """(centres, widths) of cells covering [lo - far, hi + far]: uniform of about h over
    [lo, hi], growing by ``growth`` per cell outside it."""
    n = max(1, int(math.ceil((hi - lo) / h)))
    inner = np.linspace(lo, hi, n + 1)
    w, out = (hi - lo) / n, []
    x = 0.0
    while x < far:
        w *= growth
        x += w
        out.append(x)
    out = np.array(out)
    edges = np.concatenate([lo - out[::-1], inner, hi + out])
    return 0.5 * (edges[1:] + edges[:-1]), np.diff(edges)


def grid_energy(velocity, extent: np.ndarray, body: np.ndarray | None, rho: float, h: float,
                margin: float, far: float, growth: float = 1.08) -> dict:
    """(rho / 2) (sum of |u|^2 dA) per span over the grid of the module docstring around the
    points ``extent`` (K, 2); ``velocity(points) -> (P, 2)``; ``body`` (N+1, 2) the closed
    outline whose interior is not fluid (None: none)."""
    lo, hi = extent.min(axis=0) - margin, extent.max(axis=0) + margin
    cx, wx = axis_cells(lo[0], hi[0], h, far, growth)
    cy, wy = axis_cells(lo[1], hi[1], h, far, growth)
    X, Y = np.meshgrid(cx, cy, indexing="ij")
    A = np.outer(wx, wy).ravel()
    P = np.column_stack([X.ravel(), Y.ravel()])
    idx = np.arange(len(P)) if body is None else np.nonzero(~inside_polygon(P, body))[0]
    grid = 0.0
    for k in range(0, len(idx), 200_000):
        j = idx[k:k + 200_000]
        u = velocity(P[j])
        grid += 0.5 * rho * float(np.sum((u[:, 0] ** 2 + u[:, 1] ** 2) * A[j]))
    # inscribed circle of the outer boundary: the tail outside it bounds the rectangle's
    return {"grid": grid, "radius": float(min(hi - lo) / 2.0 + far), "cells": int(len(idx)),
            "box": (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))}


def field_energy(panels, sol, wake: Wake, core: float, rho: float, h: float,
                 margin: float, far: float, growth: float = 1.08,
                 backend: str = "numba") -> dict:
    """Kinetic energy per unit span [J/m] of the flow of one solved instant (module
    docstring): ``energy`` (grid sum plus the dipole tail), ``grid``, ``tail``, the box, the
    number of cells and the body's net source (which must vanish for a finite E_f)."""
    pts = [panels.nodes]
    if wake.m:
        pts.append(wake.pos)
    if sol.delta > 0.0:
        pts.append(np.array(sol.wake_panel))
    out = grid_energy(lambda p: flow_velocity(panels, sol, wake, core, p, backend),
                      np.vstack(pts), panels.nodes, rho, h, margin, far, growth)
    imp = fluid_impulse(panels, sol, wake, rho, backend)
    out["tail"] = float(imp @ imp) / (2.0 * math.pi * rho * out["radius"] ** 2)
    out["energy"] = out["grid"] + out["tail"]
    out["net_source"] = float(np.sum(sol.sigma * panels.length))
    return out


def ellipse_energy(a: float, b: float, u: float, v: float, omega: float, rho: float) -> float:
    """Exact kinetic energy per span of the fluid about an ellipse moving in still fluid
    (module docstring; body axes, u along the a axis, omega about the centre)."""
    m11, m22 = rho * math.pi * b * b, rho * math.pi * a * a
    m66 = rho * math.pi * (a * a - b * b) ** 2 / 8.0
    return 0.5 * (m11 * u * u + m22 * v * v + m66 * omega * omega)


def blob_pair_energy(gamma: float, d: float, delta: float, rho: float) -> float:
    """Exact kinetic energy per span of two Krasny blobs +-gamma, d apart, core delta
    (module docstring; the Hankel integral by adaptive quadrature)."""
    def f(k):
        kd = k * delta
        return (1.0 - special.j0(k * d)) * (kd * special.k1(kd)) ** 2 / k
    # (k delta K1)^2 ~ 1 - O(k^2 log k) at k -> 0 and decays like e^{-2 k delta}
    kmax = 60.0 / delta
    val, _ = integrate.quad(f, 0.0, kmax, limit=2000, points=np.linspace(0, kmax, 200)[1:-1])
    return rho * gamma * gamma / (2.0 * math.pi) * val


# --------------------------------------------------------------------------------------------
# The free swimmer's energy balance and cruise (issue [swim] 4)
# --------------------------------------------------------------------------------------------
GAIT = {"kind": "tail-beat", "frequency_hz": 1.5, "amplitude_deg": 15}
BALANCE_TOL = 0.02
# [m/s] near the cruise: 12.5 s from 0.8 m/s gave 0.784 (pressure loads, settled) and 0.982
# (impulse loads, still rising 2 % a 5 cycles)
CRUISE_START = {"pressure": 0.784, "impulse": 0.98}
GRID = {"h": 0.004, "margin": 0.1, "far": 30.0}   # [m]: h = core / 3 at the default core


def free_case(speed: float, t_end: float, n: int = 40, dt: float = 0.0025,
              core_c: float | None = None, start_cycles: float | None = None,
              loads: str | None = "pressure"):
    """The tail-beat swimmer of the checks (ittc57 drag, coupling added-mass-ab2). The energy
    balance pins loads = "pressure", so that the loads, the surface power and the deformation
    power come from the same Eq. 5 pressures (then surface power = deformation power - (F.V
    + M omega) exactly); None: the case default ("impulse" since 3cd7272)."""
    solver = {"t_end": t_end, "dt": dt}
    if loads is not None:
        solver["loads"] = loads
    if core_c is not None:
        solver["core_c"] = core_c
    gait = dict(GAIT) if start_cycles is None else {**GAIT, "start_cycles": start_cycles}
    return parse_case({"vehicle": {"coupling": "added-mass-ab2"}, "body": {"n_panels": n},
                       "initial": {"speed": speed}, "gait": gait, "drag": {"model": "ittc57"},
                       "solver": solver, "output": {"n_snapshots": 0}})


def free_balance(n: int = 40, dt: float = 0.0025, t_end: float = 1.0,
                 core_c: float | None = None, grid: dict | None = None,
                 converge: bool = False, loads: str | None = "pressure") -> dict:
    """Step the tail-beat swimmer (sim.freeswim.Swimmer; ittc57 drag, 0.8 m/s start) from the
    first instant t0 = dt to ``t_end`` and compare, over [t0, t_end] (trapezoidal in time):

    * the body: dKE_body against the integral of F.V + M omega + D.V (fluid loads and drag),
      relative to the work against drag (dKE_body itself nearly vanishes near a cruise);
    * the fluid: the integral of the surface power (sim.record.surface_power) against dE_f,
      E_f the whole fluid's energy on the grid (:func:`field_energy`, span times);
    * the whole: the deformation work (sim.record.deformation_power) against dKE_body + dE_f
      + the work against drag (-integral of D.V).

    ``converge``: E_f at t_end again at h / 2 and with the far boundary at a third."""
    case = free_case(0.8, t_end, n, dt, core_c, loads=loads)
    g = {**GRID, **(grid or {})}
    sw = Swimmer(case)
    rho, span, u_ref = sw.flow.rho, sw.span, sw.flow.u_ref
    m, inertia = sw.rigid.mass, sw.rigid.inertia
    cols = {k: [] for k in ("t", "power", "pdef", "ke", "rigid", "drag")}
    nstep = int(round(t_end / dt))
    ef, conv = {}, {}
    for i in range(nstep):
        out = sw.step()
        r, p = out.instant, out.instant.pose
        fx, fy, mom = out.extra["loads"]
        d = out.extra["drag"]
        be = sw.flow.backend
        for k, v in (("t", out.t), ("power", span * surface_power(r, rho, u_ref, be)),
                     ("pdef", deformation_power(r, rho, span, u_ref, be)),
                     ("ke", 0.5 * m * (p.u**2 + p.v**2) + 0.5 * inertia * p.omega**2),
                     ("rigid", fx * p.u + fy * p.v + mom * p.omega),
                     ("drag", d[0] * p.u + d[1] * p.v)):
            cols[k].append(v)
        if i in (0, nstep - 1):
            e = field_energy(r.panels, r.sol, out.wake, sw.flow.core, rho, g["h"], g["margin"],
                             g["far"], backend=sw.backend)
            ef[i] = (span * e["energy"], span * e["tail"], e["net_source"])
            if converge and i == nstep - 1:
                for key, gg in (("h_half", {**g, "h": g["h"] / 2}),
                                ("far_third", {**g, "far": g["far"] / 3})):
                    conv[key] = span * field_energy(r.panels, r.sol, out.wake, sw.flow.core,
                                                    rho, gg["h"], gg["margin"], gg["far"],
                                                    backend=sw.backend)["energy"]
        sw.commit(out)
    a = {k: np.asarray(v) for k, v in cols.items()}
    t = a["t"]
    d_ef = ef[nstep - 1][0] - ef[0][0]
    d_ke = float(a["ke"][-1] - a["ke"][0])
    w_drag = -float(np.trapezoid(a["drag"], t))
    w_def = float(np.trapezoid(a["pdef"], t))
    body_rate = float(np.trapezoid(a["rigid"] + a["drag"], t))
    surf = float(np.trapezoid(a["power"], t))
    out = {"n_panels": n, "dt": dt, "loads": case.solver.loads, "t0": float(t[0]),
           "t1": float(t[-1]),
           "core_c": case.solver.core_c, "E_f0": ef[0][0], "E_f1": ef[nstep - 1][0],
           "dE_f": d_ef, "int_surface_power": surf, "W_def": w_def, "dKE_body": d_ke,
           "W_drag": w_drag, "int_body_power": body_rate,
           "fluid_dev": surf / d_ef - 1.0,
           "total_dev": (w_def - (d_ke + d_ef + w_drag)) / w_def,
           "body_dev": (d_ke - body_rate) / w_drag,
           "tail_J": ef[nstep - 1][1], "net_source_m2s": ef[nstep - 1][2]}
    for key, v in conv.items():
        out[f"E_f1_{key}"] = v
    return out


def integrator_checks(res) -> None:
    """The grid integrator against exact energies (module docstring)."""
    from ...body.geometry import ellipse
    from ...body.kinematics import Pose
    from ...sim.model import UnsteadyFlow

    rho, core = 1000.0, 0.01224
    src, gam = np.array([[0.0, 0.0], [0.1, 0.0]]), np.array([0.3, -0.3])
    ex = blob_pair_energy(0.3, 0.1, core, rho)
    gr = grid_energy(lambda p: blob_velocity(src, gam, core, p), src, None, rho, core / 3,
                     0.1, 20.0)
    tail = (rho * 0.3 * 0.1) ** 2 / (2 * math.pi * rho * gr["radius"] ** 2)
    e = gr["grid"] + tail
    res.check("E_f grid integrator: Krasny-blob pair (d = 8 cores) vs exact (relative)", e, ex,
              e / ex - 1.0, 0.005, "the wake's part: blobs resolved at h = core / 3")
    a, b, n = 0.3, 0.06, 160
    U = np.array([0.7, 0.2, 0.5])  # body axes: along a, along b, about the centre
    fl = UnsteadyFlow(ellipse(n, a, b), np.array([a, 0.0]), 0.01, core, lifting=False,
                      rho=rho)
    r = fl.solve(0.01, Pose(0.0, 0.0, 0.0, *U))
    e = field_energy(r.panels, r.sol, Wake(), core, rho, 0.002, 0.1, 30.0)["energy"]
    ex = ellipse_energy(a, b, *U, rho)
    res.check(f"E_f grid energy of the panel field: ellipse b/a = 0.2, {n} panels, "
              "translating and turning, vs Lamb's exact (relative)", e, ex, e / ex - 1.0, 0.03,
              "the body's part; the panel field's excess near the surface falls as 1/N "
              "(+6.7 / +3.3 / +1.6 % at 40 / 80 / 160 panels)")


def energy_checks(res, quick: bool = False) -> None:
    """The integrator's exact cases, then the free swimmer's balances (:func:`free_balance`)
    at the default resolution and, in full, refined in dt, N and the blob core."""
    integrator_checks(res)
    if quick:
        rows = [free_balance(40, 0.0025, 0.5)]
    else:
        rows = [free_balance(40, 0.0025, 2.0, converge=True)]
        rows += [free_balance(n, dt, 1.0) for n, dt in ((40, 0.0025), (40, 0.00125),
                                                         (80, 0.0025), (80, 0.00125))]
        rows.append(free_balance(40, 0.0025, 1.0, core_c=0.01, grid={"h": 0.003}))
        rows.append(free_balance(40, 0.0025, 1.0, loads=None))  # the case default
    res.tables["energy_balance"] = rows
    r = rows[0]
    span = f"{r['n_panels']} panels, dt = {r['dt']:g} s, t = {r['t0']:.4f}..{r['t1']:.2f} s"
    res.check(f"free swim, body: dKE_body vs integral of (F.V + M omega + D.V), {span} "
              "(relative to W_drag)", r["dKE_body"], r["int_body_power"], r["body_dev"],
              BALANCE_TOL, "loads = pressure, coupling = added-mass-ab2")
    note = ("info: the Krasny-blob wake does not keep the energy the surface puts in: the "
            "gap scales with the core (prescribed plunge, 1 period: +5.6 / +9.3 / +17.6 % at "
            "core 0.01 / 0.02 / 0.04 c) and grows with time (first-order Euler convection "
            "loses 4 % of a free wake's energy per period at dt, 1.2 % at dt / 4); "
            "tables['energy_balance'] has the trend in dt, N and core")
    res.check(f"free swim, fluid: integral of surface power vs dE_f (whole field, grid), {span}"
              " (relative)", r["int_surface_power"], r["dE_f"], r["fluid_dev"], BALANCE_TOL,
              note, gating=False)
    res.check(f"free swim, whole: W_def vs dKE_body + dE_f + W_drag, {span} (relative to "
              "W_def)", r["W_def"], r["dKE_body"] + r["dE_f"] + r["W_drag"], r["total_dev"],
              BALANCE_TOL, "info: the fluid's gap above", gating=False)
    if "E_f1_h_half" in r:
        for key, what in (("h_half", "h / 2"), ("far_third", "far boundary / 3")):
            dv = (r[f"E_f1_{key}"] - r["E_f1"]) / r["dE_f"]
            res.check(f"E_f grid convergence at t = {r['t1']:.2f} s: {what} (relative to "
                      "dE_f)", r[f"E_f1_{key}"], r["E_f1"], dv, 0.005)


def cruise_checks(res, quick: bool = False) -> None:
    """A tail-beat cruise (1.5 Hz, 15 deg, ittc57): the cycle-mean speed settles (< 1 % over
    the last 5 cycles, sim.swimming), started near the cruise (CRUISE_START), with the pressure
    loads of the energy balance and, in full mode, the case default (impulse loads); both
    gated, a run without a cruise figure fails. Full: the amplitude grown over one cycle,
    12.5 s (5000 steps); quick: the gait at full amplitude from t = 0, 3.6 s."""
    lo, hi = ST_BAND
    for loads in ["pressure"] + ([] if quick else [None]):
        start = CRUISE_START[loads or "impulse"]
        case = (free_case(start, 3.6, start_cycles=0.0, loads=loads) if quick
                else free_case(start, 12.5, loads=loads))
        s = run_free(case).swimming()
        name = case.solver.loads
        res.tables[f"cruise_{name}"] = {k: v for k, v in s.items() if k != "cruise_note"}

        def fmt(key, spec, s=s):
            return "n/a" if s.get(key) is None else format(s[key], spec)

        change = s.get("cruise_change")
        note = s.get("cruise_note", "") or ("" if change is not None else "no cruise figure")
        note += "" if loads else " (the case default)"
        res.check(f"tail-beat cruise, loads = {name}, from {start:g} m/s: cycle-mean speed "
                  f"change over the last 5 cycles (U = {fmt('cruise_speed', '.4f')} m/s, St = "
                  f"{fmt('strouhal', '.3f')}, Froude efficiency "
                  f"{fmt('froude_efficiency', '.3f')}, CoT {fmt('cost_of_transport', '.3f')} "
                  f"J/(kg m), turn {fmt('turn_deg', '.1f')} deg)",
                  math.nan if change is None else change, 0.0,
                  math.nan if change is None else change, 0.01, note.strip())
        if s.get("strouhal") is not None:
            res.check(f"tail-beat cruise, loads = {name}: Strouhal number vs the efficient "
                      f"band {lo:g}-{hi:g} (Triantafyllou et al. 1993)",
                      s["strouhal"], 0.5 * (lo + hi), s["strouhal"] - 0.5 * (lo + hi),
                      0.5 * (hi - lo), "info: the gait is not tuned to the band", gating=False)
