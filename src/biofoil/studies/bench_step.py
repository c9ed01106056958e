"""The fused compiled step's figures (issue [rl] item 1), side by side in one run: a paper
training case and the non-wake deforming step, fused (flow/fused.py), phase by phase
(``sim.model.FUSED = False``, the compiled path before the fusion) and on the NumPy
reference. ``python -m biofoil.studies.bench_step [--quick]`` prints the JSON.

Each time is the minimum over repeats of the median of several timings, the NumPy reference
too (with fewer repeats, ``numpy_repeats``, to bound the time: 1 with --quick, 2 without);
``loadavg`` is the 1, 5 and 15 minute load averages before and after (a shared machine
inflates the absolute times; the ratios are measured in the same run) and ``threads`` the
numba and BLAS thread settings the figures were taken with. The ``*_cpu_s`` figures are the
process's CPU time, which a busy machine stretches less than the wall time; run with
OPENBLAS_NUM_THREADS=1 and NUMBA_NUM_THREADS=1 on a busy machine, or the NumPy reference's
BLAS threads wait for the busy cores and its ratio comes out inflated (measured: 28.6 x by
wall time, 14-16 x single-threaded by CPU time, the same code under the same load)."""

from __future__ import annotations

import time

import numpy as np

from ..defaults import PAPER
from .bench import best_median
from .bench_load import loadavg

TARGETS = {"training_case_s": 0.15, "training_case_speedup_vs_numpy": 25.0,
           "non_wake_deforming_step_us": 150.0}


def thread_settings() -> dict:
    """numba's thread count and threading layer, the thread variables of the environment
    and, with threadpoolctl, each BLAS / OpenMP library's thread count."""
    import os

    import numba

    out = {"numba_threads": numba.get_num_threads(),
           "env": {k: os.environ.get(k) for k in ("BIOFOIL_THREADS", "NUMBA_NUM_THREADS",
                                                  "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",
                                                  "MKL_NUM_THREADS")}}
    try:
        from threadpoolctl import threadpool_info

        out["blas"] = [{k: i.get(k) for k in ("user_api", "internal_api", "num_threads")}
                       for i in threadpool_info()]
    except ImportError:  # pragma: no cover (a dependency of scikit-learn)
        out["blas"] = None
    return out


def _fused(on: bool):
    from ..sim import model

    model.FUSED = on


def training_case(backend: str = "numba") -> float:
    """Wall time [s] of one paper training case (700 steps, bench.training_cases')."""
    from .bench import training_cases

    return training_cases(1, backend=backend)


def training_case_cpu(backend: str = "numba") -> float:
    """The process's CPU time [s] over one training case (all its threads: a busy machine
    stretches the wall time, less so this)."""
    c = time.process_time()
    training_case(backend)
    return time.process_time() - c


def deforming_stepper(backend: str = "numba"):
    """One step at M = 0 while the body deforms (bench.deforming_step's step): a callable."""
    from ..body.kinematics import Pose
    from ..body.vehicle import VertebraBody
    from ..flow.wake import Wake
    from ..sim.model import UnsteadyFlow

    vb = VertebraBody(n_panels=PAPER.n_panels, backend=backend)
    flow = UnsteadyFlow(vb.contour(0.0), np.array([PAPER.cg_c * vb.chord, 0.0]), PAPER.dt,
                        PAPER.core_c * vb.chord, u_ref=1.0, backend=backend)
    pose = Pose(0.0, 0.0, 0.0, -1.0, 0.0, 0.0)
    angles = iter(np.radians(np.linspace(0.0, 20.0, 100_000)))

    def one():
        th = next(angles)
        flow.set_shape(vb.contour(th))
        flow.state.wake = Wake()
        flow.state.phi_hist = []
        flow.advance(flow.solve(PAPER.dt, pose, vb.contour_rate(th, 1.0)))

    return one


def bench_fused(quick: bool = False) -> dict:
    """The figures (module docstring) as a JSON-ready dict."""
    from ..sim import model

    reps, np_reps = (2, 1) if quick else (3, 2)
    was = model.FUSED
    out: dict = {"loadavg_before": loadavg(), "targets": TARGETS, "repeats": reps,
                 "numpy_repeats": np_reps, "threads": thread_settings()}
    try:
        _fused(True)
        training_case()  # compile outside the timing
        tc = {}
        for name, on in (("fused_s", True), ("phases_s", False)):
            _fused(on)
            tc[name] = best_median(training_case, reps, 1)
        for name, on in (("fused_cpu_s", True), ("phases_cpu_s", False)):
            _fused(on)
            tc[name] = min(training_case_cpu() for _ in range(reps))
        _fused(True)
        tc["numpy_s"] = best_median(lambda: training_case("numpy"), np_reps, 1)
        tc["numpy_cpu_s"] = training_case_cpu("numpy") if not quick else None
        if tc["numpy_cpu_s"]:
            tc["cpu_speedup_vs_numpy"] = tc["numpy_cpu_s"] / tc["fused_cpu_s"]
        tc["speedup_vs_numpy"] = tc["numpy_s"] / tc["fused_s"]
        tc["phases_speedup_vs_numpy"] = tc["numpy_s"] / tc["phases_s"]
        tc["fused_over_phases"] = tc["fused_s"] / tc["phases_s"]
        out["training_case"] = tc
        ds = {}
        for name, on, backend in (("fused_us", True, "numba"), ("phases_us", False, "numba"),
                                  ("numpy_us", True, "numpy")):
            _fused(on)
            one = deforming_stepper(backend)
            one()
            ds[name] = 1e6 * best_median(one, np_reps if backend == "numpy" else reps,
                                   3 if backend == "numpy" else 20)
        ds["speedup_vs_numpy"] = ds["numpy_us"] / ds["fused_us"]
        ds["fused_over_phases"] = ds["fused_us"] / ds["phases_us"]
        out["deforming_step"] = ds
    finally:
        model.FUSED = was
    out["loadavg_after"] = loadavg()
    return out


PROFILE_PARTS = {
    "body_matrices": "the body's influence matrices and inverses, rebuilt when the shape "
                     "changes (UnsteadyFlow.set_shape)",
    "placement": "the panels and control-point velocities at the pose (UnsteadyFlow.place)",
    "fused_instant": "wake out of the body, the N + 3 solve with its double iteration, the "
                     "Kutta condition and Eq. 5 loads in one call (UnsteadyFlow._solve_fused)",
    "solve_dispatch": "UnsteadyFlow.solve's own work (the fused path's rule) and the "
                      "instants the fused call handed back, solved phase by phase "
                      "(counted: fused_handed_back)",
    "far_field_kernel": "the body's panels on the wake (farfield.panels_velocity_far)",
    "blob_kernel": "the wake on itself (singularities.blob_velocity)",
    "shed_convect": "shedding, convection and amalgamation (UnsteadyFlow.advance less the two "
                    "kernels)",
    "deformation": "the vertebrae's contour and its rate at t (Swimmer.deform)",
    "recorders": "the histories, impulse, bound energy and deformation work "
                 "(sim.record's recorders)",
    "other": "the rest: body dynamics and coupling, added mass, the clock's loop and checks",
}
"""The parts :func:`step_profile` splits a training case's wall time into."""


def profile_targets() -> list[tuple[object, str, str]]:
    """(owner, attribute, part) of each function :func:`step_profile` times: each is defined
    on its owner itself (a class's own ``__dict__`` or a module's global), none of them a
    phase method that ``UnsteadyFlow.fused_applies`` checks by identity."""
    from ..sim import freeswim, model, record

    return [(model.UnsteadyFlow, "set_shape", "body_matrices"),
            (model.UnsteadyFlow, "place", "placement"),
            (model.UnsteadyFlow, "_solve_fused", "fused_instant"),
            (model.UnsteadyFlow, "solve", "solve_dispatch"),
            (model, "panels_velocity_far", "far_field_kernel"),
            (model, "blob_velocity", "blob_kernel"),
            (model.UnsteadyFlow, "advance", "shed_convect"),
            (freeswim.Swimmer, "deform", "deformation"),
            (record.VehicleRecorder, "record", "recorders"),
            (record.WorkRecorder, "record", "recorders"),
            (record.SnapshotRecorder, "record", "recorders")]


def _own(obj, name):
    return obj.__dict__[name] if isinstance(obj, type) else getattr(obj, name)


def step_profile(case=None) -> dict:
    """Where a paper training case's wall time goes (issue [rl] 1, "what the profile shows in
    the way"): one training case (bench.training_cases' first, fused path, compiled and warm;
    ``case``: another callable instead) with the functions of :func:`profile_targets` wrapped
    in wall-clock timers, restored afterwards whatever happens. Exclusive times: a part that
    calls another is charged without it. The timers' own cost, about a microsecond a call,
    lands partly in the parts and partly in their callers or "other"; ``calls`` counts every
    call (set_shape's too when the shape has not changed and nothing is rebuilt), and
    ``fused_handed_back`` the instants the fused call gave back to the phases. Returns the
    total, each part's seconds, microseconds per step and share."""
    from ..flow import singularities
    from ..sim import model

    case = case or training_case
    spent = dict.fromkeys(PROFILE_PARTS, 0.0)
    calls = dict.fromkeys(PROFILE_PARTS, 0)
    handed_back = [0]
    stack: list[float] = []   # time charged to the callees of each open timer

    def timed(fn, part):
        def wrapper(*a, **k):
            t0 = time.perf_counter()
            stack.append(0.0)
            try:
                res = fn(*a, **k)
                if part == "fused_instant" and res is None:
                    handed_back[0] += 1
                return res
            finally:
                dt = time.perf_counter() - t0
                inner = stack.pop()
                spent[part] += dt - inner
                calls[part] += 1
                if stack:
                    stack[-1] += dt
        return wrapper

    targets = profile_targets()
    if singularities.blob_velocity is not model.blob_velocity:  # the one the step calls
        raise RuntimeError("sim.model's blob_velocity is not singularities'")
    saved = [(obj, name, _own(obj, name)) for obj, name, _ in targets]
    case()  # compiled and warm
    try:
        for (obj, name, part), (_, _, fn) in zip(targets, saved, strict=True):
            setattr(obj, name, timed(fn, part))
        t0 = time.perf_counter()
        case()
        total = time.perf_counter() - t0
    finally:
        for obj, name, fn in saved:
            setattr(obj, name, fn)
    spent["other"] = total - sum(v for k, v in spent.items() if k != "other")
    n = calls["deformation"]  # one deformation a step
    return {"case": "paper training case (bench.training_cases' first), fused, warm",
            "steps": n, "total_s": total, "calls": {k: v for k, v in calls.items() if v},
            "fused_handed_back": handed_back[0], "parts_s": spent,
            "parts_us_per_step": {k: 1e6 * v / max(n, 1) for k, v in spent.items()},
            "shares": {k: v / total for k, v in spent.items()}, "descriptions": PROFILE_PARTS}


if __name__ == "__main__":  # pragma: no cover - a command
    import json
    import sys

    print(json.dumps(bench_fused("--quick" in sys.argv), indent=1))
