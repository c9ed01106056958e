"""Promises kept under faults (issue [harden]): strict JSON, failed error-map runs, no
worker outliving its parent."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from biofoil.studies.batch import checksum, pid_alive

ROOT = Path(__file__).resolve().parents[1]


def biofoil(*args, cwd=None, env=None):
    return subprocess.run([sys.executable, "-m", "biofoil", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd,
                          env={**os.environ, **(env or {})})


def strict_loads(text: str):
    """json.loads that refuses NaN / Infinity (which json.loads accepts by default)."""
    def bad(c):
        raise ValueError(f"non-strict JSON constant {c}")

    return json.loads(text, parse_constant=bad)


def test_strict_json_for_a_diverged_run(tmp_path):
    """Diverged at its first step, no step recorded: --json says null for the means."""
    case = tmp_path / "c.toml"
    case.write_text('[body]\nshape = "naca0012"\nn_panels = 24\n[motion]\nkind = "impulsive"\n'
                    'speed = 1.0\nalpha_deg = 5.0\n[solver]\ndt = 0.05\nt_end = 1.0\n'
                    'max_iter = 2\n')
    p = biofoil("run", case, "-o", tmp_path / "o.nc", "--json")
    assert p.returncode == 3
    s = strict_loads(p.stdout)
    assert s["status"] == "diverged" and s["steps_recorded"] == 0


def test_io_strict_json():
    from biofoil.io import json_text

    text = json_text({"a": float("nan"), "b": [1.0, np.float64("inf"), np.int64(3)],
                      "c": np.array([1.5, np.nan]), "d": np.bool_(True)})
    assert strict_loads(text) == {"a": None, "b": [1.0, None, 3], "c": [1.5, None], "d": True}


BOOM = """import os, signal
from biofoil.sim.clock import SimulationDiverged
class Boom:
    name = "boom"
    def reset(self):
        pass
    def act(self, obs):
        raise SimulationDiverged(1, 0.0, "forced failure", None)
class Kill(Boom):
    def act(self, obs):
        os.kill(os.getpid(), signal.SIGKILL)
"""


def test_errormap_with_failed_runs_exits_3_and_keeps_the_rest(tmp_path):
    (tmp_path / "boom_ctrl.py").write_text(BOOM)
    env = {"PYTHONPATH": f"{tmp_path}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    out = tmp_path / "em"
    p = biofoil("errormap", "-o", out, "--radii", "8", "--speeds", "2.2", "--length-c", "2",
                "--controllers", "paper-nn,boom_ctrl:Boom", "--no-paper-cases",
                "--workers", "0", env=env, cwd=tmp_path)
    assert p.returncode == 3, p.stderr
    err = p.stderr.strip().splitlines()
    assert err[-1].startswith("error: 1 of 2 error-map runs failed"), err
    rows = strict_loads((out / "errormap.json").read_text())
    assert {r["controller"]: r["status"] for r in rows} == {"paper-nn": "ok",
                                                            "boom_ctrl:Boom": "failed"}
    assert strict_loads((out / "comparison.json").read_text())


def test_errormap_whose_worker_is_killed_is_one_line(tmp_path):
    """A pool worker killed (SIGKILL, OOM): exit 3, one line, tables written (was exit 1)."""
    (tmp_path / "boom_ctrl.py").write_text(BOOM)
    env = {"PYTHONPATH": f"{tmp_path}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    before = set(_children(os.getpid()))  # earlier tests' helpers (a resource tracker)
    p = biofoil("errormap", "-o", tmp_path / "em", "--radii", "8,16", "--speeds", "2.2",
                "--length-c", "2", "--controllers", "boom_ctrl:Kill", "--workers", "2",
                env=env, cwd=tmp_path)
    err = p.stderr.strip().splitlines()
    assert p.returncode == 3 and len(err) == 1 and "a worker process died" in err[0], err
    assert (tmp_path / "em" / "errormap.csv").is_file() and set(_children(os.getpid())) <= before


WORKER_PROBE = """
import os, sys, time
from biofoil.studies import batch

def job(i):
    time.sleep(60)
    return {"i": i}

if __name__ == "__main__":
    ex = batch.process_pool(2)
    futs = [ex.submit(os.getpid) for _ in range(2)]
    print(" ".join(str(f.result()) for f in futs), flush=True)
    print("pids", *[p.pid for p in ex._processes.values()], flush=True)
    ex.submit(job, 1); ex.submit(job, 2)
    time.sleep(120)
"""


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (from /proc)."""
    out = []
    for st in Path("/proc").glob("[0-9]*/stat"):
        try:
            if int(st.read_text().rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(st.parent.name))
        except OSError:  # gone meanwhile
            continue
    return out


@pytest.mark.skipif(sys.platform != "linux", reason="parent-death watch is Linux-tested")
def test_pool_workers_exit_when_the_parent_is_killed(tmp_path):
    """SIGKILL of the parent: the workers watch for it themselves (batch.init_worker)."""
    script = tmp_path / "probe.py"
    script.write_text(WORKER_PROBE)
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    try:
        proc.stdout.readline()
        pids = [int(x) for x in proc.stdout.readline().split()[1:]]
        assert pids and all(pid_alive(p) for p in pids)  # the pool spawns on demand: 1 or 2
        pids = sorted(set(pids) | set(_children(proc.pid)))  # and the resource tracker
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
        deadline = time.time() + 15
        while time.time() < deadline and any(pid_alive(p) for p in pids):
            time.sleep(0.2)
        assert not [p for p in pids if pid_alive(p)], "pool workers outlived their parent"
    finally:
        if proc.poll() is None:
            proc.kill()


def test_nothing_overwrites_an_input(tmp_path):
    case = tmp_path / "same.toml"
    text = ('[body]\nshape = "naca0012"\nn_panels = 24\n[motion]\nkind = "surge"\n'
            'speed = 1.0\n[solver]\ndt = 0.05\nt_end = 0.1\n')
    case.write_text(text)
    table = ROOT / "src" / "biofoil" / "data" / "paper_sweep_cases.csv"
    local = tmp_path / "cases.csv"
    local.write_bytes(table.read_bytes())
    for args, path in [(("run", case, "-o", case), case),
                       (("train", local, "-o", local), local),
                       (("train-forward", tmp_path / "d", "-o", tmp_path / "fm.json", "--table",
                         tmp_path / "fm.json"), tmp_path / "fm.json"),
                       (("run", case, "-o", "/proc/out.nc"), None)]:
        before = {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}
        p = biofoil(*args, cwd=tmp_path)
        assert p.returncode == 2, (args, p.stderr)
        lines = p.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: "), lines
        assert ("is an input" if path else "/proc") in lines[0]
        assert {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()} == before


LONG = ('[body]\nshape = "naca0012"\nn_panels = 40\n[motion]\nkind = "impulsive"\n'
        'speed = 1.0\nalpha_deg = 5.0\n[solver]\ndt = 0.01\nt_end = 200.0\n')


def _start(args, tmp_path):
    return subprocess.Popen([sys.executable, "-m", "biofoil", *map(str, args)], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for(path: Path, timeout: float = 60.0) -> None:
    deadline = time.time() + timeout
    while time.time() < deadline and not path.exists():
        time.sleep(0.1)


@pytest.mark.parametrize("sig,code,name", [(signal.SIGINT, 130, "Ctrl-C"),
                                           (signal.SIGTERM, 143, "SIGTERM")])
def test_interrupted_run_keeps_what_it_computed(tmp_path, sig, code, name):
    import xarray as xr

    case = tmp_path / "long.toml"
    case.write_text(LONG)
    out = tmp_path / "o.nc"
    p = _start(["run", case, "-o", out, "-v"], tmp_path)
    time.sleep(6.0)              # well into the 20,000 steps (it compiles, then steps)
    t0 = time.time()
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    assert p.returncode == code and time.time() - t0 < 10, err
    last = err.strip().splitlines()[-1]
    assert last.startswith(f"interrupted: interrupted ({name}) after step ") and \
        "Traceback" not in err, last
    ds = xr.open_dataset(out, engine="h5netcdf")
    assert ds.attrs["status"] == "interrupted" and 0 < ds.sizes["time"] < 20000


def test_second_ctrl_c_exits_at_once(tmp_path):
    code = """
import os, signal, time
from biofoil.apps import cli_output
for sig, h in cli_output._signal_handlers().items():
    signal.signal(sig, h)
try:
    os.kill(os.getpid(), signal.SIGINT); time.sleep(5)
except KeyboardInterrupt:
    print("first: KeyboardInterrupt", flush=True)
try:
    os.kill(os.getpid(), signal.SIGINT); time.sleep(5)
except KeyboardInterrupt:
    print("second caught: wrong", flush=True)
print("still running: wrong", flush=True)
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=30)
    assert r.returncode == 130
    assert r.stdout.strip().splitlines() == ["first: KeyboardInterrupt"]


def test_interrupted_sweep_writes_its_table_and_resumes(tmp_path):
    """Ctrl-C during a pooled sweep: stops within seconds (queued cases cancelled, workers
    gone), writes the table of the finished cases, exits 130; the same command resumes and
    reuses them."""
    out = tmp_path / "sw"
    args = ["sweep", "--random", "8", "--seed", "4", "-o", out, "--workers", "2"]
    p = _start(args, tmp_path)
    deadline = time.time() + 120
    while time.time() < deadline and len(list((out / "cases").glob("*.json"))) < 1:
        time.sleep(0.1)
    done_before = len(list((out / "cases").glob("*.json")))
    assert done_before >= 1
    t0 = time.time()
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert time.time() - t0 < 15
    assert err.strip().splitlines()[-1].startswith("interrupted:"), err
    assert (out / "cases.csv").is_file()
    finished = len(list((out / "cases").glob("*.json")))
    st = json.loads(subprocess.run([sys.executable, "-m", "biofoil", "sweep", "--status", out],
                                   capture_output=True, text=True).stdout)
    assert st["done"] == finished and st["left"] > 0      # queued cases were not run
    assert st["table_rows"] >= 1                          # the partial table holds the done
    r = subprocess.run([sys.executable, "-m", "biofoil", *map(str, args), "-v"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert f"{finished} finished" in r.stderr or f"'done': {finished}" in r.stderr \
        or f'"done": {finished}' in r.stderr, r.stderr[-2000:]


def test_interrupted_navigate_keeps_the_partial_trajectory(tmp_path):
    import xarray as xr

    out = tmp_path / "nav"
    p = _start(["navigate", ROOT / "examples" / "case2_square.toml", "-o", out], tmp_path)
    time.sleep(6.0)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130 and err.strip().splitlines()[-1].startswith(
        "interrupted: interrupted (Ctrl-C)"), err
    ds = xr.open_dataset(out / "trajectory.nc", engine="h5netcdf")
    assert ds.attrs["status"] == "interrupted" and ds.sizes["time"] > 0


def test_errormap_reuses_a_result_only_if_everything_that_made_it_is_the_same(tmp_path):
    out = tmp_path / "em"
    base = ["errormap", "-o", out, "--radii", "8", "--speeds", "2.2", "--workers", "0"]

    def rms(extra):
        p = biofoil(*base, *extra, cwd=tmp_path)
        assert p.returncode == 0, p.stderr
        row = strict_loads((out / "errormap.json").read_text())[0]
        return row["rms_error_c"], p.stdout

    r2, first = rms(["--length-c", "2"])
    assert "reusing" not in first
    r2b, again = rms(["--length-c", "2"])
    assert r2b == r2 and "reusing 1 of 1 finished runs" in again
    r3, other = rms(["--length-c", "3"])       # another arc length: flown again
    assert "reusing" not in other and r3 != r2
    p = biofoil(*base[:4], "8,8.0000001", *base[5:], "--length-c", "2", cwd=tmp_path)
    assert p.returncode == 0 and len(strict_loads((out / "errormap.json").read_text())) == 2
    assert len(list((out / "runs").glob("*R8*.json"))) == 2


def test_sweep_reruns_a_case_made_by_anything_else(tmp_path):
    out = tmp_path / "sw"
    args = ["sweep", "--random", "1", "--seed", "2", "-o", out, "--workers", "0", "-q"]
    p = biofoil(*args, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert strict_loads(p.stdout)["reused"] == 0
    again = biofoil(*args, cwd=tmp_path)
    assert strict_loads(again.stdout)["reused"] == 1
    f = next((out / "cases").glob("*.json"))
    d = json.loads(f.read_text())
    d["record"]["key"]["biofoil_version"] = "0.0.1"     # made by another version
    d["sha256"] = checksum(d["record"])
    f.write_text(json.dumps(d))
    third = biofoil(*args, cwd=tmp_path)
    assert strict_loads(third.stdout)["reused"] == 0
    assert json.loads(f.read_text())["record"]["key"]["biofoil_version"] != "0.0.1"


@pytest.mark.parametrize("initial,needle", [
    ("x = 0.0\ny = 30.0", "initial: the vehicle starts 49.0 c from the path"),
    ("x = -6.0\ny = 0.0", "initial: the vehicle starts at the end of the path")])
def test_navigation_from_a_start_it_cannot_fly_is_refused(tmp_path, initial, needle):
    case = tmp_path / "nav.toml"
    case.write_text(f"[waypoints]\npoints = [[0.0, 0.0], [-5.0, 0.0]]\n[initial]\n{initial}\n")
    p = biofoil("navigate", case, "-o", tmp_path / "out", cwd=tmp_path)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1 and lines[0].startswith("error: ") and \
        needle in lines[0], lines
    assert not (tmp_path / "out").exists()


def test_navigate_and_demo_lock_their_output_directory(tmp_path):
    """A second run into a directory in use exits 2 naming the holder, writing nothing."""
    from biofoil.io import directory_lock

    for cmd in (["navigate", ROOT / "examples" / "case2_square.toml"], ["demo", "--quick"]):
        out = tmp_path / cmd[0]
        with directory_lock(out, "test holder"):
            p = biofoil(*cmd, "-o", out, cwd=tmp_path)
            assert p.returncode == 2 and f"process {os.getpid()} (test holder)" in p.stderr
            assert [f.name for f in out.iterdir()] == [".biofoil.lock"], p.stderr


def test_run_refuses_a_navigation_case_and_names_navigate(tmp_path):
    p = biofoil("run", ROOT / "examples" / "case2_square.toml", "-o", tmp_path / "o.nc")
    assert p.returncode == 2 and "biofoil navigate" in p.stderr and p.stderr.count("\n") == 1
    assert not (tmp_path / "o.nc").exists()


def test_a_swallowed_ctrl_c_still_stops_the_run():
    """Raised where Python swallows it (a __del__): the clock takes it (a run went to exit 0)."""
    from biofoil.apps.cli_output import _signal_handlers
    from biofoil.config import Case
    from biofoil.sim.simulation import SimulationInterrupted, run_case

    with pytest.raises(KeyboardInterrupt):  # outside a step: raised at once, then swallowed
        _signal_handlers()[signal.SIGINT](signal.SIGINT, None)
    with pytest.raises(SimulationInterrupted, match="after step 1 "):
        run_case(Case.model_validate({"body": {"n_panels": 24}, "solver": {"t_end": 0.2}}))


def test_a_record_cut_mid_step_is_trimmed_to_whole_steps():
    from biofoil.sim.record import Record

    rec = Record(1.0, 1.0, 1000.0, 0.25)
    for k in range(3):
        for name in ("time", "x", "y"):
            getattr(rec, name).append(float(k))
    rec.time.append(3.0)                      # an interrupt after the first append of step 4
    rec.trim()
    assert len(rec.time) == len(rec.x) == len(rec.y) == 3


def test_an_interrupt_no_command_keeps_is_one_line_and_143(tmp_path):
    p = _start(["validate"], tmp_path)
    time.sleep(4.0)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    last = err.strip().splitlines()[-1]
    assert p.returncode == 143 and "Traceback" not in err and "SIGTERM" in last, err
    assert last.startswith("interrupted: ") and "validate stopped before it" in last, last


def test_tables_never_hold_a_stale_run(tmp_path):
    from biofoil.studies import errormap as em

    out = tmp_path / "em"
    p = biofoil("errormap", "-o", out, "--radii", "8", "--speeds", "2.2", "--length-c", "2",
                "--workers", "0", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    now = [em.ArcRun(8, 2.2, length_c=2.0)]
    assert em.write_rows(now, out, em.current_test(now, out))[0]["status"] == "ok"
    other = [em.ArcRun(8, 2.2, length_c=3.0)]        # same file name, other arc
    row = em.write_rows(other, out, em.current_test(other, out))[0]
    assert row["status"] == "missing" and row["rms_error_c"] != row["rms_error_c"]  # NaN


def test_a_start_on_a_closed_path_near_its_first_waypoint_flies():
    from biofoil.control.navigation import Path2D, PathError, check_start

    square = Path2D([[0.0, 0.0], [-4.896, 0.0], [-4.896, 4.896], [0.0, 4.896], [0.0, 0.0]])
    for x in ([0.0, 0.0], [0.1, 0.0], [0.0, 0.3], [0.05, 0.05]):
        check_start(square, np.array(x), 0.612)
    with pytest.raises(PathError, match="at the end"):
        check_start(Path2D([[0.0, 0.0], [-5.0, 0.0]]), np.array([-5.0, 0.0]), 0.612)


# .dat contours (issue [harden] 4): touching, collinear and numeric-title files
def _dat(path: Path, pts) -> Path:
    path.write_text("shape\n" + "\n".join(f"{x:g} {y:g}" for x, y in pts) + "\n")
    return path


def _naca_dat(path: Path, title: str) -> Path:
    from biofoil.body.geometry import naca4

    pts = naca4("0012", 40)
    path.write_text(title + "\n" + "\n".join(f"{x:.7f} {y:.7f}" for x, y in pts) + "\n")
    return path


TOUCHING = [(0, 0), (1, 0), (2, 0), (3, 0), (4, 0), (4, 4), (3.25, 2), (2.5, 0), (1.25, 2),
            (0, 4), (0, 2)]                       # (2.5, 0) sits on the edge (2, 0)-(3, 0)
PINCHED = [(0, 0), (1, 0.5), (2, 1), (3, 0.5), (4, 0), (4, 2), (3, 1.5), (2, 1), (1, 1.5),
           (0, 2)]                                # (2, 1) twice: two lobes touching
SPIKE = [(0, 0), (1, 0), (2, 0), (2, 1), (3, 1), (2.5, 1), (2, 1.5), (2, 2), (1, 2), (0, 2),
         (0, 1)]                                  # out to (3, 1) and back along the same line


@pytest.mark.parametrize("pts,needle", [(TOUCHING, "touch or overlap"),
                                        (PINCHED, "touch or overlap"),
                                        (SPIKE, "fold back")],
                         ids=["vertex-on-edge", "duplicate-point", "collinear-spike"])
def test_touching_and_collinear_contours_are_refused(tmp_path, pts, needle):
    from biofoil.body.geometry import GeometryError, dat_contour

    with pytest.raises(GeometryError, match=f"self-intersecting contour.*{needle}"):
        dat_contour(_dat(tmp_path / "bad.dat", pts))


def test_a_flat_side_is_still_a_contour(tmp_path):
    """Collinear points going on in one direction (a flat bottom) are fine."""
    from biofoil.body.geometry import dat_contour

    flat = [(1, 0), (0.75, 0.05), (0.5, 0.08), (0.25, 0.07), (0, 0), (0.25, -0.02),
            (0.5, -0.02), (0.75, -0.02), (1, 0)]
    assert len(dat_contour(_dat(tmp_path / "flat.dat", flat))) == 9


def test_a_numeric_title_line_is_not_a_point(tmp_path):
    from biofoil.body.geometry import dat_contour

    ref = dat_contour(_naca_dat(tmp_path / "a.dat", "NACA 0012"))
    assert np.array_equal(dat_contour(_naca_dat(tmp_path / "b.dat", "63 215")), ref)
    untitled = tmp_path / "c.dat"  # no title at all: the first line is a point
    untitled.write_text((tmp_path / "a.dat").read_text().split("\n", 1)[1])
    assert np.array_equal(dat_contour(untitled), ref)


DEATH_PARENT = """import subprocess, sys, time
code = ("import sys, time\\nfrom biofoil.studies.batch import watch_parent\\n"
        "watch_parent(int(sys.argv[1]), period_s=600.0)\\nprint('ready', flush=True)\\n"
        "time.sleep(600)\\n")
import os
child = subprocess.Popen([sys.executable, "-c", code, str(os.getpid())], stdout=subprocess.PIPE,
                         text=True)
child.stdout.readline()
print(child.pid, flush=True)
time.sleep(600)
"""


@pytest.mark.skipif(sys.platform != "linux", reason="the parent-death signal is Linux's")
def test_a_watching_worker_exits_at_once_when_its_parent_is_killed():
    """batch.watch_parent arms the kernel's parent-death signal: with the polling watch set
    to 10 minutes, the worker still exits within seconds of its parent's SIGKILL (in a
    blocking sleep, which the signal interrupts)."""
    proc = subprocess.Popen([sys.executable, "-c", DEATH_PARENT], stdout=subprocess.PIPE,
                            text=True)
    child = None
    try:
        child = int(proc.stdout.readline())
        assert pid_alive(child)
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
        deadline = time.time() + 5
        while time.time() < deadline and pid_alive(child):
            time.sleep(0.05)
        assert not pid_alive(child), "the worker outlived its parent past the death signal"
    finally:
        if proc.poll() is None:
            proc.kill()
        if child is not None and pid_alive(child):
            os.kill(child, signal.SIGKILL)
