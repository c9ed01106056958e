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


if __name__ == "__main__":  # pragma: no cover - a command
    import json
    import sys

    print(json.dumps(bench_fused("--quick" in sys.argv), indent=1))
