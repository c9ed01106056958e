"""The navigation error study (the paper's Fig. 11): circular arcs 20 chords long starting at
the vehicle's initial position tangent to its heading, for several radii and speeds; rms and
max perpendicular error. Run like the sweep (:mod:`biofoil.studies.batch`): local pool or
Dask, one atomic result file per run, resumable.

With several controllers (``biofoil errormap --controllers paper-nn,los-pid,mpc``) every
controller flies the same arcs and the paper's three sample cases (:data:`PAPER_CASES`, the
waypoints of ``examples/case1_random.toml``, ``case2_square.toml``, ``case3_abrupt.toml``),
and :func:`write_comparison` writes the side-by-side table (``comparison.csv``, ``.md``,
``.json``) and figure (``comparison.png``)."""

from __future__ import annotations

import re
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..control.navigation import arc_points
from ..defaults import PAPER
from ..io import json_text
from . import batch

RADII = (2, 4, 8, 16, 32)
SPEEDS = (1.2, 1.7, 2.2)
FORMAT = 1


@dataclass(frozen=True)
class ArcRun:
    radius_c: float
    speed_c: float              # V / c [1/s]
    controller: str = "paper-nn"
    length_c: float = 20.0
    sampling_s: float = PAPER.sampling_s
    lookahead_s: float = PAPER.lookahead_s
    dt: float = PAPER.dt

    @property
    def run_id(self) -> str:
        return f"{_safe(self.controller)}_R{self.radius_c:g}_V{self.speed_c:g}"


@dataclass(frozen=True)
class CaseRun:
    """One of the paper's sample navigation cases flown by one controller."""

    name: str                   # a key of PAPER_CASES
    controller: str = "paper-nn"
    dt: float = PAPER.dt

    @property
    def run_id(self) -> str:
        return f"{_safe(self.controller)}_{self.name}"


def _safe(name: str) -> str:
    """A controller name usable in a file name ('module:Class' -> 'module_Class')."""
    return re.sub(r"[^\w.-]", "_", name)


# The paper's sample cases (Figs. 12-14), as in examples/case{1,2,3}_*.toml: waypoints [m],
# initial speed 1.0 m/s toward -x, sampling 0.25 s, look-ahead 1.0 s.
PAPER_CASES = {
    "case1_random": {"points": [[0.0, 0.0], [-2.448, 0.612], [-4.896, -0.612],
                                [-7.344, 1.224], [-9.792, 0.0]], "max_time_s": 20.0},
    "case2_square": {"points": [[0.0, 0.0], [-4.896, 0.0], [-4.896, 4.896], [0.0, 4.896],
                                [0.0, 0.0]], "max_time_s": 30.0},
    "case3_abrupt": {"points": [[0.0, 0.0], [-3.06, 0.0], [-4.284, 1.836], [-5.508, -0.612],
                                [-7.344, 1.224], [-9.792, 1.224], [-12.24, 1.224]],
                     "max_time_s": 25.0},
}


def _controller(name: str, case, model: str | None, forward_model: str | None):
    from ..control.controllers import ControllerContext, make_controller

    m = model if name == "paper-nn" else forward_model if name == "mpc" else None
    return make_controller(name, ControllerContext.from_case(case, model=m))


def controller_fingerprint(name: str, model: str | None = None,
                           forward_model: str | None = None) -> str:
    """SHA-256 of the files that set a controller's behaviour: the paper network's model file,
    the tuned gains (data/los_pid.json, data/mpc.json) and the MPC's forward model, or a
    user controller's module source. A run flown with other files is flown again on resume."""
    import hashlib
    import importlib.util

    from ..control import forward, network
    from ..control.controllers import gains_path

    if name == "paper-nn":
        files = [model or network.shipped_model_path()]
    elif name == "los-pid":
        files = [gains_path("los-pid")]
    elif name == "mpc":
        files = [gains_path("mpc"), forward_model or forward.shipped_model_path()]
    else:
        spec = importlib.util.find_spec(name.partition(":")[0]) if ":" in name else None
        files = [spec.origin] if spec is not None and spec.origin else []
    h = hashlib.sha256(name.encode())
    for f in files:
        h.update(Path(f).read_bytes())
    return h.hexdigest()


def _fly(run: ArcRun | CaseRun, case, points, model: str | None,
         forward_model: str | None) -> tuple[dict, object]:
    """Navigate ``case`` along ``points`` with the run's controller: the result record (rms /
    max error [c], completed, speeds, ...; status "failed" on divergence) and the NavResult
    (None on divergence)."""
    import warnings

    from ..control.navigation import Path2D, navigate
    from ..sim.simulation import SimulationDiverged

    ctrl = _controller(run.controller, case, model, forward_model)
    out = {"format": FORMAT, "run_id": run.run_id, "run": asdict(run), "status": "ok",
           "error": ""}
    nav = case.navigation
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = navigate(case, Path2D(points), ctrl, nav.sampling_s, nav.lookahead_s,
                           nav.max_time_s)
    except SimulationDiverged as exc:
        out.update({"status": "failed", "error": str(exc)})
        return out, None
    chord = case.body.chord
    s = res.summary(chord)
    out.update({k: s[k] for k in ("rms_error_c", "max_error_c", "completed", "mean_speed",
                                  "final_distance_c", "duration_s")})
    out["mean_speed_c"] = s["mean_speed"] / chord
    out["backend"] = s["backend"]
    return out, res


def run_arc(run: ArcRun, chord: float = PAPER.chord, model: str | None = None,
            forward_model: str | None = None) -> dict:
    """Fly one arc; the result record (rms/max error [c], completed, ...). ``model`` is the
    paper network's file, ``forward_model`` the MPC's (default: the shipped ones)."""
    from ..config import parse_case

    pts = arc_points(run.radius_c * chord, run.length_c * chord, 0.5 * chord)
    case = parse_case({"waypoints": {"points": pts.tolist()},
                       "initial": {"speed": run.speed_c * chord},
                       "navigation": {"sampling_s": run.sampling_s,
                                      "lookahead_s": run.lookahead_s,
                                      "max_time_s": 1.5 * run.length_c / run.speed_c},
                       "solver": {"dt": run.dt}, "output": {"n_snapshots": 0}}, run.run_id)
    out, res = _fly(run, case, pts, model, forward_model)
    if res is not None and run.radius_c == 16 and abs(run.speed_c - 1.2) < 1e-9:
        a = res.record.arrays()
        out["trace"] = {"t": a["time"][: len(res.error_c)].tolist(),
                        "error_c": res.error_c.tolist()}
    return out


def run_case(run: CaseRun, model: str | None = None, forward_model: str | None = None) -> dict:
    """Fly one of the paper's sample cases; the result record."""
    from ..config import parse_case

    pc = PAPER_CASES[run.name]
    case = parse_case({"waypoints": {"points": pc["points"]}, "initial": {"speed": 1.0},
                       "navigation": {"sampling_s": PAPER.sampling_s,
                                      "lookahead_s": PAPER.lookahead_s,
                                      "max_time_s": pc["max_time_s"],
                                      "controller": run.controller},
                       "solver": {"dt": run.dt}, "output": {"n_snapshots": 0}}, run.run_id)
    return _fly(run, case, pc["points"], model, forward_model)[0]


def run_record(run: ArcRun | CaseRun, model: str | None = None,
               forward_model: str | None = None) -> dict:
    """The result record of one run (a failing run recorded as failed) with the fingerprint
    of its controller's files (the batch's job)."""
    try:
        rec = (run_case(run, model, forward_model) if isinstance(run, CaseRun)
               else run_arc(run, model=model, forward_model=forward_model))
    except Exception as exc:
        rec = {"format": FORMAT, "run_id": run.run_id, "run": asdict(run), "status": "failed",
               "error": f"{exc.__class__.__name__}: {exc}"}
    rec["controller_sha256"] = controller_fingerprint(run.controller, model, forward_model)
    return rec


def read_run_file(path: Path) -> dict | None:
    """A run's record, or None if missing, half-written, corrupted or of another format."""
    return batch.read_record(path, FORMAT)


def plan_runs(o) -> list[ArcRun | CaseRun]:
    """``biofoil errormap``'s runs from its options (a :class:`biofoil.options.ErrormapOptions`):
    every controller on every arc, then on the paper's cases if ``o.paper_cases``. Each
    controller is built once with its model file and the scheduler address is checked, so
    that bad input fails now (ConfigError or ModelError, before anything is written)."""
    from ..config import ConfigError
    from ..control import forward, network
    from ..control.controllers import ControllerContext, make_controller

    for c in o.controllers:
        m = o.model if c == "paper-nn" else o.forward_model if c == "mpc" else None
        make_controller(c, ControllerContext(model=str(m) if m else None), key="--controllers")
    if o.model is not None:
        network.load(o.model)
    if o.forward_model is not None:
        forward.load(o.forward_model)
    try:
        batch.check_scheduler(o.scheduler)
    except ValueError as exc:  # a bad address, Dask missing
        raise ConfigError(str(exc)) from None
    runs = [ArcRun(r, v, c, length_c=o.length_c, dt=o.dt)
            for c in o.controllers for r in o.radii for v in o.speeds]
    if o.paper_cases:
        runs += [CaseRun(name, c, dt=o.dt) for c in o.controllers for name in PAPER_CASES]
    return runs


def run_errormap(runs: list[ArcRun | CaseRun], out_dir: Path, workers: int | None = None,
                 scheduler=None, model: str | None = None, progress=None,
                 forward_model: str | None = None) -> list[dict]:
    """Fly the runs not yet finished (a local pool of ``workers`` processes, 0 = serially
    here, or Dask at ``scheduler``), then write errormap.csv/.json (the arcs) and, if there
    are case runs, paper_cases.csv/.json; returns one row per run."""
    batch.check_scheduler(scheduler)  # before any file is written
    out_dir = Path(out_dir)
    rdir = out_dir / "runs"
    rdir.mkdir(parents=True, exist_ok=True)
    prints = {c: controller_fingerprint(c, model, forward_model)
              for c in {r.controller for r in runs}}
    want = {rdir / f"{r.run_id}.json": prints[r.controller] for r in runs}

    def finished(path: Path) -> bool:  # not flown, failed, or flown with other files than now
        rec = read_run_file(path)
        return (rec is not None and rec.get("status") == "ok"
                and rec.get("controller_sha256") == want[path])

    jobs = [batch.Job((r, model, forward_model), rdir / f"{r.run_id}.json") for r in runs]
    try:
        batch.run_batch(run_record, jobs, workers, scheduler, progress, finished=finished)
    except KeyboardInterrupt:  # Ctrl-C or SIGTERM: the tables of what finished, then stop
        write_rows(runs, out_dir)
        raise
    return write_rows(runs, out_dir)


def write_rows(runs: list[ArcRun | CaseRun], out_dir: Path) -> list[dict]:
    """Write errormap.csv/.json (the arcs) and paper_cases.csv/.json (the cases) from the run
    files there are (an unflown run has status "missing"); returns one row per run."""
    rdir = Path(out_dir) / "runs"
    rows = []
    for r in runs:
        rec = read_run_file(rdir / f"{r.run_id}.json") or {"status": "missing"}
        where = ({"case": r.name} if isinstance(r, CaseRun)
                 else {"radius_c": r.radius_c, "speed_c": r.speed_c})
        rows.append({"controller": r.controller, **where,
                     "rms_error_c": rec.get("rms_error_c", np.nan),
                     "max_error_c": rec.get("max_error_c", np.nan),
                     "completed": rec.get("completed", False),
                     "mean_speed_c": rec.get("mean_speed_c", np.nan),
                     "status": rec.get("status"), "error": rec.get("error", ""),
                     "_trace": rec.get("trace")})
    arcs = [r for r in rows if "case" not in r]
    cases = [r for r in rows if "case" in r]
    if arcs or not cases:
        _write_tables(out_dir, arcs, "errormap", ARC_COLUMNS)
    if cases:
        _write_tables(out_dir, cases, "paper_cases", CASE_COLUMNS)
    return rows


ARC_COLUMNS = ["controller", "radius_c", "speed_c", "rms_error_c", "max_error_c", "completed",
               "mean_speed_c", "status", "error"]
CASE_COLUMNS = ["controller", "case", "rms_error_c", "max_error_c", "completed",
                "mean_speed_c", "status", "error"]


def _write_tables(out_dir: Path, rows: list[dict], stem: str, cols: list[str]) -> None:
    from ..io import write_csv_atomic, write_text_atomic

    write_csv_atomic(out_dir / f"{stem}.csv", cols, rows, extrasaction="ignore")
    write_text_atomic(out_dir / f"{stem}.json",
                      json_text([{k: r[k] for k in cols} for r in rows], indent=1))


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
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
