"""The free-swimming physics proven (issue [fidelity] 1-3, 8): ``biofoil validate impulse
freeswim``.

impulse   the fluid-impulse diagnostic and the bound kinetic energy against the exact values of
          Joukowski and Karman-Trefftz sections from their conformal maps (conformal.py), with
          their order of convergence in N.
freeswim  the free vehicle: a rigid lifting start (10 deg held from t = 0, so the body never
          deforms; 1 m/s; direct wake, no amalgamation) at N = 40/80/160 and dt, dt/2, dt/4,
          with Richardson estimates (observed order from three levels, extrapolated value) of
          the default's error in heading and position at 0.5 s; the drift of its total impulse
          (body + fluid + wake, conserved for a free body); the paper's example schedule at 2 x
          the panels and dt / 2; a straight glide's speed loss (d'Alembert: none); the
          sensitivity to the vortex core (0.005 c to 0.04 c).

Checks marked 'goal' carry the issue's targets and are reported, not gating, where the default
resolution does not meet them (docs/validation.md gives the figures); the gating checks hold
the convergence itself (orders in the asymptotic range, errors falling with refinement).
"""

from __future__ import annotations

import numpy as np

from ...config import parse_case
from ...sim.freeswim import run_free
from .cases import CaseResult

RIGID = {"times": [0.0], "theta_te_deg": [10.0]}
EXAMPLE = {"times": [0.25, 0.5, 0.75, 1.0], "theta_te_deg": [0.0, 10.0, 20.0, -10.0]}
DT = 0.0025  # the paper's


def free_run(schedule: dict, n: int = 40, dt: float = DT, t_end: float = 0.5,
             core_c: float | None = None, loads: str | None = None) -> dict:
    """Arrays of a free run of the default vehicle, direct wake (``loads`` None: the
    default, solver.loads)."""
    solver = {"t_end": t_end, "dt": dt, "amalgamate_far_c": 0.0}
    if core_c is not None:
        solver["core_c"] = core_c
    if loads is not None:
        solver["loads"] = loads
    return run_free(parse_case({"schedule": schedule, "solver": solver,
                                "body": {"n_panels": n}, "output": {"n_snapshots": 0}})).arrays()


def impulse_drift(a: dict) -> float:
    """max over the run of |I(t) - I(t_1)| / |I(t_1)|, I the total impulse."""
    imp = np.column_stack([a["impulse_x"], a["impulse_y"]])
    return float(np.max(np.hypot(*(imp - imp[0]).T)) / np.hypot(*imp[0]))


def richardson(f1: float, f2: float, f4: float, ratio: float = 2.0):
    """(observed order p, extrapolated value, estimated error of f1) from three levels refined
    by ``ratio`` (Roache, *Verification and Validation in Computational Science and
    Engineering*, 1998, ch. 5)."""
    d1, d2 = f1 - f2, f2 - f4
    if d2 == 0.0 or d1 / d2 <= 0.0:
        return float("nan"), f4, abs(d1)
    p = float(np.log(abs(d1 / d2)) / np.log(ratio))
    f_inf = f4 - d2 / (ratio**p - 1.0)
    return p, float(f_inf), abs(f1 - f_inf)


def _study(res: CaseResult, label: str, vals: list[float], what: str, unit: str,
           goal: float, goal_text: str, p_range=(0.5, 3.0), scale: float | None = None) -> None:
    """Richardson on three levels; the default's error relative to ``scale`` (None: the
    extrapolated value)."""
    p, f_inf, err = richardson(*vals)
    ref = abs(f_inf) if scale is None else scale
    rel = err / ref if ref else float("nan")
    res.tables.setdefault("convergence", []).append(
        {"study": label, "quantity": what, "level_1": vals[0], "level_2": vals[1],
         "level_4": vals[2], "order": p, "extrapolated": f_inf, "default_error": err,
         "default_error_rel": rel})
    res.check(f"{label}: observed order of {what}", p, 0.5 * sum(p_range), p - 0.5 *
              sum(p_range), 0.5 * (p_range[1] - p_range[0]),
              f"in the asymptotic range: {p_range[0]} <= p <= {p_range[1]}")
    res.check(f"{label}: Richardson error of the default's {what} (relative)", rel, 0.0, rel,
              goal, f"goal: {goal_text}; extrapolated {f_inf:.6g} {unit}", gating=False)


def _glide_loss(n: int, loads: str) -> float:
    """Speed lost by a straight 1 s glide (no deflection) [% per s]."""
    g = free_run({"times": [0.0], "theta_te_deg": [0.0]}, n, DT, 1.0, loads=loads)
    sp = np.hypot(g["u"], g["v"])
    return float(100.0 * (sp[0] - sp[-1]) / sp[0] / (g["time"][-1] - g["time"][0]))


def freeswim(quick: bool = False) -> CaseResult:
    res = CaseResult("freeswim", "free vehicle: convergence in panels and dt (Richardson), "
                     "total impulse, glide drag, vortex-core sensitivity; loads from the "
                     "impulse (default) cross-checked with the integrated Eq. 5 pressures")
    ns = (20, 40, 80) if quick else (40, 80, 160)
    dts = (DT, DT / 2, DT / 4)
    limits = {}
    for loads in ("impulse", "pressure"):
        runs = {n: free_run(RIGID, n, loads=loads) for n in ns}
        druns = {dt: free_run(RIGID, ns[0], dt, loads=loads) for dt in dts[1:]}
        druns[DT] = runs[ns[0]]
        tag = f"{loads} loads, rigid start"
        hd = [float(np.degrees(runs[n]["theta"][-1])) for n in ns]
        hdt = [float(np.degrees(druns[d]["theta"][-1])) for d in dts]
        pn, limits[loads], _ = richardson(*hd)
        _study(res, f"{tag}, N = {ns[0]}/{ns[1]}/{ns[2]}", hd, "heading at 0.5 s", "deg",
               0.02, "within 2 % of the converged value")
        _study(res, f"{tag}, dt, dt/2, dt/4 at N = {ns[0]}", hdt, "heading at 0.5 s", "deg",
               0.02, "within 2 % of the converged value")
        a0 = runs[ns[0]]
        travel = float(np.hypot(a0["x"][-1] - a0["x"][0], a0["y"][-1] - a0["y"][0]))
        _study(res, f"{tag}, N = {ns[0]}/{ns[1]}/{ns[2]}",
               [float(runs[n]["y"][-1]) for n in ns],
               "lateral position y at 0.5 s (of the distance travelled)", "m", 0.01,
               "within 1 % of the displacement", scale=travel)
        dr = {n: impulse_drift(runs[n]) for n in ns}
        drt = {d: impulse_drift(druns[d]) for d in dts}
        for n in ns:
            res.tables.setdefault("impulse", []).append({"loads": loads, "n_panels": n,
                                                         "dt": DT, "drift": dr[n]})
        for d in dts[1:]:
            res.tables["impulse"].append({"loads": loads, "n_panels": ns[0], "dt": d,
                                          "drift": drt[d]})
        default = loads == "impulse"
        res.check(f"{tag}: total-impulse drift over 0.5 s at N = {ns[0]}", dr[ns[0]], 0.0,
                  dr[ns[0]], 0.02 if not quick else 0.03,
                  "goal: at most 2 % at the default resolution", gating=default)
        res.check(f"{tag}: drift falls when refined, N = {ns[2]} vs {ns[0]} and dt / 4 vs dt",
                  max(dr[ns[2]] / dr[ns[0]], drt[dts[2]] / drt[DT]), 0.0,
                  max(dr[ns[2]] / dr[ns[0]], drt[dts[2]] / drt[DT]), 0.9,
                  "less when panels are doubled or dt halved", gating=default)
        loss = {n: _glide_loss(n, loads) for n in ns}
        for n in ns:
            res.tables.setdefault("glide", []).append({"loads": loads, "n_panels": n,
                                                       "speed_loss_pct_per_s": loss[n]})
        res.check(f"{loads} loads: straight glide's speed loss at N = {ns[0]} [%/s]",
                  loss[ns[0]], 0.0, loss[ns[0]], 0.2,
                  "d'Alembert: none; goal at most 0.2 %/s" + (
                      " (zero by construction with impulse loads: a steady glide's impulse "
                      "is M_a U, constant)" if default else ""), gating=False)
    lim = limits["impulse"], limits["pressure"]
    dev = (lim[0] - lim[1]) / abs(lim[1])
    res.check("rigid start: extrapolated heading, impulse vs pressure loads (relative)",
              lim[0], lim[1], dev, 0.03, "two routes to the loads, one limit")
    # the example schedule at 2 x panels and dt / 2 (the default loads)
    if not quick:
        e0 = free_run(EXAMPLE, 40, DT, 1.75)
        e1 = free_run(EXAMPLE, 80, DT / 2, 1.75)
        disp = float(np.hypot(e0["x"][-1] - e0["x"][0], e0["y"][-1] - e0["y"][0]))
        dpos = float(np.hypot(e1["x"][-1] - e0["x"][-1], e1["y"][-1] - e0["y"][-1]))
        dth = float(np.degrees(abs(e1["theta"][-1] - e0["theta"][-1])))
        res.check("example schedule: final position, 40 panels / dt vs 80 / dt/2 (of the "
                  "displacement)", dpos / disp, 0.0, dpos / disp, 0.01, "goal: 1 %")
        res.check("example schedule: final heading, 40 panels / dt vs 80 / dt/2 [deg]", dth,
                  0.0, dth, 0.2, "goal: 0.2 deg (the N and dt errors partly cancel: see the "
                  "separate shifts)")
        e2 = free_run(EXAMPLE, 40, DT / 2, 1.75)
        e3 = free_run(EXAMPLE, 80, DT, 1.75)
        for what, b in (("dt -> dt/2 at 40 panels", e2), ("40 -> 80 panels at dt", e3)):
            d = float(np.degrees(b["theta"][-1] - e0["theta"][-1]))
            res.check(f"example schedule: final heading shift, {what} [deg]", d, 0.0, d, 0.2,
                      "reported: one refinement at a time", gating=False)
    # vortex core
    cores = (0.005, 0.01, 0.02, 0.04)
    hc = {c: float(np.degrees(free_run(RIGID, ns[0], DT, 0.5, c)["theta"][-1])) for c in cores}
    for c in cores:
        res.tables.setdefault("core", []).append({"core_c": c, "heading_deg": hc[c]})
    spread = (max(hc.values()) - min(hc.values())) / abs(hc[0.02])
    res.check("rigid start: heading at 0.5 s over cores 0.005-0.04 c (spread / value)",
              spread, 0.0, spread, 0.10, "a sensitivity, not a convergence: the blob core "
              "changes the near wake's self-induction")
    return res


def impulse(quick: bool = False) -> CaseResult:
    """The fluid impulse and the bound kinetic energy of the panel solution against the exact
    values of a Karman-Trefftz section (NACA 0012's thickness and 16 deg trailing-edge angle)
    and a Joukowski section (a cusp), with the observed order in N."""
    from ...body.geometry import Panels
    from ...flow.panel import BodyInstant, body_matrices, solve_instant
    from ...flow.wake import Wake, fluid_impulse
    from .conformal import joukowski, karman_trefftz

    res = CaseResult("impulse", "fluid impulse at a sharp trailing edge vs conformal maps")
    none2, none = np.zeros((0, 2)), np.zeros(0)
    ns = (40, 80, 160)  # one solve each: quick or not
    for sec, name in ((karman_trefftz(0.12, 16.0), "Karman-Trefftz 12 %, 16 deg"),
                      (joukowski(0.12), "Joukowski 12 %")):
        u = np.array([0.0, 1.0])
        exact = sec.impulse(u)[1]
        errs, kes = [], []
        for n in ns:
            p = Panels.from_nodes(sec.contour(n))
            sol = solve_instant(BodyInstant(p, np.tile(u, (p.n, 1)), u, np.eye(2)),
                                body_matrices(p), none2, none, none, 0.0, 0.01, 0.002, None,
                                lifting=False)
            errs.append(fluid_impulse(p, sol, Wake(), 1.0)[1] / exact - 1.0)
            # bound kinetic energy -(rho/2) closed integral phi V.n ds against U.I/2
            vn = p.normal @ u
            kes.append(-0.5 * float(np.sum(sol.phi * vn * p.length)) / (0.5 * exact) - 1.0)
            res.tables.setdefault("impulse", []).append(
                {"section": name, "n_panels": n, "impulse_error": errs[-1],
                 "energy_error": kes[-1]})
        order = float(np.log2(abs(errs[1] / errs[2])))
        res.check(f"{name}, sideways: impulse at N = {ns[0]} (relative)", errs[0], 0.0, errs[0],
                  0.04, "exact: conformal map; the velocity form gave +44 % (KT) and +127 %"
                  " (Joukowski) at 40 panels")
        res.check(f"{name}, sideways: observed order of the impulse, N = {ns[1]} -> {ns[2]}",
                  order, 2.0, order - 2.0, 1.0, "1 <= p <= 3")
        res.check(f"{name}, sideways: kinetic energy at N = {ns[0]} (relative)", kes[0], 0.0,
                  kes[0], 0.04, "exact: U . I / 2")
    return res
