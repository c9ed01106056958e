"""`biofoil bench`: speed figures measured side by side with the NumPy reference kernels in the
same run (issue [speed]). Every figure is the minimum over repeats of the median of a few
timings. Targets (2-core machine) are reported beside the measurements."""

from __future__ import annotations

import numbers
import os
import platform
import statistics
import time

import numpy as np

from .. import __version__
from ..defaults import PAPER
from ..io import git_hash

TARGETS = {
    "wake_kernel_pairs_per_s_M5000": 5.0e9,
    "wake_kernel_speedup_vs_numpy_M5000": 50.0,
    "reference_run_s_direct": 10.0,
    "reference_run_s_approximate": 3.0,
    "training_case_s": 0.15,
    "non_wake_step_us_40_panels": 100.0,
    "self_propelled_mission_s": 60.0,
    "self_propelled_mission_peak_mib": 1024.0,
    "threading_busy_over_quiet_default": 1.2,
    "startup_one_step_run_s": 1.5,
    "training_case_speedup_vs_numpy": 25.0,
    "non_wake_deforming_step_us_40_panels": 150.0,
    "env_actions_per_s": 100.0,
    "env_busy_over_quiet": 0.8,
}
AT_LEAST = frozenset({"wake_kernel_pairs_per_s_M5000", "wake_kernel_speedup_vs_numpy_M5000",
                      "training_case_speedup_vs_numpy", "env_actions_per_s",
                      "env_busy_over_quiet"})
"""The targets that are lower bounds; the others are upper bounds."""


def verdicts(measured: dict, targets: dict = TARGETS) -> dict:
    """Each target against its figure in ``measured`` (``vs_targets``): the bound ("at most"
    or "at least"), the figure, whether it is met, and ``factor_off``, the factor it is off by
    (the figure over the target for an upper bound, the target over the figure for a lower
    one: 1 or less is met, 1.5 is 50 % short); figures not measured are None."""
    out = {}
    for key, target in targets.items():
        v = measured.get(key)
        upper = key not in AT_LEAST
        row = {"bound": "at most" if upper else "at least", "target": target, "measured": None,
               "met": None, "factor_off": None}
        if isinstance(v, numbers.Real) and not isinstance(v, bool) and np.isfinite(v):
            off = v / target if upper else (target / v if v > 0 else float("inf"))
            row.update(measured=v, met=bool(off <= 1.0), factor_off=off)
        out[key] = row
    return out


MISSION = {"initial": {"speed": 1.0},
           "gait": {"kind": "tail-beat", "frequency_hz": 1.75, "amplitude_deg": 15.0},
           "drag": {"model": "ittc57"}, "output": {"n_snapshots": 0}}
"""The self-propelled mission of `bench` (issue [swim] 7): a tail-beat swimmer with the ITTC-57
drag, the far wake amalgamated (the free-swimming default), dt = 0.0025 s."""


def best_median(fn, repeats: int, inner: int) -> float:
    """The minimum over ``repeats`` of the median of ``inner`` timings of ``fn()`` [s]."""
    best = np.inf
    for _ in range(repeats):
        ts = []
        for _ in range(inner):
            t = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t)
        best = min(best, statistics.median(ts))
    return best


def _host() -> dict:
    import numba

    return {"node": platform.node(), "machine": platform.machine(),
            "processor": platform.processor(), "cpu_count": os.cpu_count(),
            "numba_threads": numba.get_num_threads(), "python": platform.python_version(),
            "numpy": np.__version__, "numba": numba.__version__}


def wake_kernel(ms, repeats, numpy_max_m):
    from ..flow.singularities import blob_velocity, blob_velocity_np

    rows = []
    for m in ms:
        rng = np.random.default_rng(m)
        pos = rng.normal(size=(m, 2))
        g = rng.normal(size=m)
        blob_velocity(pos[:10], g[:10], 0.01, pos[:10])  # compile outside the timing
        t_nb = best_median(lambda pos=pos, g=g: blob_velocity(pos, g, 0.01, pos), repeats, 3)
        row = {"M": m, "numba_s": t_nb, "numba_pairs_per_s": m * m / t_nb}
        if m <= numpy_max_m:
            t_np = best_median(lambda pos=pos, g=g: blob_velocity_np(pos, g, 0.01, pos),
                           max(1, repeats - 1), 1)
            row.update({"numpy_s": t_np, "numpy_pairs_per_s": m * m / t_np,
                        "speedup": t_np / t_nb})
        rows.append(row)
    return rows


def _vehicle_flow(n_panels=PAPER.n_panels, dt=PAPER.dt, backend="numba"):
    from ..body.vehicle import VertebraBody
    from ..sim.model import UnsteadyFlow

    vb = VertebraBody(n_panels=n_panels, backend=backend)
    return UnsteadyFlow(vb.contour(0.0), np.array([PAPER.cg_c * vb.chord, 0.0]), dt,
                        PAPER.core_c * vb.chord, u_ref=1.0, backend=backend), vb


def _synthetic_wake(m, chord=0.612):
    """m vortices in a wavy street behind the trailing edge, zero total circulation."""
    from ..flow.wake import Wake

    s = np.linspace(0.02, 20.0, max(m, 1)) * chord
    pos = np.column_stack([chord + s, 0.2 * chord * np.sin(s / chord)])
    g = 0.01 * np.sin(3.0 * s / chord)
    g -= g.mean()
    return Wake(pos[:m], g[:m], np.full(m, np.nan))


def step_time(ms, repeats, reference_max_m):
    """Time of one full step (solve + shed/convect) at 40 panels with a wake of M vortices."""
    from ..body.kinematics import Pose

    rows = []
    pose = Pose(0.0, 0.0, 0.0, -1.0, 0.0, 0.0)
    for m in ms:
        flows = {b: _vehicle_flow(backend=b)[0] for b in ("numba", "numpy")}
        wake = _synthetic_wake(m)

        def one(backend="numba", wake=wake, flows=flows):
            flow = flows[backend]
            flow.state.wake = wake
            flow.state.phi_hist = []
            flow.advance(flow.solve(PAPER.dt, pose))

        one()
        t_nb = best_median(one, repeats, 5)
        row = {"M": m, "numba_ms": 1e3 * t_nb}
        if m <= reference_max_m:
            t_np = best_median(lambda: one("numpy"), max(1, repeats - 1), 2)
            row.update({"numpy_ms": 1e3 * t_np, "speedup": t_np / t_nb})
        rows.append(row)
    return rows


AMALGAMATION = {"amalgamate_far_c": 3.0, "amalgamate_frac": 0.1}


def reference_run(n_steps, approximate: bool = False, backend: str = "numba"):
    """The free-swimming reference: 40 panels, dt = 0.0025 s, a gentle turn (theta_TE 0 -> 5
    deg over 1 s from t = 0.25 s), ``n_steps`` steps; returns (wall [s], final state)."""
    from ..config import parse_case
    from ..sim.freeswim import run_free

    solver = {"dt": 0.0025, "t_end": n_steps * 0.0025,
              **(AMALGAMATION if approximate else {"amalgamate_far_c": 0.0})}
    case = parse_case({"schedule": {"times": [0.25, 1.25], "theta_te_deg": [0.0, 5.0]},
                       "solver": solver, "output": {"n_snapshots": 0}})
    t = time.perf_counter()
    rec = run_free(case, backend=backend)
    wall = time.perf_counter() - t
    a = rec.arrays()
    return wall, np.array([a["x"][-1], a["y"][-1], a["theta"][-1]]), len(rec.final_wake)


def deforming_step(repeats):
    """Time of one step at M = 0 while the body deforms (body matrices rebuilt every step),
    numba and NumPy reference side by side [ms]."""
    from ..body.kinematics import Pose

    built = {b: _vehicle_flow(backend=b) for b in ("numba", "numpy")}
    pose = Pose(0.0, 0.0, 0.0, -1.0, 0.0, 0.0)
    angles = iter(np.radians(np.linspace(0.0, 20.0, 100_000)))

    def one(backend="numba"):
        flow, vb = built[backend]
        th = next(angles)
        flow.set_shape(vb.contour(th))
        flow.state.wake = _synthetic_wake(0)
        flow.state.phi_hist = []
        flow.advance(flow.solve(PAPER.dt, pose, vb.contour_rate(th, 1.0)))

    one()
    t_nb = best_median(one, repeats, 5)
    t_np = best_median(lambda: one("numpy"), max(1, repeats - 1), 3)
    return {"numba_ms": 1e3 * t_nb, "numpy_ms": 1e3 * t_np, "speedup": t_np / t_nb}


def multipole_error():
    """Largest error of the body multipole (panels on distant vortices) over a synthetic
    20-chord wake, relative to the largest panel-induced velocity there."""
    from ..flow.farfield import panels_velocity_far
    from ..flow.singularities import panels_velocity_np

    flow, _ = _vehicle_flow()
    pan = flow.body_panels
    rng = np.random.default_rng(0)
    sigma, gamma = rng.normal(size=pan.n), np.full(pan.n, 0.5)
    pts = _synthetic_wake(5000).pos
    ref = panels_velocity_np(pan.nodes, sigma, gamma, pts)
    err = np.abs(panels_velocity_far(pan.nodes, sigma, gamma, pts) - ref).max()
    return {"points": len(pts), "max_error_relative": float(err / np.abs(ref).max())}


def training_cases(n, backend: str = "numba"):
    """Wall time of ``n`` paper training cases (700 steps each), serial."""
    from ..config import parse_case
    from ..sim.freeswim import run_free

    combos = [(10, 20, -10), (-30, 0, 30), (30, 30, 30), (0, 10, 20), (-20, -10, 0),
              (20, -10, 10), (-10, 30, 0), (0, 0, 0)][:n]
    t = time.perf_counter()
    for a, b, c in combos:
        run_free(parse_case({"schedule": {"times": [0.25, 0.5, 0.75, 1.0],
                                          "theta_te_deg": [0.0, a, b, c]},
                             "output": {"n_snapshots": 0}}), backend=backend)
    return time.perf_counter() - t


def mission_child(n_steps: int) -> None:
    """Run the MISSION for ``n_steps`` steps and print JSON (wall [s], peak RSS [MiB],
    distance [chords], final vortex count): the body of :func:`self_propelled_mission`'s
    subprocess, so that the peak memory is the mission's alone."""
    import json
    import resource

    from ..config import parse_case
    from ..sim.freeswim import run_free

    case = parse_case({**MISSION, "solver": {"t_end": n_steps * PAPER.dt}})
    run_free(parse_case({**MISSION, "solver": {"t_end": 10 * PAPER.dt}}))  # compile, caches
    t = time.perf_counter()
    rec = run_free(case)
    wall = time.perf_counter() - t
    a = rec.arrays()
    dist = float(np.hypot(a["x"][-1] - a["x"][0], a["y"][-1] - a["y"][0]) / PAPER.chord)
    print(json.dumps({"steps": n_steps, "wall_s": wall, "distance_c": dist,
                      "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                      "vortices_end": len(rec.final_wake),
                      "cruise_speed": rec.swimming().get("cruise_speed")}))


def self_propelled_mission(n_steps: int = 24_000) -> dict:
    """The MISSION in a fresh interpreter (its peak memory its own): wall time, peak RSS,
    distance covered."""
    import json
    import subprocess
    import sys

    code = f"from biofoil.studies.bench import mission_child; mission_child({int(n_steps)})"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=3600)
    return json.loads(out.stdout.strip().splitlines()[-1])


def run_bench(quick: bool = False, progress=None, only=None) -> dict:
    """All benchmark figures as a dict (JSON-ready)."""
    def note(msg):
        if progress:
            progress(msg)

    reps = 2 if quick else 3
    if only:  # some of the issue [rl] figures alone (`python -m biofoil.studies.bench`)
        out = {"git_hash": git_hash(), "host": _host(), "quick": quick}
        _extra(out, quick, note, only)
        return out
    out = {"biofoil_version": __version__, "git_hash": git_hash(), "host": _host(),
           "backend": "numba (numpy_* and speedup figures: the numpy backend, same run)",
           "quick": quick, "method": "minimum over repeats of the median of several timings",
           "targets": TARGETS}
    note("wake kernel")
    out["wake_kernel"] = wake_kernel([1000, 5000] if quick else [1000, 5000, 20000], reps,
                                     5000 if quick else 20000)
    note("step time")
    out["step_time"] = step_time([0, 1000, 5000], reps, 5000)
    note("reference run")
    n_ref = 1000 if quick else 5000
    w_d, end_d, m_d = reference_run(n_ref)
    w_a, end_a, m_a = reference_run(n_ref, approximate=True)
    # the NumPy reference on the run's first steps (all of it would take many minutes)
    n_pre = 200 if quick else 500
    w_pre, _, _ = reference_run(n_pre)
    w_pre_np, _, _ = reference_run(n_pre, backend="numpy")
    out["reference_run_prefix"] = {"steps": n_pre, "wall_s": w_pre, "numpy_wall_s": w_pre_np,
                                   "speedup": w_pre_np / w_pre}
    out["reference_run"] = {"steps": n_ref, "wall_s_direct": w_d, "wall_s_approximate": w_a,
                            "approximation": AMALGAMATION, "vortices_direct": m_d,
                            "vortices_approximate": m_a,
                            "position_change_c": float(np.hypot(*(end_a - end_d)[:2]) / 0.612),
                            "heading_change_deg": float(np.degrees(end_a[2] - end_d[2]))}
    note("training cases")
    n_tc = 2 if quick else 8
    wt = training_cases(n_tc)
    wt_np = training_cases(1, backend="numpy")
    out["training_cases"] = {"n": n_tc, "wall_s": wt, "per_case_s": wt / n_tc,
                             "numpy_reference_per_case_s": wt_np,
                             "speedup": wt_np / (wt / n_tc)}
    note("deforming step, multipole error")
    out["deforming_step"] = deforming_step(reps)
    out["multipole"] = multipole_error()
    note("self-propelled mission")
    n_m = 2000 if quick else 24_000
    out["self_propelled_mission"] = self_propelled_mission(n_m)
    _extra(out, quick, note)
    k5 = next((r for r in out["wake_kernel"] if r["M"] == 5000), None)
    out["vs_targets"] = {
        "wake_kernel_pairs_per_s_M5000": k5["numba_pairs_per_s"] if k5 else None,
        "wake_kernel_speedup_vs_numpy_M5000": k5.get("speedup") if k5 else None,
        "reference_run_s_direct": out["reference_run"]["wall_s_direct"] * (5000 / n_ref)
        if quick else out["reference_run"]["wall_s_direct"],
        "reference_run_s_approximate": out["reference_run"]["wall_s_approximate"]
        * (5000 / n_ref) if quick else out["reference_run"]["wall_s_approximate"],
        "training_case_s": out["training_cases"]["per_case_s"],
        "non_wake_step_us_40_panels": 1e3 * out["step_time"][0]["numba_ms"],
        "non_wake_deforming_step_us_40_panels": 1e3 * out["deforming_step"]["numba_ms"],
        "self_propelled_mission_s": out["self_propelled_mission"]["wall_s"] * (24_000 / n_m),
        "self_propelled_mission_peak_mib": out["self_propelled_mission"]["peak_rss_mib"],
        "threading_busy_over_quiet_default": out["threading"]["busy_over_quiet"]["auto"],
        "startup_one_step_run_s": out["startup"]["wall_s"],
        "training_case_speedup_vs_numpy": out["fused"]["training_case"]["speedup_vs_numpy"],
    }
    if quick:
        out["vs_targets"]["note"] = ("quick: the reference-run figure is scaled linearly from "
                                     f"{n_ref} steps and so underestimates the M^2 growth; the "
                                     "self-propelled mission's likewise from "
                                     f"{n_m} of 24,000 steps")
    return out


EXTRA = ("threading", "startup", "fused")
"""The figures of issue [rl] 1, 2 and 3, which ``python -m biofoil.studies.bench [NAME ...]``
[--quick] measures alone (the environment's, [rl] 4, are apps.gym_bench's: `biofoil bench`
adds them when gymnasium is installed)."""


def _extra(out: dict, quick: bool, note, only=EXTRA) -> None:
    from .bench_load import startup, threading_bench
    from .bench_step import bench_fused, step_profile

    if "fused" in only:
        note("fused step: training case and deforming step, fused / phases / NumPy")
        out["fused"] = bench_fused(quick)
        note("step profile: where a training case's time goes")
        out["fused"]["step_profile"] = step_profile()

    if "threading" in only:
        note("threading: quiet and one core busy")
        out["threading"] = threading_bench(1500 if quick else 3000)
    if "startup" in only:
        note("start-up of a one-step run")
        out["startup"] = startup(3 if quick else 5)


if __name__ == "__main__":  # pragma: no cover
    import json
    import sys

    args = [a for a in sys.argv[1:] if a != "--quick"]
    bad = [a for a in args if a not in EXTRA]
    if bad:
        sys.exit(f"unknown figure {bad[0]!r}; choose from {', '.join(EXTRA)}")
    print(json.dumps(run_bench("--quick" in sys.argv, lambda m: print(m, file=sys.stderr),
                               only=args or EXTRA), indent=2))
