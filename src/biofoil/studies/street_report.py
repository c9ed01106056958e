"""The street benchmark's outputs (studies.street): benchmark.csv (one row per controller and
episode), summary.json and summary.md (per controller the success rate with its Wilson 95 %
interval, the mean time of the successes, the median final distance; the configuration; the
published rates of Gunnarson et al. 2021 beside them) and benchmark.png (the tracks over the
street's initial vortices, coloured by success, and the rates as bars)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .. import __version__
from ..io import json_text
from . import batch

COLUMNS = ["controller", "episode", "success", "time_s", "final_distance_c", "note"]
# Gunnarson et al. 2021 (Nature Communications 12:7143): success rates of their swimmers
# crossing a cylinder wake at 0.8 x the free stream (their naive swimmer points at the target)
PUBLISHED = {"naive (points at the target)": 0.013, "flow-blind RL": 0.39,
             "velocity-sensing RL": 0.999}


def wilson(k: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """The Wilson score interval of k successes in n trials (Wilson 1927, J. Am. Stat. Assoc.
    22:209): (p + z^2/2n -+ z sqrt(p (1 - p) / n + z^2 / 4n^2)) / (1 + z^2 / n)."""
    if n == 0:
        return (math.nan, math.nan)
    p = k / n
    den = 1.0 + z * z / n
    mid = p + z * z / (2 * n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    lo, hi = max(0.0, (mid - half) / den), min(1.0, (mid + half) / den)
    return (min(lo, p), max(hi, p))  # p itself when round-off puts a bound past it


def records(jobs: list, out_dir: Path) -> list[tuple[str, object, dict | None]]:
    """(controller, episode, its current record or None) for every job."""
    from .street import FORMAT, episode_path

    out = []
    for c, ep, key in jobs:
        rec = batch.read_record(episode_path(out_dir, c, ep.index), FORMAT)
        out.append((c, ep, rec if rec is not None and rec.get("key") == key else None))
    return out


def rows(recs: list) -> list[dict]:
    """One benchmark.csv row per job: a finished episode's figures, a failed one's error and
    a missing one (not flown yet) with empty figures."""
    out = []
    for c, ep, rec in recs:
        row = {"controller": c, "episode": ep.index, "success": "", "time_s": "",
               "final_distance_c": "", "note": ""}
        if rec is None:
            row["note"] = "missing: not flown yet"
        elif rec.get("status") != "ok":
            row["note"] = f"failed: {rec.get('error', '')}"
        else:
            row.update({"success": bool(rec["success"]), "time_s": round(rec["time_s"], 4),
                        "final_distance_c": round(rec["final_distance_c"], 4),
                        "note": rec.get("note", "")})
        out.append(row)
    return out


def summarize(spec, recs: list, opts: dict, provenance: dict, reused: int) -> dict:
    """summary.json: per controller the episodes flown, successes, the rate with its Wilson
    95 % interval, the mean arrival time of the successes, the median final distance, the
    diverged episodes; the configuration and the published rates."""
    from dataclasses import asdict

    from .street import time_limit

    per = {}
    for name in opts["controllers"]:
        done = [r for c, _, r in recs if c == name and r is not None and r["status"] == "ok"]
        k, n = sum(bool(r["success"]) for r in done), len(done)
        n_lost = sum(r.get("end") == "diverged" and not r["success"] for r in done)
        lo, hi = wilson(k, n)
        times = [r["time_s"] for r in done if r["success"]]
        per[name] = {"episodes": n, "successes": k, "success_rate": k / n if n else None,
                     "wilson95": [lo, hi] if n else None,
                     "mean_time_success_s": float(np.mean(times)) if times else None,
                     "median_final_distance_c": float(np.median(
                         [r["final_distance_c"] for r in done])) if done else None,
                     # the closest approach (the run goes on past the target, so the final
                     # distance of a success is near the overshoot)
                     "median_closest_c": float(np.median(
                         [r["min_distance_c"] for r in done])) if done else None,
                     "diverged": sum(r.get("end") == "diverged" for r in done),
                     # the episodes the model resolved (a divergence before the arrival
                     # leaves the outcome unknown): the rate among them, beside the headline
                     "resolved": n - n_lost, "success_rate_resolved":
                         k / (n - n_lost) if n - n_lost else None,
                     "ends": {e: sum(r.get("end") == e for r in done)
                              for e in sorted({r.get("end") for r in done})}}
    failed = [{"controller": c, "episode": ep.index, "error": r.get("error", "")}
              for c, ep, r in recs if r is not None and r["status"] != "ok"]
    missing = sum(r is None for _, _, r in recs)
    eps = list(dict.fromkeys(ep for _, ep, _ in recs))
    lim = [time_limit(spec, ep) for ep in eps]
    return {"benchmark": "street", "biofoil_version": __version__, **provenance,
            "controllers": per, "episodes": opts["episodes"], "seed": opts["seed"],
            "spec": asdict(spec), "circulation": spec.circulation,
            "flow_speed": spec.flow_speed if spec.current else 0.0,
            "street_flow_speed_scale": spec.flow_speed,
            "ground_speed": spec.ground_speed(),
            "time_limit_s": [min(lim), max(lim)] if lim else None,
            "published_gunnarson_2021": PUBLISHED, "failed": failed, "missing": missing,
            "reused": reused}


def markdown(summ: dict) -> str:
    """summary.md: the rates table beside the published ones."""
    sp = summ["spec"]
    lines = ["# Street benchmark", "",
             f"{summ['episodes']} episodes per controller, seed {summ['seed']}; V = "
             f"{sp['speed']:g} m/s through the water, U = {summ['flow_speed']:g} m/s "
             f"({'current on' if sp['current'] else 'still water'}), "
             + (f"street a = {sp['spacing_c']:g} c, b = {sp['row_ratio']:g} a, Gamma = "
                f"{summ['circulation']:.3g} m^2/s" if sp["street"] else "NO street")
             + f"; start and target {sp['width_c']:g} c across, "
             f"{sp['angle_deg']:g} deg from downstream; success within {sp['success_c']:g} c.",
             "", "Diverged: the run stopped where the model failed as a street vortex passed "
             "at or along the body (the body's speed past 10 x its initial speed, or the "
             "unsteady Kutta condition without a real root; benchmark.csv's note says "
             "which); it counts as a failure unless the vehicle had arrived, and the last "
             "column leaves out the episodes lost before the arrival. The run goes on 3 c "
             "past the target, so a success's final distance is near 3 c: the closest "
             "approach is the miss distance.",
             "", "| controller | episodes | success rate | Wilson 95 % | mean time of "
             "successes | median final distance | median closest approach | diverged | "
             "rate among the resolved |", "|---|---|---|---|---|---|---|---|---|"]
    for name, r in summ["controllers"].items():
        if not r["episodes"]:
            lines.append(f"| {name} | 0 | - | - | - | - | - | - | - |")
            continue
        lo, hi = r["wilson95"]
        mt = "-" if r["mean_time_success_s"] is None else f"{r['mean_time_success_s']:.2f} s"
        lines.append(f"| {name} | {r['episodes']} | {100 * r['success_rate']:.1f} % | "
                     f"{100 * lo:.1f}-{100 * hi:.1f} % | {mt} | "
                     f"{r['median_final_distance_c']:.2f} c | {r['median_closest_c']:.2f} c | "
                     f"{r['diverged']} | "
                     f"{_pct(r['success_rate_resolved'])} of {r['resolved']} |")
    lines += ["", "Gunnarson et al. 2021 (Nature Communications 12:7143), a cylinder wake "
              "(Navier-Stokes), swimmer at 0.8 U: "
              + ", ".join(f"{k} {100 * v:g} %" for k, v in PUBLISHED.items())
              + " (docs/flow.md says how the flows differ).", ""]
    if summ["failed"] or summ["missing"]:
        lines.append(f"Not in the rates: {len(summ['failed'])} failed, {summ['missing']} "
                     "missing episodes.")
    return "\n".join(lines) + "\n"


def _pct(v) -> str:
    return "-" if v is None else f"{100 * v:.1f} %"


def write_figure(spec, recs: list, summ: dict, path: Path) -> Path:
    """benchmark.png: a panel per controller (tracks, green success, red failure; starts,
    targets and episode 0's street at t = 0) and the success rates with their Wilson
    intervals beside the published ones."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..io import save_figure
    from ..sim.ambient import street_vortices
    from .street import street_table

    names = list(summ["controllers"])
    fig, axes = plt.subplots(1, len(names) + 1, figsize=(4.2 * (len(names) + 1), 4.2),
                             constrained_layout=True)
    c = spec.chord
    eps = list(dict.fromkeys(ep for _, ep, _ in recs))
    if eps and spec.street:
        from types import SimpleNamespace

        st = street_table(spec, eps[0])
        vort = street_vortices(SimpleNamespace(
            n_per_row=st["count"], spacing=st["spacing"], row_distance=st["row_distance"],
            direction_deg=0.0, start=None, centre=st["centre"], circulation=st["circulation"],
            kind=st["kind"]))
    box = _extent(spec, eps, recs)
    for ax, name in zip(axes, names, strict=False):
        if eps and spec.street:
            ax.scatter(vort[:, 0] / c, vort[:, 1] / c, s=30, c=np.where(vort[:, 2] > 0, "tab:red",
                       "tab:blue"), alpha=0.35, zorder=1, label="street at t = 0 (episode 0)")
        for cc, ep, rec in recs:
            if cc != name:
                continue
            ax.plot(ep.start[0] / c, ep.start[1] / c, "k.", ms=3)
            ax.add_patch(plt.Circle((ep.target[0] / c, ep.target[1] / c), spec.success_c,
                                    fill=False, lw=0.5, color="0.4"))
            if rec is None or rec.get("status") != "ok" or not rec.get("track"):
                continue
            tr = rec["track"]
            ax.plot(np.asarray(tr["x"]) / c, np.asarray(tr["y"]) / c, lw=0.8,
                    color="tab:green" if rec["success"] else "tab:red", alpha=0.8, zorder=2)
        if eps:  # the episodes' region and tracks, not the whole street
            ax.set_xlim(*box[0])
            ax.set_ylim(*box[1])
        r = summ["controllers"][name]
        rate = "-" if r["success_rate"] is None else f"{100 * r['success_rate']:.0f} %"
        ax.set_title(f"{name}: {rate} of {r['episodes']}")
        ax.set_xlabel("x / c (inertial)")
        ax.set_ylabel("y / c")
        ax.set_aspect("equal", adjustable="box")
        ax.grid(alpha=0.3)
    ax = axes[-1]
    labels, vals, errs = [], [], []
    for name in names:
        r = summ["controllers"][name]
        if r["success_rate"] is None:
            continue
        lo, hi = r["wilson95"]
        labels.append(name)
        vals.append(r["success_rate"])
        errs.append((max(r["success_rate"] - lo, 0.0), max(hi - r["success_rate"], 0.0)))
    x = np.arange(len(labels))
    ax.bar(x, vals, color="tab:green", yerr=np.array(errs).T if errs else None, capsize=3)
    pub = list(PUBLISHED.items())
    xp = len(labels) + np.arange(len(pub))
    ax.bar(xp, [v for _, v in pub], color="0.6")
    ax.set_xticks(list(x) + list(xp), labels + [f"G21 {k.split(' (')[0]}" for k, _ in pub],
                  rotation=45, ha="right", fontsize=8)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success rate (Wilson 95 %)")
    ax.set_title("this benchmark vs Gunnarson 2021 (grey)")
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path


def _extent(spec, eps: list, recs: list) -> list:
    """[(x0, x1), (y0, y1)] / c around the starts, targets and tracks."""
    c = spec.chord
    xs = [p[0] for ep in eps for p in (ep.start, ep.target)]
    ys = [p[1] for ep in eps for p in (ep.start, ep.target)]
    for _, _, rec in recs:
        tr = (rec or {}).get("track") or {}
        xs += list(tr.get("x", []))
        ys += list(tr.get("y", []))
    if not xs:
        return [(-1.0, 1.0), (-1.0, 1.0)]
    pad = spec.disc_c + 1.0
    return [(min(xs) / c - pad, max(xs) / c + pad), (min(ys) / c - pad, max(ys) / c + pad)]


def _write_if_changed(path: Path, text: str) -> None:
    from ..io import write_text_atomic

    try:
        if path.read_text() == text:
            return
    except OSError:
        pass
    write_text_atomic(path, text)


def write_outputs(spec, jobs: list, out_dir: Path, opts: dict, provenance: dict | None = None,
                  reused: int = 0, figures: bool = True) -> dict:
    """benchmark.csv, summary.json, summary.md and (``figures``, or when it is missing)
    benchmark.png from the episode files there are; a file whose content would not change
    is left as it is (a resume that flies nothing writes nothing)."""
    import csv
    import io

    out_dir = Path(out_dir)
    recs = records(jobs, out_dir)
    buf = io.StringIO()
    w = csv.DictWriter(buf, COLUMNS, lineterminator="\n")
    w.writeheader()
    w.writerows(rows(recs))
    _write_if_changed(out_dir / "benchmark.csv", buf.getvalue())
    summ = summarize(spec, recs, opts, provenance or {}, reused)
    png = out_dir / "benchmark.png"
    if figures or not png.is_file():
        write_figure(spec, recs, summ, png)
    summ["figures"] = [png.name]
    stable = {k: v for k, v in summ.items() if k != "reused"}  # reused: how this run went
    _write_if_changed(out_dir / "summary.json", json_text(stable, indent=1))
    _write_if_changed(out_dir / "summary.md", markdown(summ))
    return summ
