"""The table of `biofoil paper`: for each figure the numbers (or statements) the paper's text
gives, quoted, beside ours from the runs of :mod:`biofoil.studies.paper`.

Each entry: ``figure``, ``quantity``, ``paper`` (a number where the paper states one, else
its statement), ``measured`` (a float; None where the run is missing), ``units``, ``agrees``
(True/False where the paper's statement is a bound, a sign or a success that the measured
value can be held to, else None), ``quote`` (the paper's words, Galls & Rediniotis) and
``source`` (where in the paper) and ``note`` (how ours was measured). Every quote is the paper's
text verbatim ("..." marks a cut; tests/test_paper.py checks them against the text)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..defaults import DATA_DIR
from . import paper as pp

Q_FIG4 = ("the cylinder was modeled with 40 panels. ... Note that the exact potential solution "
          "and the present method match very well.")
Q_FIG5 = ("The panel code used 120 panels ... Decreasing the resolution to 80 or 40 panels did "
          "not affect the solution significantly.")
Q_FIG8 = ("after a TE deflection, the vehicle will move in the opposite direction initially. "
          "... A few moments later, the force changes direction")
Q_FIG9 = ("As seen in Fig. 9, all Delta x values are narrowly concentrated around -1. ... the "
          "percentage variation of Delta x is relatively small compared to that of Delta y")
Q_CASES = ("Varying these angles in all possible combinations resulted in 154 unique test cases "
           "(the rest were discarded because of symmetry)")
Q_NET = ("The trained network could model the TE angle history with an accuracy of better than "
         "1 deg.")
Q_SSE = ("the sum-squared difference between the ANN output and the desired output for the "
         "training data. This was calculated for all of the training cases and was found to "
         "be 0.5%.")
Q_11A = ("This is for the case with R/c=16 and V/c (average during navigation) of about 1.2. "
         "The maximum position error is about 6% and the rms error for this case was 3.7%.")
Q_11B = ("larger vehicle velocities and smaller path radii increase the navigation error. For "
         "a large turning radius, the error is relatively unaffected by velocity and ranges "
         "from 2 to 9% of body length.")
Q_12S = ("For a larger sampling time (Delta T1 = 1.0 s), the navigation follows the path but the "
         "oscillations make it impractical. Decreasing the sampling time to Delta T1 = 0.25 s "
         "improves the navigation dramatically")
Q_12V = "Figure 12 also shows successful navigation for three different initial velocities."
Q_RATE = "The range of rotational speeds of the tail of the vehicle is from 0 to 240 deg/s."
Q_13 = ("The overshoot is present due to the limiting turning radius that the vehicle has, with "
        "a maximum TE deflection of ±30 deg.")
Q_14 = ("abrupt maneuvering was needed to stay on course. The tests shown in Figs. 13 and "
        "14 also show that the present method can sustain the vehicle on a straight path "
        "accurately.")


SOURCES = {"Fig. 4": "Validation of the Flow Solver (Eqs. 6-7, Fig. 4)",
           "Fig. 5": "Validation of the Flow Solver (Eq. 8, Fig. 5)",
           "Fig. 8": "Formulation of Vehicle Control via Neural Networks (Figs. 7-8)",
           "Fig. 9": "Formulation of Vehicle Control via Neural Networks (Eq. 10, Fig. 9)",
           "network": "Formulation of Vehicle Control (Fig. 10) and the navigation error study",
           "Fig. 11a": "Navigation error study (Fig. 11a)",
           "Fig. 11b": "Navigation error study (Fig. 11b)",
           "Fig. 12": "Sample navigation cases (Fig. 12)",
           "Fig. 13": "Sample navigation cases (Fig. 13)",
           "Fig. 14": "Sample navigation cases (Fig. 14)",
           "Figs. 12-14": "Sample navigation cases (Figs. 12-14)"}


def _e(figure, quantity, paper, measured, units, quote, note="", agrees=None) -> dict:
    m = None if measured is None or not np.isfinite(measured) else float(measured)
    return {"figure": figure, "quantity": quantity, "paper": paper, "measured": m,
            "units": units, "agrees": None if m is None or agrees is None else bool(agrees),
            "quote": quote, "source": SOURCES[figure], "note": note}


def _check(rec: dict | None, start: str):
    if rec is None:
        return None
    return next((c for c in rec["checks"] if c["quantity"].startswith(start)), None)


def flow_entries(figs: dict) -> list[dict]:
    """Figs. 4, 5 and 8 from their records (``figs``: figure -> record or None)."""
    out = []
    c = _check(figs.get("fig4"), "max |Cp - Cp_exact|")
    out.append(_e("Fig. 4", "max |Cp - Cp_exact| / max |Cp_exact| over the second period",
                  "match very well", c and c["measured"], "1", Q_FIG4,
                  "biofoil validate cylinder: 40 panels, Eq. 6 motion vs Eq. 7; agrees: within "
                  "the validation tolerance 0.01", c and c["measured"] <= 0.01))
    r5 = figs.get("fig5")
    ratio = None
    if r5 is not None:
        k, v = next(iter(r5["tables"]["paper_claim_coarse_vs_finest"].items()))
        ratio = v
        coarse = k.split("_")[2]
    out.append(_e("Fig. 5", "lift amplitude, coarsest / 120 panels" if r5 is None else
                  f"lift amplitude, {coarse} / 120 panels", "not significantly affected",
                  ratio, "1", Q_FIG5, "plunge h/c = 0.1 cos(2 k tau), k = 1.5; agrees: within "
                  "2 %", ratio is not None and abs(ratio - 1) <= 0.02))
    c = _check(r5, "lift amplitude 120")
    out.append(_e("Fig. 5", "lift amplitude 120 panels vs Theodorsen (relative)",
                  "(paper: Navier-Stokes of Ref. 22, not available here)",
                  c and c["deviation"], "1", Q_FIG5,
                  "our reference is Theodorsen's thin-airfoil lift, not the paper's"))
    r8 = figs.get("fig8")

    def g(k):
        return None if r8 is None else r8[k]

    out.append(_e("Fig. 8", "lowest mid-chord y, 0.25-0.6 s (tail to +20 deg over 0.25-0.5 s)",
                  "< 0 (opposite to the deflection)", g("min_y_mid_c"), "c", Q_FIG8,
                  "free vehicle, linear ramp; agrees: negative", (g("min_y_mid_c") or 0) < 0))
    out.append(_e("Fig. 8", f"centre-of-mass y at t = {pp.FIG8_T_END:g} s",
                  "> 0 (the vehicle turns toward the deflection)", g("final_y_c"), "c", Q_FIG8,
                  "agrees: positive", (g("final_y_c") or 0) > 0))
    return out


def sweep_entries(sweep_dir: Path, n_sim: int | None) -> list[dict]:
    """Fig. 9 and the network fit from the re-run sweep's cases.csv."""
    import csv

    from ..control import network

    rows = []
    f = Path(sweep_dir) / "cases.csv"
    if f.is_file():
        with f.open(newline="") as fh:
            rows = [r for r in csv.DictReader(fh) if r["status"] == "ok"]
    dx = np.array([float(r["dx_bar"]) for r in rows]) if rows else np.array([np.nan])
    dy = np.array([float(r["dy_bar"]) for r in rows]) if rows else np.array([np.nan])
    mean = float(dx.mean())
    out = [_e("Fig. 9", "mean Delta x bar (Eq. 10a)", -1.0, mean, "1", Q_FIG9,
              f"{len(rows)} table rows; agrees: within 0.1 of -1 (our reading of 'narrowly "
              "concentrated')", abs(mean + 1) <= 0.1),
           _e("Fig. 9", "range of Delta x bar: min", "near -1", float(dx.min()), "1", Q_FIG9),
           _e("Fig. 9", "range of Delta x bar: max", "near -1", float(dx.max()), "1", Q_FIG9),
           _e("Fig. 9", "std(Delta x bar) / std(Delta y bar)", "small",
              float(dx.std() / dy.std()), "1", Q_FIG9, "agrees: below 0.5",
              dx.std() / dy.std() < 0.5),
           _e("Fig. 9", "simulated schedules (mirror pairs simulated once)", 154,
              None if not rows else n_sim, "cases", Q_CASES,
              "ours: 7^3 = 343 schedules, (343 + 1) / 2 = 172 after mirror symmetry")]
    m = {}
    if len(rows) >= 10:
        X, y, _ = network.training_table(f)
        m = network.metrics(network.load_shipped(), X, y)
    shipped = DATA_DIR / "paper_sweep_cases.csv"
    with shipped.open(newline="") as fh:
        old = {r["case_id"]: float(r["dy_bar"]) for r in csv.DictReader(fh)}
    drift = [abs(float(r["dy_bar"]) - old[r["case_id"]]) for r in rows if r["case_id"] in old]
    out.append(_e("Fig. 9", "largest |Delta y bar| change, re-run sweep vs the shipped table",
                  "(ours only)", max(drift) if drift else None, "1", Q_FIG9,
                  "data/paper_sweep_cases.csv, the table the shipped network was trained on, "
                  "made by an earlier biofoil; a change means the physics moved since"))
    ms = network.metrics(network.load_shipped(), *network.training_table(shipped)[:2])
    out += [_e("network", "rms error of the shipped network on the re-run sweep", "< 1",
               m.get("rms_deg"), "deg", Q_NET, "mirror-augmented rows of the table",
               m and m["rms_deg"] < 1.0),
            _e("network", "largest error of the shipped network on the re-run sweep", "< 1",
               m.get("max_abs_deg"), "deg", Q_NET, "", m and m["max_abs_deg"] < 1.0),
            _e("network", "sum-squared error / sum-squared deviation of the targets", 0.005,
               m.get("sse_fraction"), "1", Q_SSE, "the paper does not say what its 0.5 % is "
               "normalised by; ours: sum (y_net - y)^2 / sum (y - mean y)^2"),
            _e("network", "rms error of the shipped network on its own training table", "< 1",
               ms["rms_deg"], "deg", Q_NET, "data/paper_sweep_cases.csv (mirror-augmented)",
               ms["rms_deg"] < 1.0),
            _e("network", "sum-squared error fraction on its own training table", 0.005,
               ms["sse_fraction"], "1", Q_SSE, "as above")]
    return out


def error_entries(rows: list[dict], quick: bool) -> list[dict]:
    """Fig. 11a (R/c 16, V/c 1.2) and Fig. 11b (rms over radius and speed)."""
    ok = [r for r in rows if r.get("status") == "ok"]
    a = next((r for r in ok if r["radius_c"] == 16 and abs(r["speed_c"] - 1.2) < 1e-9), None)
    arc = f"{pp.QUICK_ARC_C:g} c arc (--quick)" if quick else "20 c arc"
    out = [_e("Fig. 11a", "rms error, R/c 16, V/c 1.2", 0.037, a and a["rms_error_c"], "c",
              Q_11A, f"{arc}, shipped network, linear ramps"),
           _e("Fig. 11a", "max error, R/c 16, V/c 1.2", 0.06, a and a["max_error_c"], "c",
              Q_11A, arc),
           _e("Fig. 11a", "mean speed / c, R/c 16 (V/c 1.2 at the start)", 1.2,
              a and a["mean_speed_c"], "1/s", Q_11A, "the paper's V/c is the average")]
    if len({r["radius_c"] for r in ok}) > 1:
        rms = np.array([r["rms_error_c"] for r in ok])
        rmin, rmax = min(r["radius_c"] for r in ok), max(r["radius_c"] for r in ok)
        small = np.mean([r["rms_error_c"] for r in ok if r["radius_c"] == rmin])
        large = np.mean([r["rms_error_c"] for r in ok if r["radius_c"] == rmax])
        out += [_e("Fig. 11b", "smallest rms error over the arcs", 0.02, float(rms.min()), "c",
                   Q_11B, f"{len(ok)} arcs"),
                _e("Fig. 11b", "largest rms error over the arcs", 0.09, float(rms.max()), "c",
                   Q_11B),
                _e("Fig. 11b", f"mean rms at R/c {rmin:g} / mean rms at R/c {rmax:g}",
                   "> 1 (smaller radii, larger error)", float(small / large), "1", Q_11B,
                   "agrees: above 1", small > large)]
    return out


def navigation_entries(figs: dict[str, list[dict]]) -> list[dict]:
    """Figs. 12-14 (``figs``: figure -> its variants' records, None where missing)."""
    out = []
    recs = [r for rr in figs.values() for r in rr if r is not None]
    by = {(r["key"]["run"]["case"], r["key"]["run"]["speed"], r["key"]["run"]["sampling_s"]): r
          for r in recs}
    slow, fast = by.get(("case1_random", 1.0, 1.0)), by.get(("case1_random", 1.0, 0.25))
    out.append(_e("Fig. 12", "rms error, sampling 1.0 s / sampling 0.25 s (V = 1.0 m/s)",
                  "> 1 (1.0 s oscillates about the path)",
                  slow and fast and slow["rms_error_c"] / fast["rms_error_c"], "1", Q_12S,
                  "agrees: above 1", slow and fast and slow["rms_error_c"] >
                  fast["rms_error_c"]))
    for fig, rr in figs.items():
        for r in rr:
            if r is None:
                continue
            run = r["key"]["run"]
            what = f"V = {run['speed']:g} m/s, sampling {run['sampling_s']:g} s"
            name = fig.replace("fig", "Fig. ")
            q = Q_12V if fig == "fig12" else Q_13 if fig == "fig13" else Q_14
            out.append(_e(name, f"rms error, {what}", "(plotted only)", r["rms_error_c"], "c",
                          q, f"max {r['max_error_c']:.3f} c, final distance "
                          f"{r['final_distance_c']:.3f} c, {r['duration_s']:.2f} s"))
            cut = f"--quick: the run stops at {run['max_time_s']:g} s, before the end"
            out.append(_e(name, f"reached the end of the path (1 yes, 0 no), {what}", 1.0,
                          float(r["completed"]), "", Q_12V if fig == "fig12" else Q_14,
                          cut if run["quick"] else "",
                          None if run["quick"] else bool(r["completed"])))
    if recs:
        out.append(_e("Figs. 12-14", "largest tail rotation rate", "0 to 240",
                      max(r["max_tail_rate_deg_s"] for r in recs), "deg/s", Q_RATE,
                      "agrees: at most 240 deg/s",
                      max(r["max_tail_rate_deg_s"] for r in recs) <= 240 * (1 + 1e-9)))
        out.append(_e("Figs. 12-14", "largest |theta_TE|", 30.0,
                      max(r["max_abs_theta_te_deg"] for r in recs), "deg", Q_13,
                      "agrees: at most 30 deg",
                      max(r["max_abs_theta_te_deg"] for r in recs) <= 30 * (1 + 1e-9)))
    return out


def entries(out_dir: Path, quick: bool = False) -> list[dict]:
    """The whole table from what ``out_dir`` holds (a missing run: measured None)."""
    from . import sweep

    f = pp.folders(out_dir, quick)
    runs = pp.figure_runs(quick)
    recs = {r.run_id: pp.read_figure(f["figures"], r) for r in runs}
    flow = {r.figure: recs[r.run_id] for r in runs if not r.case}
    nav: dict[str, list] = {}
    for r in runs:
        if r.case:
            nav.setdefault(r.figure, []).append(recs[r.run_id])
    n_sim = len(sweep.plan(pp.sweep_cases(quick)).canonical)
    return (flow_entries(flow) + sweep_entries(f["sweep"], n_sim)
            + error_entries(pp.error_rows(out_dir, quick), quick) + navigation_entries(nav))
