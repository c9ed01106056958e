"""`biofoil paper`: the paper's figures re-run on the paper's settings (40 panels on the
vehicle, dt = 0.0025 s, linear ramps, the shipped network), each beside the numbers the paper
states (:mod:`biofoil.studies.paper_claims` builds that table).

Three stages, each on the batch runner (:mod:`biofoil.studies.batch`) and resumable:

* the figure runs (Fig. 4 cylinder Cp, Fig. 5 plunge loads, Fig. 8 the transient, the
  navigation variants of Figs. 12-14): one job each (:class:`FigureRun`), its record kept
  atomically in ``DIR/figures/<run_id>.json`` with a key of everything that makes it (the run,
  the paper's settings, the network file's SHA-256, the biofoil version); a record with
  another key is run again;
* the training sweep (Fig. 9, and the network fit on it): :func:`biofoil.studies.sweep.run_sweep`
  in ``DIR/sweep`` (its own per-case keys);
* the error study (Fig. 11): :func:`biofoil.studies.errormap.run_errormap` in
  ``DIR/errormap`` (its own per-run keys).

``quick`` runs a reduced set (the validation cases' quick resolution, a 27-schedule sweep, one
short arc, four short navigation runs) into ``-quick`` sub-folders, so that a full run and a
quick one never overwrite each other.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from .. import __version__
from ..defaults import PAPER
from . import batch
from . import errormap as em

FORMAT = 1
SETTINGS = {"n_panels": PAPER.n_panels, "dt_s": PAPER.dt, "ramp": "linear",
            "controller": "paper-nn (shipped network)", "lookahead_s": PAPER.lookahead_s}
"""The paper's settings every run here uses ("All of the sample navigation cases were
performed with the flow solver using a time step of dt = 0.0025 s and 40 panels")."""

# (case of errormap.PAPER_CASES, initial speed [m/s], sampling interval [s]): Fig. 12's
# caption (V = 1.5 m/s and Delta T = 0.25 s; 1.0 m/s and 1.0 s; 0.5 m/s and 0.25 s) plus the
# 1.0 m/s, 0.25 s run that its text compares the 1.0 s sampling with; Figs. 13-14 at 1.0 m/s
NAV_VARIANTS = {"fig12": [("case1_random", 1.5, 0.25), ("case1_random", 1.0, 1.0),
                          ("case1_random", 0.5, 0.25), ("case1_random", 1.0, 0.25)],
                "fig13": [("case2_square", 1.0, 0.25)],
                "fig14": [("case3_abrupt", 1.0, 0.25)]}
QUICK_NAV = {"fig12": [("case1_random", 1.0, 1.0), ("case1_random", 1.0, 0.25)],
             "fig13": [("case2_square", 1.0, 0.25)], "fig14": [("case3_abrupt", 1.0, 0.25)]}
QUICK_NAV_TIME_S = 2.5   # --quick: each navigation run stops after this [s]
QUICK_ARC_C = 3.0        # --quick: the one error-study arc (R/c 16, V/c 1.2) this long [c]
QUICK_SWEEP_STEP_DEG = 30.0  # --quick: the sweep's angles -30, 0, 30 (27 schedules)
FIG8_SCHEDULE = {"times": [0.25, 0.5], "theta_te_deg": [0.0, 20.0], "ramp": "linear"}
FIG8_T_END = 1.5         # as tests/physics/test_vehicle.py::test_fig8_transient_...
KEEP_EVERY = 20          # navigation traces: every 20th step (0.05 s) is kept


@dataclass(frozen=True)
class FigureRun:
    """One figure run: ``figure`` "fig4", "fig5", "fig8", or a navigation figure ("fig12",
    "fig13", "fig14") with its case, initial speed [m/s], sampling [s] and time limit [s]."""

    figure: str
    quick: bool = False
    case: str = ""
    speed: float = 0.0
    sampling_s: float = 0.0
    max_time_s: float = 0.0

    @property
    def run_id(self) -> str:
        tail = f"_{self.case}_V{self.speed:g}_T{self.sampling_s:g}" if self.case else ""
        return f"{self.figure}{tail}" + ("-quick" if self.quick else "")


def folders(out_dir: Path, quick: bool) -> dict[str, Path]:
    """Where each stage keeps its results."""
    s = "-quick" if quick else ""
    return {k: Path(out_dir) / f"{k}{s}" for k in ("figures", "sweep", "errormap")}


def figure_runs(quick: bool = False) -> list[FigureRun]:
    runs = [FigureRun("fig4", quick), FigureRun("fig5", quick), FigureRun("fig8", quick)]
    for fig, variants in (QUICK_NAV if quick else NAV_VARIANTS).items():
        for case, v, ts in variants:
            # a slower start needs longer for the same path: the case's limit / V [m/s]
            tmax = QUICK_NAV_TIME_S if quick else em.PAPER_CASES[case]["max_time_s"] / min(v, 1)
            runs.append(FigureRun(fig, quick, case, v, ts, tmax))
    return runs


def sweep_cases(quick: bool = False):
    from . import sweep

    return sweep.paper_cases(step_deg=QUICK_SWEEP_STEP_DEG if quick else PAPER.sweep_step_deg)


def arc_runs(quick: bool = False) -> list:
    """The error study's arcs (paper-nn, 20 c long, dt 0.0025 s; --quick: one short arc)."""
    if quick:
        return [em.ArcRun(16.0, 1.2, length_c=QUICK_ARC_C, dt=PAPER.dt)]
    return [em.ArcRun(float(r), float(v), dt=PAPER.dt) for r in em.RADII for v in em.SPEEDS]


# --------------------------------------------------------------------------------------------
# The figure jobs
# --------------------------------------------------------------------------------------------
def run_key(run: FigureRun) -> dict:
    """Everything that makes a figure run's record; a record with another key is stale."""
    key = {"run": asdict(run), "settings": SETTINGS, "biofoil_version": __version__,
           "code_sha256": batch.code_fingerprint()}   # a changed law flies the run again
    if run.case:
        key["controller_sha256"] = em.controller_fingerprint("paper-nn")
        key["waypoints"] = em.PAPER_CASES[run.case]["points"]
    return key


def _thin(x) -> list:
    return np.asarray(x)[::KEEP_EVERY].tolist()


def cylinder_record(quick: bool) -> dict:
    from .validation.cases import cylinder

    r = cylinder(quick)
    t, beta, cp, exact = r.series["worst"]
    return {"checks": [asdict(c) for c in r.checks],
            "series": {"t_s": float(t), "beta_deg": np.degrees(beta).tolist(),
                       "cp": np.asarray(cp).tolist(), "cp_exact": np.asarray(exact).tolist()}}


def plunge_record(quick: bool) -> dict:
    from .validation.cases import plunge

    r = plunge(quick)
    series = {str(n): {"t": np.asarray(t).tolist()[::2], "cy": np.asarray(cy).tolist()[::2],
                       "cx": np.asarray(cx).tolist()[::2]} for n, (t, cy, cx) in r.series.items()}
    return {"checks": [asdict(c) for c in r.checks], "tables": r.tables, "series": series}


def transient_record(quick: bool) -> dict:
    """Fig. 8: a free vehicle, the tail ramped linearly to +20 deg over 0.25-0.5 s; the
    lateral position of the centre of mass and of the mid-chord (the test's lever arm)."""
    from ..config import parse_case
    from ..sim.freeswim import run_free

    case = parse_case({"schedule": FIG8_SCHEDULE, "body": {"n_panels": PAPER.n_panels},
                       "solver": {"dt": PAPER.dt, "t_end": FIG8_T_END},
                       "output": {"n_snapshots": 0}}, "fig8")
    a = run_free(case).arrays()
    c = case.body.chord
    y_mid = a["y"] + np.sin(a["theta"]) * (0.5 - case.vehicle.cg_c) * c
    early = (a["time"] > 0.25) & (a["time"] < 0.6)
    i = int(np.flatnonzero(early)[np.argmin(y_mid[early])])
    return {"min_y_mid_c": float(y_mid[i] / c), "t_min_s": float(a["time"][i]),
            "final_y_mid_c": float(y_mid[-1] / c), "final_y_c": float(a["y"][-1] / c),
            "final_heading_deg": float(np.degrees(a["theta"][-1])),
            "series": {"t": a["time"][::4].tolist(), "y_c": (a["y"][::4] / c).tolist(),
                       "y_mid_c": (y_mid[::4] / c).tolist(),
                       "theta_te_deg": np.degrees(a["theta_te"][::4]).tolist()}}


def navigation_record(run: FigureRun) -> dict:
    """One of Figs. 12-14's runs: the paper's sample case from (0, 0) toward -x, the shipped
    network, linear ramps, 40 panels, dt 0.0025 s."""
    import warnings

    from ..config import parse_case
    from ..control.controllers import ControllerContext, make_controller
    from ..control.navigation import Path2D, navigate

    pts = em.PAPER_CASES[run.case]["points"]
    case = parse_case({"waypoints": {"points": pts}, "initial": {"speed": run.speed},
                       "body": {"n_panels": PAPER.n_panels}, "solver": {"dt": PAPER.dt},
                       "navigation": {"sampling_s": run.sampling_s,
                                      "lookahead_s": PAPER.lookahead_s,
                                      "max_time_s": run.max_time_s, "controller": "paper-nn",
                                      "ramp": "linear"},
                       "output": {"snapshot_times": [0.0]}}, run.run_id)
    ctrl = make_controller("paper-nn", ControllerContext.from_case(case))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = navigate(case, Path2D(pts), ctrl, run.sampling_s, PAPER.lookahead_s,
                       run.max_time_s, ramp="linear")
    c = case.body.chord
    a = res.record.arrays()
    rate = np.abs(np.diff(a["theta_te"])) / case.solver.dt
    path = res.path.point(np.linspace(0, res.path.length, 400)) / c
    return {**res.summary(c), "max_tail_rate_deg_s": float(np.degrees(rate.max())),
            "max_abs_theta_te_deg": float(np.degrees(np.abs(a["theta_te"]).max())),
            "series": {"x_c": _thin(a["x"] / c), "y_c": _thin(a["y"] / c),
                       "path_c": path.tolist(), "waypoints_c": (np.asarray(pts) / c).tolist(),
                       "outlines_c": [(s[1] / c).tolist() for s in res.record.snapshots]}}


def figure_record(run: FigureRun) -> dict:
    """The batch's job: one figure run's record (a failing run recorded as failed)."""
    out = {"format": FORMAT, "run_id": run.run_id, "key": run_key(run), "status": "ok",
           "error": ""}
    try:
        if run.figure == "fig4":
            out.update(cylinder_record(run.quick))
        elif run.figure == "fig5":
            out.update(plunge_record(run.quick))
        elif run.figure == "fig8":
            out.update(transient_record(run.quick))
        else:
            out.update(navigation_record(run))
    except Exception as exc:  # recorded; the other figures go on
        out.update({"status": "failed", "error": f"{exc.__class__.__name__}: {exc}"})
    return out


def read_figure(folder: Path, run: FigureRun) -> dict | None:
    """A figure run's record if it is finished and current (its key matches), else None."""
    rec = batch.read_record(Path(folder) / f"{run.run_id}.json", FORMAT)
    if rec is None or rec.get("status") != "ok" or rec.get("key") != _json(run_key(run)):
        return None
    return rec


def _json(obj):
    import json

    from ..io import json_text

    return json.loads(json_text(obj))


# --------------------------------------------------------------------------------------------
# The stages
# --------------------------------------------------------------------------------------------
def reusable(out_dir: Path, quick: bool) -> dict[str, int]:
    """How many finished, current results each stage finds in ``out_dir``."""
    from . import sweep

    f = folders(out_dir, quick)
    spec, cases = sweep.SweepSpec(), sweep_cases(quick)
    p = sweep.plan(cases)
    done = sweep.finished_test(spec, p)
    arcs = arc_runs(quick)
    return {"figures": sum(read_figure(f["figures"], r) is not None for r in figure_runs(quick)),
            "sweep": sum(done(sweep.case_path(f["sweep"], cid)) for cid in p.canonical),
            "errormap": em.reusable(arcs, f["errormap"])}


def run_figures(out_dir: Path, quick: bool = False, workers: int | None = None,
                progress=None) -> list[dict | None]:
    """Run the figure jobs not yet finished and current; their records (None: failed)."""
    folder = folders(out_dir, quick)["figures"]
    folder.mkdir(parents=True, exist_ok=True)
    runs = figure_runs(quick)
    jobs = [batch.Job((r,), folder / f"{r.run_id}.json") for r in runs]
    wanted = {j.path.name: r for j, r in zip(jobs, runs, strict=True)}
    batch.run_batch(figure_record, jobs, workers, None, progress,
                    finished=lambda p: read_figure(folder, wanted[Path(p).name]) is not None)
    return [read_figure(folder, r) for r in runs]


def run_training_sweep(out_dir: Path, quick: bool = False, workers: int | None = None,
                       progress=None) -> dict:
    """The paper's sweep (Fig. 9) on the paper's settings: ``biofoil sweep --paper``'s runner."""
    from . import sweep

    cmd = "biofoil paper" + (" --quick" if quick else "")
    return sweep.run_sweep(sweep_cases(quick), sweep.SweepSpec(), folders(out_dir, quick)["sweep"],
                           workers, None, progress, {"command": cmd,
                                                     "biofoil_version": __version__})


def run_error_study(out_dir: Path, quick: bool = False, workers: int | None = None,
                    progress=None) -> list[dict]:
    """Fig. 11's arcs with the shipped network: ``biofoil errormap``'s runner."""
    return em.run_errormap(arc_runs(quick), folders(out_dir, quick)["errormap"], workers, None,
                           None, progress)


def error_rows(out_dir: Path, quick: bool = False) -> list[dict]:
    """The error study's rows from the run files there are (stale or missing: "missing")."""
    runs, folder = arc_runs(quick), folders(out_dir, quick)["errormap"]
    if not (folder / "runs").is_dir():
        return []
    return em.write_rows(runs, folder, em.current_test(runs, folder))
