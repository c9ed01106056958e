"""`biofoil bench`'s figures of issue [rl]: the threading policy on a quiet machine and with
one core busy (item 2), the start-up of a one-step run (item 3). Each run is a fresh
process; the load average is recorded beside every figure."""

from __future__ import annotations

import os
import statistics
import time

from .bench import reference_run

THREAD_MODES = ("auto", "1", "all")
"""BIOFOIL_THREADS values :func:`threading_bench` compares: the default, one thread, the whole
pool above the old size threshold (the behaviour before issue [rl] 2)."""


def swim_child(n_steps: int) -> None:
    """The direct reference run (:func:`reference_run`, its wake grows to ``n_steps``
    vortices, past the threading crossover) after a 10-step warm-up; prints its JSON wall
    time: the body of :func:`threading_bench`'s subprocesses."""
    import json

    reference_run(10)
    wall, _, m = reference_run(n_steps)
    print(json.dumps({"wall_s": wall, "vortices_end": m}))


def loadavg() -> list[float] | None:
    """The 1, 5 and 15 minute load averages (also studies.bench_step's), None where there
    are none."""
    try:
        return [round(v, 2) for v in os.getloadavg()]
    except OSError:  # pragma: no cover (no load average on this platform)
        return None


def _child(code: str, env: dict | None = None, timeout: float = 3600) -> dict:
    """Run ``code`` in a fresh interpreter that watches this process (batch.watch_parent:
    it exits if this one dies, even by SIGKILL); the JSON of its last line."""
    import json
    import subprocess
    import sys

    code = (f"from biofoil.studies.batch import watch_parent; watch_parent({os.getpid()})\n"
            + code)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=timeout, env={**os.environ, **(env or {})})
    return json.loads(out.stdout.strip().splitlines()[-1])


def busy_core():
    """A context manager: one other core kept busy (a Python busy loop in a child process,
    ended on the way out, whatever happens; the loop runs while its parent is this process,
    so it ends too if this one is killed, SIGKILL included)."""
    import contextlib
    import subprocess
    import sys

    @contextlib.contextmanager
    def cm():
        p = subprocess.Popen([sys.executable, "-c",
                              f"import os\nwhile os.getppid() == {os.getpid()}: pass"])
        try:
            time.sleep(0.2)
            yield p
        finally:
            p.kill()
            p.wait()

    return cm()


def threading_bench(n_steps: int = 3000, modes=THREAD_MODES) -> dict:
    """Issue [rl] 2: the wall time of the direct reference run over ``n_steps`` steps (a
    fresh process each) for each BIOFOIL_THREADS value in ``modes``, on the machine as it is
    ('quiet') and with one other core kept busy ('busy'), with the load average before each
    run; ``busy_over_quiet`` per mode (the default's target: at most 1.2)."""
    code = f"from biofoil.studies.bench_load import swim_child; swim_child({int(n_steps)})"
    rows = []
    for state in ("quiet", "busy"):
        import contextlib

        with busy_core() if state == "busy" else contextlib.nullcontext():
            for mode in modes:
                load = loadavg()
                r = _child(code, {"BIOFOIL_THREADS": mode})
                rows.append({"state": state, "threads": mode, "wall_s": r["wall_s"],
                             "vortices_end": r["vortices_end"], "loadavg_before": load})
    wall = {(r["state"], r["threads"]): r["wall_s"] for r in rows}
    return {"case": "direct reference run (reference_run)", "steps": n_steps,
            "vortices_end": sorted({r["vortices_end"] for r in rows}),  # measured, each run's
            "cpu_count": os.cpu_count(), "runs": rows,
            "busy_over_quiet": {m: wall["busy", m] / wall["quiet", m] for m in modes},
            "over_1_thread": {s: {m: wall[s, m] / wall[s, "1"] for m in modes}
                              for s in ("quiet", "busy")} if "1" in modes else None}


STARTUP_CASE = """[initial]
speed = 1.0
heading_deg = 180.0
[schedule]
times = [0.25, 0.5]
theta_te_deg = [0.0, 10.0]
[solver]
dt = 0.0025
t_end = 0.0025
[output]
n_snapshots = 1
"""
"""The one-step free-swimming case of :func:`startup` (the paper's vehicle, one step)."""


def startup(repeats: int = 3) -> dict:
    """Issue [rl] 3: the wall time of ``biofoil run`` on a one-step case in a fresh
    interpreter (``python -m biofoil run case.toml -o out.nc -q``) with warm caches: one run
    first fills numba's cache and writes biofoil's bytecode (PYTHONDONTWRITEBYTECODE unset
    for it alone; an installed wheel has its bytecode anyway). The median and each of
    ``repeats``, their CPU time, whether the bytecode was there, the load average."""
    import importlib.util
    import resource
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    from .. import __file__ as init

    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    with tempfile.TemporaryDirectory() as d:
        case = Path(d) / "one_step.toml"
        case.write_text(STARTUP_CASE)
        cmd = [sys.executable, "-m", "biofoil", "run", str(case), "-o", str(Path(d) / "o.nc"),
               "-q"]
        subprocess.run(cmd, check=True, capture_output=True, timeout=600, env=env)  # warm
        walls, cpus = [], []
        load = loadavg()
        for _ in range(repeats):
            r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            t = time.perf_counter()
            subprocess.run(cmd, check=True, capture_output=True, timeout=600)
            walls.append(time.perf_counter() - t)
            r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpus.append(r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime)
    return {"command": "python -m biofoil run one_step.toml -o out.nc -q (warm cache)",
            "wall_s": statistics.median(walls), "walls_s": walls,
            "cpu_s": statistics.median(cpus), "loadavg_before": load,
            "bytecode_cached": os.path.exists(importlib.util.cache_from_source(init))}
