"""Figures (matplotlib, imported lazily; an edge module)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def validation_plots(results, out: Path) -> list[Path]:
    """One comparison figure per case that has series, plus a CSV per table."""
    from .validation import references as ref

    plt = _plt()
    out = Path(out)
    files: list[Path] = []
    for r in results:
        for tname, rows in r.tables.items():
            if isinstance(rows, list) and rows:
                p = out / f"{r.name}_{tname}.csv"
                with p.open("w", newline="") as fh:
                    w = csv.DictWriter(fh, fieldnames=list(rows[0]))
                    w.writeheader()
                    w.writerows(rows)
                files.append(p)
        fig = None
        if r.name == "cylinder" and r.series.get("worst"):
            t, beta, cp, exact = r.series["worst"]
            fig, ax = plt.subplots(figsize=(6, 4))
            order = np.argsort(beta)
            ax.plot(np.degrees(beta[order]), exact[order], "k-", label="exact (Eq. 7)")
            ax.plot(np.degrees(beta[order]), cp[order], "o", ms=4, label="panel method, 40")
            ax.set(xlabel="beta [deg]", ylabel="Cp", title=f"oscillating cylinder, t = {t:.5f} s")
        elif r.name == "wagner":
            fig, ax = plt.subplots(figsize=(6, 4))
            s = np.linspace(0.05, 30, 300)
            ax.plot(s, ref.wagner_exact(s), "k-", label="Wagner (exact)")
            for code, (ss, ratio) in r.series.items():
                ax.plot(ss, ratio, label=f"NACA {code}")
            ax.set(xlabel="s [semichords]", ylabel="Cl / Cl_steady", ylim=(0.3, 1.05))
        elif r.name == "plunge":
            fig, ax = plt.subplots(figsize=(7, 4))
            for n, (t, cy, _cx) in r.series.items():
                ax.plot(t, cy, label=f"Cy, {n} panels")
            ax.set(xlabel="t U / c", ylabel="Cy", title="plunging NACA 0012, A = 0.1c, k = 1.5")
        if fig is not None:
            ax.legend()
            ax.grid(alpha=0.3)
            p = out / f"{r.name}.png"
            fig.tight_layout()
            fig.savefig(p, dpi=120)
            plt.close(fig)
            files.append(p)
    return files
