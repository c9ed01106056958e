"""The navigation error study (the paper's Fig. 11): circular arcs 20 chords long starting at
the vehicle's initial position tangent to its heading, for several radii and speeds; rms and
max perpendicular error. Run like the sweep: local pool or Dask, one atomic result file per
run, resumable."""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from .sweep import _worker_init, read_case_file, write_case_file

RADII = (2, 4, 8, 16, 32)
SPEEDS = (1.2, 1.7, 2.2)
FORMAT = 1


@dataclass(frozen=True)
class ArcRun:
    radius_c: float
    speed_c: float              # V / c [1/s]
    controller: str = "paper-nn"
    length_c: float = 20.0
    sampling_s: float = 0.25
    lookahead_s: float = 1.0
    dt: float = 0.0025

    @property
    def run_id(self) -> str:
        return f"{self.controller}_R{self.radius_c:g}_V{self.speed_c:g}"


def arc_points(radius: float, length: float, spacing: float) -> np.ndarray:
    """Points of an arc from the origin heading toward -x, turning toward +y."""
    n = max(3, int(np.ceil(length / spacing)) + 1)
    phi = np.linspace(0.0, length / radius, n)
    return np.column_stack([-radius * np.sin(phi), radius * (1.0 - np.cos(phi))])


def run_arc(run: ArcRun, chord: float = 0.612, model: str | None = None) -> dict:
    from .config import parse_case
    from .navigation import PaperController, Path2D, navigate
    from .network import load, load_shipped
    from .simulation import SimulationDiverged

    pts = arc_points(run.radius_c * chord, run.length_c * chord, 0.5 * chord)
    speed = run.speed_c * chord
    case = parse_case({"waypoints": {"points": pts.tolist()},
                       "initial": {"speed": speed},
                       "navigation": {"sampling_s": run.sampling_s,
                                      "lookahead_s": run.lookahead_s,
                                      "max_time_s": 1.5 * run.length_c / run.speed_c},
                       "solver": {"dt": run.dt}, "output": {"n_snapshots": 0}}, run.run_id)
    net = load(model) if model else load_shipped()
    out = {"format": FORMAT, "run_id": run.run_id, "run": asdict(run), "status": "ok",
           "error": ""}
    try:
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = navigate(case, Path2D(pts), PaperController(net, run.lookahead_s, chord),
                           run.sampling_s, run.lookahead_s, case.navigation.max_time_s)
    except SimulationDiverged as exc:
        out.update({"status": "failed", "error": str(exc)})
        return out
    s = res.summary(chord)
    a = res.record.arrays()
    out.update({k: s[k] for k in ("rms_error_c", "max_error_c", "completed", "mean_speed",
                                  "final_distance_c", "duration_s")})
    out["mean_speed_c"] = s["mean_speed"] / chord
    if run.radius_c == 16 and abs(run.speed_c - 1.2) < 1e-9:
        out["trace"] = {"t": a["time"][: len(res.error_c)].tolist(),
                        "error_c": res.error_c.tolist()}
    return out


def _job(run: ArcRun, path: str, model: str | None, init: bool = False) -> dict:
    if init:
        _worker_init(ignore_sigint=False)
    try:
        rec = run_arc(run, model=model)
    except Exception as exc:
        rec = {"format": FORMAT, "run_id": run.run_id, "run": asdict(run), "status": "failed",
               "error": f"{exc.__class__.__name__}: {exc}"}
    write_case_file(Path(path), rec)
    return {"run_id": rec["run_id"], "status": rec["status"]}


def run_errormap(runs: list[ArcRun], out_dir: Path, workers: int | None = None,
                 scheduler=None, model: str | None = None, progress=None) -> list[dict]:
    out_dir = Path(out_dir)
    rdir = out_dir / "runs"
    rdir.mkdir(parents=True, exist_ok=True)
    todo = [r for r in runs if (rec := read_case_file(rdir / f"{r.run_id}.json")) is None
            or rec.get("status") != "ok"]
    n0 = len(runs) - len(todo)
    if progress:
        progress(n0, len(runs))
    if todo:
        if scheduler is not None:
            from dask.distributed import Client, as_completed

            client = Client(scheduler) if isinstance(scheduler, str) else scheduler
            futs = [client.submit(_job, r, str(rdir / f"{r.run_id}.json"), model, True,
                                  pure=False) for r in todo]
            for k, _ in enumerate(as_completed(futs), start=1):
                if progress:
                    progress(n0 + k, len(runs))
            if isinstance(scheduler, str):
                client.close()
        elif workers == 0 or len(todo) == 1:
            for k, r in enumerate(todo, start=1):
                _job(r, str(rdir / f"{r.run_id}.json"), model)
                if progress:
                    progress(n0 + k, len(runs))
        else:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor, as_completed

            with ProcessPoolExecutor(max_workers=workers or os.cpu_count() or 1,
                                     mp_context=mp.get_context("spawn"),
                                     initializer=_worker_init) as ex:
                futs = [ex.submit(_job, r, str(rdir / f"{r.run_id}.json"), model)
                        for r in todo]
                for k, f in enumerate(as_completed(futs), start=1):
                    f.result()
                    if progress:
                        progress(n0 + k, len(runs))
    rows = []
    for r in runs:
        rec = read_case_file(rdir / f"{r.run_id}.json") or {"status": "missing"}
        rows.append({"controller": r.controller, "radius_c": r.radius_c, "speed_c": r.speed_c,
                     "rms_error_c": rec.get("rms_error_c", np.nan),
                     "max_error_c": rec.get("max_error_c", np.nan),
                     "completed": rec.get("completed", False),
                     "mean_speed_c": rec.get("mean_speed_c", np.nan),
                     "status": rec.get("status"), "error": rec.get("error", ""),
                     "_trace": rec.get("trace")})
    _write_tables(out_dir, rows)
    return rows


def _write_tables(out_dir: Path, rows: list[dict]) -> None:
    import csv

    cols = ["controller", "radius_c", "speed_c", "rms_error_c", "max_error_c", "completed",
            "mean_speed_c", "status", "error"]
    tmp = out_dir / ".tmp-errormap.csv"
    with tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, out_dir / "errormap.csv")
    tmpj = out_dir / ".tmp-errormap.json"
    tmpj.write_text(json.dumps([{k: r[k] for k in cols} for r in rows], indent=1))
    os.replace(tmpj, out_dir / "errormap.json")
