"""`biofoil paper`'s figures and its index.html: each re-run figure beside the paper's stated
numbers and ours (the table of :mod:`biofoil.studies.paper_claims`)."""

from __future__ import annotations

import html
import os
from pathlib import Path

import numpy as np

from ..io import write_text_atomic
from .demo import sig
from .plotting import errormap_plots, pyplot, save_figure, sweep_plot

TITLES = {"Fig. 4": "Oscillating cylinder: Cp against the exact potential solution",
          "Fig. 5": "Plunging NACA 0012 (A = 0.1 c, k = 1.5): loads",
          "Fig. 8": "Transient after a trailing-edge deflection",
          "Fig. 9": "Domain of the (Delta x, Delta y) pairs of the training sweep",
          "network": "The network's fit (Fig. 10, Eq. 13)",
          "Fig. 11a": "Navigation error along an arc, R/c = 16, V/c = 1.2",
          "Fig. 11b": "rms navigation error against path radius and speed",
          "Fig. 12": "Sample navigation case 1: sampling and starting speeds",
          "Fig. 13": "Sample navigation case 2: a square",
          "Fig. 14": "Sample navigation case 3: abrupt manoeuvres",
          "Figs. 12-14": "The tail's motion in the three sample cases"}


def _ax(title, xlabel, ylabel, size=(6.5, 4)):
    fig, ax = pyplot().subplots(figsize=size)
    ax.set(title=title, xlabel=xlabel, ylabel=ylabel)
    ax.grid(alpha=0.3)
    return fig, ax


def _save(fig, ax, path: Path) -> Path:
    ax.legend(fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path, dpi=110)


def flow_figures(figs: dict, out: Path) -> dict[str, list[Path]]:
    """fig4.png, fig5.png, fig8.png from the figure records (figure -> record or None)."""
    made: dict[str, list[Path]] = {}
    r = figs.get("fig4")
    if r:
        s = r["series"]
        b = np.asarray(s["beta_deg"])
        o = np.argsort(b)
        fig, ax = _ax(f"oscillating cylinder, 40 panels, t = {s['t_s']:.5f} s", "beta [deg]",
                      "Cp")
        ax.plot(b[o], np.asarray(s["cp_exact"])[o], "k-", label="exact (Eq. 7)")
        ax.plot(b[o], np.asarray(s["cp"])[o], "o", ms=4, label="panel method")
        made["Fig. 4"] = [_save(fig, ax, out / "fig4.png")]
    r = figs.get("fig5")
    if r:
        fig, ax = _ax("plunging NACA 0012, h/c = 0.1 cos(2 k tau), k = 1.5", "t U / c", "Cy")
        for n, s in r["series"].items():
            ax.plot(s["t"], s["cy"], label=f"Cy, {n} panels")
        made["Fig. 5"] = [_save(fig, ax, out / "fig5.png")]
    r = figs.get("fig8")
    if r:
        s = r["series"]
        fig, ax = _ax("tail ramped to +20 deg over 0.25-0.5 s, free vehicle", "t [s]",
                      "lateral position / c")
        ax.plot(s["t"], s["y_mid_c"], label="mid-chord")
        ax.plot(s["t"], s["y_c"], label="centre of mass")
        ax.axhline(0.0, color="k", lw=0.6)
        ax2 = ax.twinx()
        ax2.plot(s["t"], s["theta_te_deg"], "k:", label="theta_TE [deg]")
        ax2.set_ylabel("theta_TE [deg] (dotted)")
        made["Fig. 8"] = [_save(fig, ax, out / "fig8.png")]
    return made


def navigation_figures(nav: dict[str, list], out: Path) -> dict[str, list[Path]]:
    """fig12.png ... fig14.png: path, waypoints and every variant's trajectory, in chords."""
    made = {}
    for fig_name, recs in nav.items():
        recs = [r for r in recs if r]
        if not recs:
            continue
        s0 = recs[0]["series"]
        p, w = np.asarray(s0["path_c"]), np.asarray(s0["waypoints_c"])
        span = np.ptp(p, axis=0) + 2.0
        fig, ax = _ax(f"{recs[0]['key']['run']['case']} (paper "
                      f"{fig_name.replace('fig', 'Fig. ')})", "x / c", "y / c",
                      (9, float(np.clip(9 * span[1] / span[0] + 1.2, 3.0, 8.0))))
        ax.plot(p[:, 0], p[:, 1], "k--", lw=0.8, label="path (cubic spline)")
        ax.plot(w[:, 0], w[:, 1], "k+", ms=12, mew=2, label="waypoints")
        for r in recs:
            run = r["key"]["run"]
            s = r["series"]
            ax.plot(s["x_c"], s["y_c"], lw=1.4,
                    label=f"V = {run['speed']:g} m/s, Delta T = {run['sampling_s']:g} s")
            for nodes in s["outlines_c"]:
                nodes = np.asarray(nodes)
                ax.fill(nodes[:, 0], nodes[:, 1], fc="tab:blue", ec="navy", alpha=0.4)
        ax.set_aspect("equal")
        made[fig_name.replace("fig", "Fig. ")] = [_save(fig, ax, out / f"{fig_name}.png")]
    return made


def study_figures(sweep_dir: Path, errormap_dir: Path, rows: list[dict]) -> dict[str, list]:
    """Fig. 9 (``biofoil sweep``'s figure) and Fig. 11 (``biofoil errormap``'s) in their
    folders."""
    made = {}
    if (Path(sweep_dir) / "cases.nc").is_file():
        made["Fig. 9"] = [sweep_plot(sweep_dir)]
    ok = [r for r in rows if r.get("status") == "ok"]
    if ok:
        files = errormap_plots(ok, Path(errormap_dir))
        made["Fig. 11b"] = [f for f in files if f.name == "errormap.png"]
        made["Fig. 11a"] = [f for f in files if f.name != "errormap.png"]
    return made


def _cell(v) -> str:
    if v is None:
        return "(not run)"
    return html.escape(sig(v, 4) if isinstance(v, float | int) else str(v))


def write_index(out: Path, table: list[dict], images: dict[str, list[Path]], info: dict) -> Path:
    """DIR/index.html: one section per figure, its images, its rows and the paper's words."""
    sections = []
    order = list(dict.fromkeys(e["figure"] for e in table))
    for figname in order:
        rows = [e for e in table if e["figure"] == figname]
        imgs = "".join(f'<img src="{html.escape(os.path.relpath(p, out))}" width="460" '
                       f'alt="{html.escape(p.name)}">' for p in images.get(figname, []))
        body = "".join(
            f"<tr><td>{html.escape(e['quantity'])}</td><td>{_cell(e['paper'])}</td>"
            f"<td><b>{_cell(e['measured'])}</b></td><td>{html.escape(e['units'])}</td>"
            f"<td>{'' if e['agrees'] is None else 'yes' if e['agrees'] else 'NO'}</td>"
            f"<td>{html.escape(e['note'])}</td></tr>" for e in rows)
        quotes = "".join(f"<blockquote>&ldquo;{html.escape(q)}&rdquo;</blockquote>"
                         for q in dict.fromkeys(e["quote"] for e in rows))
        sections.append(f"<h2>{html.escape(figname)}: {html.escape(TITLES.get(figname, ''))}"
                        f"</h2><div>{imgs}</div><table><tr><th>quantity</th><th>paper</th>"
                        f"<th>ours</th><th>units</th><th>agrees</th><th>note</th></tr>{body}"
                        f"</table><p class=q>The paper (Galls &amp; Rediniotis):</p>{quotes}")
    n_yes = sum(e["agrees"] is True for e in table)
    n_no = sum(e["agrees"] is False for e in table)
    settings = html.escape(", ".join(f"{k} {v}" for k, v in info.get("settings", {}).items()))
    mode = ("<b>Quick mode</b> (reduced runs: not the paper&rsquo;s resolution or lengths). "
            if info.get("quick") else "")
    version = html.escape(info.get("version", ""))
    reused = html.escape(str(info.get("reused", {})))
    page = f"""<!doctype html><html><head><meta charset="utf-8"><title>biofoil paper</title>
<style>body{{font-family:sans-serif;margin:2em;max-width:70em}}table{{border-collapse:collapse;
margin:6px 0}}td,th{{border:1px solid #ccc;padding:3px 8px;vertical-align:top}}img{{margin:4px}}
blockquote{{color:#444;font-style:italic;margin:4px 2em}}.q{{color:#555;margin:4px 0}}</style>
</head><body><h1>Galls &amp; Rediniotis, re-run by biofoil {version}</h1>
<p>{mode}Settings: {settings}. Wall time {sig(info.get('wall_s', float('nan')))} s; reused
from an earlier run: {reused}. Of the {len(table)} rows, {n_yes} agree with the paper's
statement and {n_no} do not; the others stand beside a number or a figure of the paper without
a verdict. The table is also in <a href="paper.json">paper.json</a>.</p>
{''.join(sections)}</body></html>"""
    return write_text_atomic(Path(out) / "index.html", page)
