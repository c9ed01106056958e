"""The comparison of several controllers on the error map (``biofoil errormap --controllers
paper-nn,los-pid,mpc``): the side-by-side table (``comparison.csv``, ``.md``, ``.json``), its
checks against the targets, and the figure (``comparison.png``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..io import json_text


def _label(r: dict) -> str:
    return r["case"] if "case" in r else f"arc R/c={r['radius_c']:g} V/c={r['speed_c']:g}"


def comparison(rows: list[dict], target_c: float = 0.01, target_min_radius: float = 4.0,
               baseline: str = "paper-nn") -> dict:
    """The side-by-side table of a multi-controller run: one entry per arc or case with each
    controller's rms and max error [c], the best controller (lowest rms), and the checks of
    the issue's target (best rms <= ``target_c`` on every arc with R/c >=
    ``target_min_radius``; the best non-baseline controller better than ``baseline``
    everywhere)."""
    ctrls = list(dict.fromkeys(r["controller"] for r in rows))
    table: dict[str, dict] = {}
    for r in rows:
        e = table.setdefault(_label(r), {"test": _label(r), "kind": "case" if "case" in r
                                         else "arc", **({"case": r["case"]} if "case" in r
                                                        else {"radius_c": r["radius_c"],
                                                              "speed_c": r["speed_c"]})})
        e[r["controller"]] = {"rms_error_c": _num(r["rms_error_c"]),
                              "max_error_c": _num(r["max_error_c"]),
                              "completed": bool(r["completed"]), "status": r["status"]}
    entries = list(table.values())
    for e in entries:
        # a run cut off before the end of the path (completed false) is never the best
        ok = {c: e[c]["rms_error_c"] for c in ctrls
              if c in e and e[c]["status"] == "ok" and e[c]["completed"]
              and e[c]["rms_error_c"] is not None}
        e["best"] = min(ok, key=ok.get) if ok else None
    others = [c for c in ctrls if c != baseline]
    checks = {}
    arcs = [e for e in entries if e["kind"] == "arc" and e["radius_c"] >= target_min_radius]
    if arcs:
        bad = [e["test"] for e in arcs if e["best"] is None
               or e[e["best"]]["rms_error_c"] > target_c]
        checks["target_rms"] = {"target_c": target_c, "min_radius_c": target_min_radius,
                                "met": not bad, "missed": bad}
    if baseline in ctrls and others:
        per = {}
        for c in others:
            worse = [e["test"] for e in entries if c not in e or baseline not in e
                     or e[c]["rms_error_c"] is None or e[baseline]["rms_error_c"] is None
                     or not e[c]["rms_error_c"] < e[baseline]["rms_error_c"]]
            per[c] = {"better_everywhere": not worse, "not_better": worse}
        checks["better_than_" + baseline] = per
    return {"controllers": ctrls, "entries": entries, "checks": checks}


def _num(v) -> float | None:
    try:
        v = float(v)
    except (TypeError, ValueError):
        return None
    return v if np.isfinite(v) else None


def write_comparison(rows: list[dict], out_dir: Path) -> list[Path]:
    """comparison.csv, comparison.md, comparison.json and comparison.png of a
    multi-controller run (see :func:`comparison`)."""
    from ..io import write_csv_atomic, write_text_atomic


    out_dir = Path(out_dir)
    comp = comparison(rows)
    ctrls = comp["controllers"]
    files = []
    cols = ["test", "kind", "radius_c", "speed_c", "case"]
    cols += [f"{c}_{k}" for c in ctrls for k in ("rms_error_c", "max_error_c", "completed")]
    cols += ["best"]
    flat = []
    for e in comp["entries"]:
        row = {k: e.get(k, "") for k in ("test", "kind", "radius_c", "speed_c", "case")}
        for c in ctrls:
            for k in ("rms_error_c", "max_error_c", "completed"):
                row[f"{c}_{k}"] = e.get(c, {}).get(k, "")
        row["best"] = e["best"] or ""
        flat.append(row)
    files.append(write_csv_atomic(out_dir / "comparison.csv", cols, flat))
    files.append(write_text_atomic(out_dir / "comparison.json", json_text(comp, indent=1)))
    files.append(write_text_atomic(out_dir / "comparison.md", comparison_markdown(comp)))
    files.append(comparison_plot(comp, out_dir / "comparison.png"))
    return files


def comparison_markdown(comp: dict) -> str:
    """The comparison as a markdown table (rms / max error in chords; best in bold)."""
    ctrls = comp["controllers"]
    lines = ["| test | " + " | ".join(f"{c} rms / max [c]" for c in ctrls) + " | best |",
             "|---|" + "---|" * (len(ctrls) + 1)]
    for e in comp["entries"]:
        cells = []
        for c in ctrls:
            d = e.get(c)
            if d is None or d["rms_error_c"] is None:
                cells.append(d["status"] if d else "-")
                continue
            txt = f"{d['rms_error_c']:.4f} / {d['max_error_c']:.4f}"
            if not d["completed"]:
                txt += " (not completed)"
            cells.append(f"**{txt}**" if c == e["best"] else txt)
        lines.append(f"| {e['test']} | " + " | ".join(cells) + f" | {e['best'] or '-'} |")
    lines.append("")
    for name, chk in comp["checks"].items():
        if name == "target_rms":
            lines.append(f"- Target, best rms <= {chk['target_c']:g} c on every arc with R/c >= "
                         f"{chk['min_radius_c']:g}: {'met' if chk['met'] else 'missed'}"
                         + (f" (missed: {', '.join(chk['missed'])})" if chk["missed"] else ""))
        else:
            for c, d in chk.items():
                lines.append(f"- {c} better than {name.removeprefix('better_than_')} everywhere: "
                             f"{'yes' if d['better_everywhere'] else 'no'}"
                             + (f" (not on: {', '.join(d['not_better'])})"
                                if d["not_better"] else ""))
    return "\n".join(lines) + "\n"


def comparison_plot(comp: dict, path: Path) -> Path:
    """rms error against R/c per controller, one panel per speed, and the paper cases."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    ctrls = comp["controllers"]
    arcs = [e for e in comp["entries"] if e["kind"] == "arc"]
    cases = [e for e in comp["entries"] if e["kind"] == "case"]
    speeds = sorted({e["speed_c"] for e in arcs})
    n = len(speeds) + (1 if cases else 0)
    fig, axes = plt.subplots(1, max(n, 1), figsize=(4.2 * max(n, 1), 4.0), squeeze=False)
    axes = axes[0]
    for ax, v in zip(axes, speeds, strict=False):
        for c in ctrls:
            rr = sorted((e for e in arcs if e["speed_c"] == v and c in e
                         and e[c]["rms_error_c"] is not None), key=lambda e: e["radius_c"])
            ax.plot([e["radius_c"] for e in rr], [e[c]["rms_error_c"] for e in rr], "o-",
                    label=c)
        ax.axhline(0.01, color="k", lw=0.8, ls=":", label="1 % of chord")
        ax.set(xscale="log", yscale="log", xlabel="R / c", ylabel="rms error / c",
               title=f"arcs, V/c = {v:g}")
        radii = sorted({e["radius_c"] for e in arcs})
        ax.set_xticks(radii, [f"{r:g}" for r in radii])
        ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    if cases:
        ax = axes[len(speeds)]
        w = 0.8 / max(len(ctrls), 1)
        for k, c in enumerate(ctrls):
            vals = [e[c]["rms_error_c"] if c in e and e[c]["rms_error_c"] is not None
                    else np.nan for e in cases]
            ax.bar(np.arange(len(cases)) + (k - (len(ctrls) - 1) / 2) * w, vals, w, label=c)
        ax.set_xticks(np.arange(len(cases)), [e["test"] for e in cases], fontsize=8)
        ax.set(ylabel="rms error / c", title="the paper's sample cases")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    from ..io import save_figure

    try:
        return save_figure(fig, Path(path), dpi=120)
    finally:
        plt.close(fig)
