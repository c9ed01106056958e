"""Controller tuning on training paths that exclude the error-map arcs (issue 8).

The training paths (:data:`TRAINING_PATHS`) start at the vehicle's initial position tangent
to its heading (toward -x), like the error-map arcs, but none of them is an error-map arc:
arcs of R/c = 3 and 12 (the map has 2, 4, 8, 16, 32) at V/c = 1.45 and 2.0 (the map has 1.2,
1.7, 2.2), a cosine wave at V/c = 1.0 and a seeded random spline at V/c = 2.45, so that the
speeds bracket the map's (a first tuning at 1.3-2.0 pushed the gains to the stability edge of
its fastest path, beyond which V/c = 2.2 would lie). :func:`tune` is a coordinate
(compass) search: each round tries every parameter up and down by its step, keeps a change
that lowers the score, and halves the steps after a round without improvement (integer
parameters keep a step of 1). The score of a
parameter set is mean(rms) + 0.2 mean(max) of the path error over the training paths, in
chords, with 1 c added for every path not completed. ``biofoil tune los-pid`` runs it and
writes the gains file that is shipped as ``biofoil/data/los_pid.json``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..defaults import PAPER
from ..io import json_text
from . import batch

C = PAPER.chord


@dataclass(frozen=True)
class TrainingPath:
    name: str
    points_c: tuple          # waypoints in chords, ((x, y), ...)
    speed_c: float           # initial V / c [1/s]


def _arc_c(radius: float, length: float, side: float) -> tuple:
    phi = np.linspace(0.0, length / radius, max(3, int(np.ceil(2 * length)) + 1))
    return tuple((float(-radius * np.sin(p)), float(side * radius * (1 - np.cos(p))))
                 for p in phi)


def _cosine_c(amp: float, wavelength: float, length: float) -> tuple:
    x = np.linspace(0.0, length, max(3, int(np.ceil(2 * length)) + 1))
    return tuple((float(-xx), float(amp * (1 - np.cos(2 * np.pi * xx / wavelength))))
                 for xx in x)


def _spline_c(seed: int, n: int = 5, spacing: float = 2.0, amp: float = 0.8) -> tuple:
    rng = np.random.default_rng(seed)
    y = np.concatenate([[0.0, 0.0], np.round(rng.uniform(-amp, amp, n - 2), 3)])
    return tuple((float(-spacing * i), float(y[i])) for i in range(n))


TRAINING_PATHS = (
    TrainingPath("arc_R3_right_V1.45", _arc_c(3.0, 6.0, -1.0), 1.45),
    TrainingPath("arc_R12_left_V2.0", _arc_c(12.0, 6.0, 1.0), 2.0),
    TrainingPath("cosine_A0.5_L8_V1.0", _cosine_c(0.5, 8.0, 8.0), 1.0),
    TrainingPath("spline_seed3_V2.45", _spline_c(3), 2.45),
)

PARAMS = {  # name: (kind, initial step); 'mul' steps multiply/divide, 'add' steps add/subtract
    "los-pid": {"delta_c": ("mul", 1.5), "kp": ("mul", 1.5), "ki": ("mul", 2.0),
                "kd": ("add", 0.1), "preview_c": ("add", 0.2)},
    "mpc": {"w_heading": ("mul", 2.0), "w_rate": ("mul", 3.0),
            "disturbance_gain": ("add", 0.25), "horizon": ("add", 1)},
}
BOUNDS = {"kd": (0.0, 2.0), "preview_c": (0.0, 2.0), "disturbance_gain": (0.0, 1.0),
          "horizon": (2, 8)}
INTEGER = {"horizon"}


def run_path(tp: TrainingPath, controller: str, options: dict, dt: float = PAPER.dt,
             chord: float = C) -> dict:
    """Fly one training path with a controller; rms/max error [c], completed."""
    import warnings

    from ..config import parse_case
    from ..control.controllers import ControllerContext, make_controller
    from ..control.navigation import Path2D, navigate
    from ..sim.simulation import SimulationDiverged

    pts = (np.asarray(tp.points_c) * chord).tolist()
    path = Path2D(pts)
    t_max = 1.5 * path.length / (tp.speed_c * chord)
    case = parse_case({"waypoints": {"points": pts}, "initial": {"speed": tp.speed_c * chord},
                       "navigation": {"max_time_s": t_max, "ramp": "linear"}, "solver": {"dt": dt},
                       "output": {"n_snapshots": 0}}, tp.name)
    ctrl = make_controller(controller, ControllerContext.from_case(case), options)
    start = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = navigate(case, path, ctrl, PAPER.sampling_s, PAPER.lookahead_s, t_max)
    except SimulationDiverged as exc:
        return {"path": tp.name, "status": "failed", "error": str(exc), "rms_error_c": 1.0,
                "max_error_c": 1.0, "completed": False}
    s = res.summary(chord)
    return {"path": tp.name, "status": "ok", "rms_error_c": s["rms_error_c"],
            "max_error_c": s["max_error_c"], "completed": s["completed"],
            "wall_s": time.perf_counter() - start}


def score(results: list[dict]) -> float:
    """mean(rms) + 0.2 mean(max) [c], plus 1 c for every path not completed."""
    rms = np.mean([r["rms_error_c"] for r in results])
    mx = np.mean([r["max_error_c"] for r in results])
    return float(rms + 0.2 * mx + sum(0.0 if r["completed"] else 1.0 for r in results))


def evaluate(controller: str, options: dict, paths=TRAINING_PATHS, workers: int = 2,
             dt: float = PAPER.dt, pool=None) -> tuple[float, list[dict]]:
    """(score, per-path results) of one parameter set: the paths flown on ``pool`` (see
    :func:`biofoil.studies.batch.process_pool`), else on ``workers`` local processes (1 or
    fewer: serially here)."""
    jobs = [batch.Job((tp, controller, options, dt)) for tp in paths]
    res = batch.run_batch(run_path, jobs, workers=workers if workers > 1 else 0, pool=pool)
    return score(res), res


def tune(controller: str, start: dict, out: str | Path, rounds: int = 2, workers: int = 2,
         dt: float = PAPER.dt, progress=None) -> dict:
    """Coordinate search from ``start`` (see the module docstring); writes ``out`` (JSON:
    the best gains, the training paths, every evaluation) after each evaluation and returns
    it."""
    from contextlib import nullcontext

    from .. import __version__
    from ..io import git_hash, write_text_atomic

    specs = PARAMS[controller]
    steps = {k: v[1] for k, v in specs.items()}
    history = []
    out = Path(out)
    doc = {"controller": controller, "gains": dict(start), "score": None,
           "training_paths": [{"name": tp.name, "speed_c": tp.speed_c,
                               "points_c": [list(p) for p in tp.points_c]}
                              for tp in TRAINING_PATHS],
           "score_definition": "mean(rms) + 0.2 mean(max) error over the paths [c], +1 per "
                               "path not completed", "dt": dt, "history": history,
           "biofoil_version": __version__, "git_hash": git_hash()}

    def save():
        write_text_atomic(out, json_text(doc, indent=1), suffix=".json")

    ctx = batch.process_pool(workers) if workers > 1 else nullcontext()
    with ctx as pool:
        def ev(g):
            t0 = time.perf_counter()
            sc, res = evaluate(controller, g, workers=workers, dt=dt, pool=pool)
            history.append({"gains": dict(g), "score": sc, "paths": res,
                            "wall_s": time.perf_counter() - t0})
            if progress:
                progress(len(history), g, sc)
            return sc

        best = dict(start)
        best_sc = ev(best)
        doc["score"] = best_sc
        save()
        for _ in range(rounds):
            improved = False
            for k, (kind, _) in specs.items():
                for direction in (1, -1):
                    g = dict(best)
                    if kind == "mul":
                        g[k] = best[k] * steps[k] ** direction
                    else:
                        g[k] = best[k] + direction * steps[k]
                    lo, hi = BOUNDS.get(k, (1e-9, np.inf))
                    g[k] = float(np.clip(g[k], lo, hi))
                    if k in INTEGER:
                        g[k] = int(round(g[k]))
                    if g[k] == best[k]:
                        continue
                    sc = ev(g)
                    if sc < best_sc:
                        best, best_sc, improved = g, sc, True
                        doc["gains"], doc["score"] = dict(best), best_sc
                        save()
                        break
                    save()
            if not improved:
                for k, (kind, _) in specs.items():
                    if k not in INTEGER:
                        steps[k] = steps[k] ** 0.5 if kind == "mul" else steps[k] / 2
    doc["gains"], doc["score"] = best, best_sc
    save()
    return doc
