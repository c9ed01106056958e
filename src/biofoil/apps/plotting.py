"""Figures (matplotlib, imported lazily; an edge module)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..io import write_csv_atomic


def pyplot():
    """matplotlib.pyplot on the non-interactive Agg backend (files only, no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: Path, **savefig_options) -> Path:
    """:func:`biofoil.io.save_figure` (atomic), then the figure is closed."""
    from ..io import save_figure as save

    try:
        return save(fig, path, **savefig_options)
    finally:
        pyplot().close(fig)


def validation_plots(results, out: Path) -> list[Path]:
    """One comparison figure per case that has series, plus a CSV per table."""
    from ..studies.validation import references as ref

    plt = pyplot()
    out = Path(out)
    files: list[Path] = []
    for r in results:
        for tname, rows in r.tables.items():
            if isinstance(rows, list) and rows:
                p = out / f"{r.name}_{tname}.csv"
                files.append(write_csv_atomic(p, list(rows[0]), rows))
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
            files.append(save_figure(fig, p, dpi=120))
    return files


def plot_run(netcdf: Path, out: Path) -> Path:
    """Trajectory of the reference point, body outlines at the snapshot times and the wake
    (vortices coloured by sign), in chords; plus theta_TE and the lateral force over time."""
    import xarray as xr

    plt = pyplot()
    with xr.open_dataset(netcdf, engine="h5netcdf") as ds:
        cfg = json.loads(ds.attrs.get("config", "{}"))
        c = float(cfg.get("body", {}).get("chord", 1.0))
        t = ds["time"].values
        x, y = ds["x"].values / c, ds["y"].values / c
        has_te = "theta_te" in ds
        fig, axes = plt.subplots(1, 2 if has_te else 1, figsize=(12 if has_te else 7, 5),
                                 squeeze=False)
        ax = axes[0, 0]
        ax.plot(x, y, "k-", lw=1.2, label="reference point")
        if "outline_x" in ds:
            for i in range(ds.sizes["snapshot"]):
                ax.fill(ds["outline_x"].values[i] / c, ds["outline_y"].values[i] / c,
                        fc="tab:blue", ec="navy", alpha=0.35, lw=0.8)
            wx = ds["snapshot_wake_x"].values[-1] / c
            wy = ds["snapshot_wake_y"].values[-1] / c
            wg = ds["snapshot_wake_gamma"].values[-1]
        elif "wake_x" in ds:
            wx, wy, wg = ds["wake_x"].values / c, ds["wake_y"].values / c, ds["wake_gamma"].values
        else:
            wx = wy = wg = np.zeros(0)
        ok = np.isfinite(wx)
        if ok.any():
            ax.scatter(wx[ok], wy[ok], s=4, c=np.sign(wg[ok]), cmap="coolwarm", vmin=-1, vmax=1,
                       label="wake (red CCW, blue CW)")
        _ambient_and_current(ax, ds, c)
        ax.set(xlabel="x / c", ylabel="y / c", aspect="equal",
               title=f"{Path(netcdf).name}: trajectory, outlines, wake")
        ax.legend(loc="best", fontsize=8)
        ax.grid(alpha=0.3)
        if has_te:
            ax2 = axes[0, 1]
            ax2.plot(t, np.degrees(ds["theta_te"].values), label="theta_TE [deg]")
            ax2.plot(t, np.degrees(ds["theta"].values), label="pitch [deg]")
            ax2.plot(t, 100 * ds["y"].values / c, label="100 y / c")
            ax2.set(xlabel="t [s]")
            ax2.legend()
            ax2.grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, out, dpi=120)


def _ambient_and_current(ax, ds, c: float) -> None:
    """[flow] on the trajectory plot: the ambient vortices' tracks (thin lines) and their
    last positions (large dots, red CCW, blue CW); a steady current's arrow, or the
    time-varying current's last value, in the upper left corner (axes coordinates)."""
    if "ambient_x" in ds:
        axv, ayv = ds["ambient_x"].values / c, ds["ambient_y"].values / c
        ax.plot(axv, ayv, "-", color="0.5", lw=0.5)
        g = ds["ambient_gamma"].values[-1]
        ax.scatter(axv[-1], ayv[-1], s=36, c=np.sign(g), cmap="coolwarm", vmin=-1, vmax=1,
                   edgecolors="k", zorder=5, label="ambient vortices (last position)")
    cur = None
    if "current_u" in ds.attrs:
        cur = (float(ds.attrs["current_u"]), float(ds.attrs["current_v"]))
    elif "current_table" in ds.attrs:
        cur = tuple(json.loads(ds.attrs["current_table"])[-1][1:3])
    if cur is not None and np.hypot(*cur) > 0:
        s = np.hypot(*cur)
        ax.annotate("", xy=(0.08 + 0.08 * cur[0] / s, 0.9 + 0.08 * cur[1] / s),
                    xytext=(0.08, 0.9), xycoords="axes fraction",
                    arrowprops={"arrowstyle": "->", "color": "tab:green", "lw": 1.5})
        ax.text(0.17, 0.9, f"current {s:.3g} m/s", transform=ax.transAxes, fontsize=8,
                color="tab:green", va="center")


def sweep_plot(out_dir: Path) -> Path:
    """The paper's Fig. 9: the (Delta x, Delta y) domain, unscaled [m] and scaled (Eq. 10)."""
    import xarray as xr

    plt = pyplot()
    out_dir = Path(out_dir)
    with xr.open_dataset(out_dir / "cases.nc", engine="h5netcdf") as ds:
        ok = ds["status"].values == "ok"
        dx, dy = ds["dx"].values[ok], ds["dy"].values[ok]
        xb, yb = ds["dx_bar"].values[ok], ds["dy_bar"].values[ok]
        mir = ds["mirrored_from"].values[ok] != ""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    for ax, (u, v, lab) in zip(axes, ((dx, dy, "unscaled [m]"), (xb, yb, "scaled (Eq. 10)")),
                               strict=True):
        ax.scatter(u[~mir], v[~mir], s=10, label="simulated")
        ax.scatter(u[mir], v[mir], s=10, marker="x", label="mirrored")
        ax.set(xlabel="Delta x" + ("" if "un" in lab else " bar"),
               ylabel="Delta y" + ("" if "un" in lab else " bar"), title=lab)
        ax.grid(alpha=0.3)
        ax.legend()
    fig.suptitle(f"Domain of (Delta x, Delta y) pairs, {int(ok.sum())} cases (paper Fig. 9)")
    fig.tight_layout()
    return save_figure(fig, out_dir / "fig9_domain.png", dpi=120)


def navigation_plots(res, case, out_dir: Path, title: str = "") -> list[Path]:
    """Figs. 12-14 (waypoints, path, trajectory, outlines at start and end) and Fig. 11a
    (error against time), in chords."""
    plt = pyplot()
    c = case.body.chord
    out_dir = Path(out_dir)
    rec = res.record
    a = rec.arrays()
    s = np.linspace(0, res.path.length, 600)
    pp = res.path.point(s) / c
    fig, ax = plt.subplots(figsize=(7, 6))
    ax.plot(pp[:, 0], pp[:, 1], "k--", lw=1, label="path (cubic spline)")
    w = res.path.waypoints / c
    ax.plot(w[:, 0], w[:, 1], "k+", ms=12, mew=2, label="waypoints")
    ax.plot(a["x"] / c, a["y"] / c, "tab:red", lw=1.5, label="vehicle (centre of mass)")
    for _t, nodes, _ in (rec.snapshots[:1] + rec.snapshots[-1:]):
        ax.fill(nodes[:, 0] / c, nodes[:, 1] / c, fc="tab:blue", ec="navy", alpha=0.5)
    ax.set(xlabel="x / c", ylabel="y / c", aspect="equal", title=title or "navigation")
    if getattr(res, "current", None) is not None:     # the [flow] current's arrow
        import xarray as xr

        _ambient_and_current(ax, xr.Dataset(attrs=res.current.attributes()), c)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    f1 = save_figure(fig, out_dir / "trajectory.png", dpi=120)
    fig, ax = plt.subplots(figsize=(7, 3.5))
    # error_c[i] is the state after step i: the recorded row i + 1 (the NetCDF's time)
    t_e = a["time"][1: len(res.error_c) + 1]
    ax.plot(t_e, res.error_c[: len(t_e)], "k-")
    ax.set(xlabel="t [s]", ylabel="error / c",
           title=f"navigation error (rms {np.sqrt(np.mean(res.error_c ** 2)):.3f} c)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    f2 = save_figure(fig, out_dir / "error.png", dpi=120)
    return [f1, f2]


def errormap_plots(rows: list[dict], out_dir: Path) -> list[Path]:
    """Fig. 11b (rms error against R/c per speed) and Fig. 11a (the R/c = 16, V/c = 1.2
    trace)."""
    plt = pyplot()
    out_dir = Path(out_dir)
    files = []
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for ctrl in sorted({r["controller"] for r in rows}):
        for v in sorted({r["speed_c"] for r in rows}):
            rr = sorted((r for r in rows if r["controller"] == ctrl and r["speed_c"] == v),
                        key=lambda r: r["radius_c"])
            ax.plot([r["radius_c"] for r in rr], [r["rms_error_c"] for r in rr], "o-",
                    label=f"{ctrl}, V/c = {v:g}")
    ax.set(xscale="log", xlabel="R / c", ylabel="rms error / c",
           title="navigation error on circular arcs (paper Fig. 11b)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    files.append(save_figure(fig, out_dir / "errormap.png", dpi=120))
    tr = next((r["_trace"] for r in rows if r.get("_trace")), None)
    if tr:
        fig, ax = plt.subplots(figsize=(7, 3.5))
        t = np.asarray(tr["t"])
        ax.plot(t * 1.2, tr["error_c"], "k-")
        ax.set(xlabel="t V / c", ylabel="error / c",
               title="R/c = 16, V/c = 1.2 (paper Fig. 11a)")
        ax.grid(alpha=0.3)
        fig.tight_layout()
        files.append(save_figure(fig, out_dir / "error_trace_R16_V1.2.png", dpi=120))
    return files


def has_field(ds) -> bool:
    """Whether a run's dataset holds a velocity field ([output] field_grid)."""
    return "field_u" in ds and "field_v" in ds and ds.sizes.get("field_time", 0) > 0


def field_frame(ax, ds, i: int, vmax: float, density: float = 1.2):
    """Draw the field at ``field_time`` index ``i`` of ``ds`` on ``ax``: |u| colour (0 to
    ``vmax`` [m/s]), streamlines, the body outline and the shed wake of the snapshot at the
    same time, the ambient vortices at the nearest recorded step (metres). The mesh's
    artist (for a colour bar)."""
    x, y = ds["field_x"].values, ds["field_y"].values
    u, v = ds["field_u"].values[i], ds["field_v"].values[i]
    t = float(ds["field_time"].values[i])
    mesh = ax.pcolormesh(x, y, np.hypot(u, v), cmap="viridis", vmin=0.0, vmax=vmax,
                         shading="auto")
    ok = np.isfinite(u) & np.isfinite(v)
    if ok.sum() > 4:
        ax.streamplot(x, y, np.where(ok, u, 0.0), np.where(ok, v, 0.0), color="w",
                      linewidth=0.5, density=density, arrowsize=0.6)
    if "snapshot_time" in ds.coords:
        j = np.flatnonzero(np.isclose(ds["snapshot_time"].values, t, rtol=0, atol=1e-9))
        if len(j):
            ax.fill(ds["outline_x"].values[j[0]], ds["outline_y"].values[j[0]], fc="0.85",
                    ec="k", lw=0.8, zorder=3)
            wx, wy = ds["snapshot_wake_x"].values[j[0]], ds["snapshot_wake_y"].values[j[0]]
            wg = ds["snapshot_wake_gamma"].values[j[0]]
            w = np.isfinite(wx)
            ax.scatter(wx[w], wy[w], s=3, c=np.sign(wg[w]), cmap="coolwarm", vmin=-1, vmax=1,
                       zorder=4)
    if "ambient_x" in ds:
        k = int(np.argmin(np.abs(ds["time"].values - t)))
        ax_, ay = ds["ambient_x"].values[k], ds["ambient_y"].values[k]
        ag = ds["ambient_gamma"].values[k]
        ax.scatter(ax_, ay, s=40, c=np.sign(ag), cmap="coolwarm", vmin=-1, vmax=1,
                   marker="o", edgecolors="k", zorder=5)
    ax.set(xlim=(x[0], x[-1]), ylim=(y[0], y[-1]), aspect="equal", title=f"t = {t:.3g} s")
    return mesh


def field_vmax(ds) -> float:
    """A common colour scale for |u|: the 99th percentile over every snapshot [m/s]."""
    s = np.hypot(ds["field_u"].values, ds["field_v"].values)
    s = s[np.isfinite(s)]
    return float(np.percentile(s, 99)) if s.size and np.percentile(s, 99) > 0 else 1.0


def plot_field(netcdf: Path, out: Path, most: int = 12) -> Path:
    """The velocity field of a run ([output] field_grid) at its snapshot times, a panel each
    (at most ``most``, evenly chosen): speed colour, streamlines, body, wake (small dots, red
    CCW, blue CW) and ambient vortices (large dots), inertial metres."""
    import xarray as xr

    plt = pyplot()
    with xr.open_dataset(netcdf, engine="h5netcdf") as ds:
        if not has_field(ds):
            raise ValueError("no velocity field (field_u, field_v): run the case with "
                             "[output] field_grid")
        n = ds.sizes["field_time"]
        idx = np.unique(np.linspace(0, n - 1, min(n, most)).round().astype(int))
        cols = min(len(idx), 3)
        rows = -(-len(idx) // cols)
        x, y = ds["field_x"].values, ds["field_y"].values
        w = 4.5 * cols
        h = max(2.0, w * rows * (y[-1] - y[0]) / (x[-1] - x[0]) / cols + 0.5 * rows + 0.4)
        fig, axes = plt.subplots(rows, cols, figsize=(w + 1.0, h), squeeze=False,
                                 layout="constrained")
        vmax = field_vmax(ds)
        mesh = None
        for a, i in zip(axes.flat, idx, strict=False):
            mesh = field_frame(a, ds, int(i), vmax)
        for a in list(axes.flat)[len(idx):]:
            a.set_visible(False)
        fig.colorbar(mesh, ax=axes, label="|u| [m/s]", shrink=0.8)
        fig.suptitle(f"{Path(netcdf).name}: velocity field (x, y [m])", fontsize=10)
    return save_figure(fig, out, dpi=110)
