"""`biofoil demo`: the main job on embedded defaults. A short validation summary, the paper's
square navigation case with the shipped network, figures, an animated GIF of body and wake,
the NetCDF and the summary JSON, and an index.html that shows them together."""

from __future__ import annotations

import html
import json
import warnings
from pathlib import Path

import numpy as np

SQUARE = [[0.0, 0.0], [-4.896, 0.0], [-4.896, 4.896], [0.0, 4.896], [0.0, 0.0]]


def run_demo(out: Path, progress=None, quick: bool = False) -> dict:
    from ..config import parse_case
    from ..control.navigation import PaperController, Path2D, navigate
    from ..control.network import load_shipped
    from ..io import record_dataset, write_atomic_netcdf
    from ..studies.validation.cases import run_validation
    from .plotting import navigation_plots, validation_plots

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)

    def note(msg, frac):
        if progress:
            progress(msg, frac)

    note("validation (cylinder, plunge, kelvin)", 0.0)
    val = run_validation(["cylinder", "plunge", "kelvin"], quick=True)
    validation_plots(val, out)
    vrep = [r.to_dict() for r in val]
    (out / "validation.json").write_text(json.dumps(vrep, indent=1))

    note("square navigation", 0.1)
    pts = SQUARE if not quick else [[0.0, 0.0], [-2.448, 0.0], [-3.672, 1.224]]
    t_max = 30.0 if not quick else 4.0
    case = parse_case({"waypoints": {"points": pts},
                       "navigation": {"max_time_s": t_max},
                       "output": {"snapshot_times": list(np.arange(0.0, t_max, 0.4))}})
    path = Path2D(case.waypoints.points)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = navigate(case, path, PaperController(load_shipped(), 1.0, case.body.chord),
                       0.25, 1.0, t_max,
                       (lambda f: note("square navigation", 0.1 + 0.8 * f)) if progress
                       else None)
    summ = res.summary(case.body.chord)
    write_atomic_netcdf(record_dataset(res.record, case.model_dump(mode="json")),
                        out / "navigation.nc")
    (out / "summary.json").write_text(json.dumps(summ, indent=1))
    navigation_plots(res, case, out, title="paper case 2: square, shipped network")
    note("wake snapshot and animation", 0.9)
    wake_snapshot(res, case, out / "wake.png")
    animate(res, case, out / "animation.gif")
    write_index(out, vrep, summ)
    note("done", 1.0)
    return {"validation_passed": all(r["passed"] for r in vrep), "navigation": summ,
            "output": str(out)}


def wake_snapshot(res, case, path: Path) -> Path:
    from .plotting import _plt

    plt = _plt()
    c = case.body.chord
    t, nodes, wake = res.record.snapshots[-1]
    fig, ax = plt.subplots(figsize=(7, 6))
    pp = res.path.point(np.linspace(0, res.path.length, 400)) / c
    ax.plot(pp[:, 0], pp[:, 1], "k--", lw=0.8)
    if len(wake):
        ax.scatter(wake[:, 0] / c, wake[:, 1] / c, s=3, c=np.sign(wake[:, 2]), cmap="coolwarm",
                   vmin=-1, vmax=1)
    ax.fill(nodes[:, 0] / c, nodes[:, 1] / c, fc="tab:blue", ec="navy")
    ax.set(aspect="equal", xlabel="x / c", ylabel="y / c",
           title=f"shed wake at t = {t:.2f} s (red CCW, blue CW)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def animate(res, case, path: Path, max_frames: int = 80) -> Path:
    """Animated GIF of body and wake from the snapshots (matplotlib + Pillow)."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    from .plotting import _plt

    plt = _plt()
    c = case.body.chord
    snaps = res.record.snapshots
    if len(snaps) > max_frames:
        idx = np.linspace(0, len(snaps) - 1, max_frames).round().astype(int)
        snaps = [snaps[i] for i in idx]
    pp = res.path.point(np.linspace(0, res.path.length, 400)) / c
    allx = np.concatenate([s[1][:, 0] for s in snaps] + [pp[:, 0] * c]) / c
    ally = np.concatenate([s[1][:, 1] for s in snaps] + [pp[:, 1] * c]) / c
    fig, ax = plt.subplots(figsize=(6, 5.5))

    def frame(i):
        ax.clear()
        t, nodes, wake = snaps[i]
        ax.plot(pp[:, 0], pp[:, 1], "k--", lw=0.8)
        if len(wake):
            ax.scatter(wake[:, 0] / c, wake[:, 1] / c, s=2, c=np.sign(wake[:, 2]),
                       cmap="coolwarm", vmin=-1, vmax=1)
        ax.fill(nodes[:, 0] / c, nodes[:, 1] / c, fc="tab:blue", ec="navy")
        ax.set(xlim=(allx.min() - 1, allx.max() + 1), ylim=(ally.min() - 1, ally.max() + 1),
               aspect="equal", title=f"t = {t:.1f} s")
        return []

    anim = FuncAnimation(fig, frame, frames=len(snaps), blit=False)
    anim.save(path, writer=PillowWriter(fps=8))
    plt.close(fig)
    return path


def write_index(out: Path, vrep: list[dict], summ: dict) -> Path:
    rows = []
    for case in vrep:
        for c in case["checks"]:
            tag = ("pass" if c["passed"] else "FAIL") if c.get("gating", True) else "info"
            rows.append(f"<tr><td>{html.escape(case['name'])}</td><td>"
                        f"{html.escape(c['quantity'])}</td><td>{c['measured']:.5g}</td><td>"
                        f"{c['reference']:.5g}</td><td>{c['deviation']:+.3g}</td><td>"
                        f"{c['tolerance']:.3g}</td><td>{tag}</td></tr>")
    nav = "".join(f"<tr><td>{html.escape(k)}</td><td>{v}</td></tr>" for k, v in summ.items())
    figs = [f for f in ("trajectory.png", "error.png", "wake.png", "animation.gif",
                        "cylinder.png", "plunge.png") if (out / f).exists()]
    imgs = "".join(f'<figure><img src="{f}" width="480"><figcaption>{f}</figcaption></figure>'
                   for f in figs)
    page = f"""<!doctype html><html><head><meta charset="utf-8"><title>biofoil demo</title>
<style>body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse}}
td,th{{border:1px solid #ccc;padding:3px 8px}}figure{{display:inline-block;margin:8px}}</style>
</head><body><h1>biofoil demo</h1>
<p>The paper's square navigation case (case 2) with the shipped network, and a short
validation summary. Data: <a href="navigation.nc">navigation.nc</a>,
<a href="summary.json">summary.json</a>, <a href="validation.json">validation.json</a>.</p>
<h2>Navigation</h2><table>{nav}</table>
<h2>Figures</h2>{imgs}
<h2>Validation (quick resolution)</h2><table><tr><th>case</th><th>quantity</th>
<th>measured</th><th>reference</th><th>deviation</th><th>tolerance</th><th></th></tr>
{''.join(rows)}</table></body></html>"""
    p = out / "index.html"
    p.write_text(page)
    return p
