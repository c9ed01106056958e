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

from .. import __version__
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
        # 12 digits: radii 8 and 8.0000001 are two runs, in two files
        return f"{_safe(self.controller)}_R{self.radius_c:.12g}_V{self.speed_c:.12g}"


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
    the tuned gains (data/los_pid.json, data/mpc.json) and the MPC's forward model, the
    learned policy's file (``model`` or control.rl.SHIPPED), or a user controller's module
    source. A run flown with other files is flown again on resume (the code that flies it is
    in :func:`biofoil.studies.batch.code_fingerprint`, keyed beside it)."""
    import hashlib
    import importlib.util

    from ..control import forward, network, rl
    from ..control.controllers import gains_path

    if name == "paper-nn":
        files = [model or network.shipped_model_path()]
    elif name == "los-pid":
        files = [gains_path("los-pid")]
    elif name == "mpc":
        files = [gains_path("mpc"), forward_model or forward.shipped_model_path()]
    elif name == "rl":
        files = [model or rl.SHIPPED]
    else:
        spec = importlib.util.find_spec(name.partition(":")[0]) if ":" in name else None
        files = [spec.origin] if spec is not None and spec.origin else []
    h = hashlib.sha256(name.encode())
    for f in files:
        h.update(Path(f).read_bytes() if Path(f).is_file() else b"\0missing")
    return h.hexdigest()


def _fingerprint(name: str, model: str | None, forward_model: str | None) -> str:
    """:func:`controller_fingerprint` of the files the run's controller is built with
    (:func:`_controller`: ``model`` is the paper network's, not the learned policy's)."""
    return controller_fingerprint(name, model if name == "paper-nn" else None, forward_model)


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
                                      "max_time_s": 1.5 * run.length_c / run.speed_c,
                                      "ramp": "linear"},  # the paper's study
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
                                      "controller": run.controller,
                                      "ramp": "linear"},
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
    rec["controller_sha256"] = _fingerprint(run.controller, model, forward_model)
    rec["code_sha256"] = batch.code_fingerprint()
    rec["biofoil_version"] = __version__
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
    (out_dir / "runs").mkdir(parents=True, exist_ok=True)
    finished = finished_test(runs, out_dir, model, forward_model)
    rdir = out_dir / "runs"
    jobs = [batch.Job((r, model, forward_model), rdir / f"{r.run_id}.json") for r in runs]
    from concurrent.futures.process import BrokenProcessPool

    try:
        batch.run_batch(run_record, jobs, workers, scheduler, progress, finished=finished)
    except (KeyboardInterrupt, BrokenProcessPool):  # Ctrl-C, SIGTERM, a worker killed: the
        # tables of what finished, then stop
        write_rows(runs, out_dir, current_test(runs, out_dir, model, forward_model))
        raise
    return write_rows(runs, out_dir, current_test(runs, out_dir, model, forward_model))


def current_test(runs: list[ArcRun | CaseRun], out_dir: Path, model: str | None = None,
                 forward_model: str | None = None):
    """The test of a run file made by everything that would make it now: the same run
    (radius, speed, length, dt, sampling, ...), the same controller files (their SHA-256),
    the same code (:func:`biofoil.studies.batch.code_fingerprint`) and the same biofoil
    version; anything else is stale."""
    rdir = Path(out_dir) / "runs"
    prints = {c: _fingerprint(c, model, forward_model)
              for c in {r.controller for r in runs}}
    want = {rdir / f"{r.run_id}.json": (prints[r.controller], asdict(r)) for r in runs}

    def current(path: Path, rec: dict | None = None) -> bool:
        rec = read_run_file(path) if rec is None else rec
        return (rec is not None
                and (rec.get("controller_sha256"), rec.get("run")) == want.get(Path(path))
                and rec.get("code_sha256") == batch.code_fingerprint()
                and rec.get("biofoil_version") == __version__)

    return current


def finished_test(runs: list[ArcRun | CaseRun], out_dir: Path, model: str | None = None,
                  forward_model: str | None = None):
    """The test of a run file that may be reused: current (:func:`current_test`) and ok.
    Anything else flies again."""
    current = current_test(runs, out_dir, model, forward_model)

    def finished(path: Path) -> bool:
        rec = read_run_file(path)
        return rec is not None and rec.get("status") == "ok" and current(path, rec)

    return finished


def reusable(runs: list[ArcRun | CaseRun], out_dir: Path, model: str | None = None,
             forward_model: str | None = None) -> int:
    """How many of ``runs`` have a reusable run file in ``out_dir`` (:func:`finished_test`)."""
    test = finished_test(runs, out_dir, model, forward_model)
    rdir = Path(out_dir) / "runs"
    return sum(test(rdir / f"{r.run_id}.json") for r in runs)


def write_rows(runs: list[ArcRun | CaseRun], out_dir: Path, current=None) -> list[dict]:
    """Write errormap.csv/.json (the arcs) and paper_cases.csv/.json (the cases) from the run
    files there are (an unflown run, or one whose file fails ``current(path, rec)``, a stale
    one, has status "missing"); returns one row per run."""
    rdir = Path(out_dir) / "runs"
    rows = []
    for r in runs:
        path = rdir / f"{r.run_id}.json"
        rec = read_run_file(path)
        if rec is None or (current is not None and not current(path, rec)):
            rec = {"status": "missing"}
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
