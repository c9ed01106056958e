"""The training sweep: executors agree bitwise, resume after a kill, failures recorded,
corrupted files recomputed, mirror derivation matches a direct simulation."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from biofoil.studies import sweep as sw

TINY = sw.SweepSpec(t_cmd0=0.1, dt2=0.05, dt1=0.2, dt=0.01, n_panels=16,
                    base={"vehicle": {"max_te_rate_deg_s": 5000.0}})
CASES = [sw.CaseSpec(3.0, 5.0, -2.0), sw.CaseSpec(-3.0, -5.0, 2.0), sw.CaseSpec(0.0, 4.0, 4.0),
         sw.CaseSpec(2.0, 0.0, -4.0, speed=0.8)]


def _table(d: Path) -> str:
    return (d / "cases.csv").read_text()


def test_counts_and_symmetry_plan():
    cases = sw.paper_cases()
    assert len(cases) == 343
    p = sw.plan(cases)
    assert len(p.canonical) == 172  # (343 + 1) / 2: (0, 0, 0) is its own mirror
    assert sum(m for _, m in p.source.values()) == 171


def test_mirrored_case_matches_direct_simulation():
    a = sw.simulate(TINY, CASES[0])
    direct = sw.simulate(TINY, CASES[1])
    derived = sw.mirror_record(a, CASES[1])
    for k in ("dx_bar", "dy_bar", "dtheta_deg", "k", "speed"):
        assert derived["features"][k] == pytest.approx(direct["features"][k], rel=1e-9,
                                                       abs=1e-12)
    assert a["features"]["dy_bar"] != 0.0


def test_features_definitions():
    rec = sw.simulate(TINY, CASES[2])
    f, st = rec["features"], rec["states"]
    V = np.hypot(st["cur"]["u"], st["cur"]["v"])
    assert f["speed"] == pytest.approx(V)
    assert f["k"] == pytest.approx(np.radians(4.0) * TINY.chord / (V * TINY.dt2))
    assert f["dtheta_deg"] == pytest.approx(np.degrees(st["cur"]["theta"] - st["prev"]["theta"]))
    # moving nose-first: about -1 in the body axes (paper Fig. 9)
    assert -1.1 < f["dx_bar"] < -0.9


def test_serial_pool_and_dask_are_bitwise_identical(tmp_path):
    sw.run_sweep(CASES, TINY, tmp_path / "serial", workers=0)
    sw.run_sweep(CASES, TINY, tmp_path / "pool", workers=2)
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1",
                      dashboard_address=None, processes=True) as cluster, Client(cluster) as c:
        sw.run_sweep(CASES, TINY, tmp_path / "dask", scheduler=c)
    t = _table(tmp_path / "serial")
    assert t == _table(tmp_path / "pool") == _table(tmp_path / "dask")
    assert t.count("\n") == len(CASES) + 1


def test_failure_recorded_and_others_finish(tmp_path, monkeypatch):
    real = sw.simulate

    def flaky(spec, case):
        if case.case_id == CASES[2].case_id:
            raise RuntimeError("forced failure")
        return real(spec, case)

    monkeypatch.setattr(sw, "simulate", flaky)
    res = sw.run_sweep(CASES, TINY, tmp_path, workers=0)
    assert res["failed"] == 1 and res["done"] == 2  # CASES[0] and [1] are one simulation
    rows = _table(tmp_path)
    assert "forced failure" in rows
    monkeypatch.setattr(sw, "simulate", real)
    res = sw.run_sweep(CASES, TINY, tmp_path, workers=0)  # failed ones are retried
    assert res["failed"] == 0 and res["done"] == 3


def test_corrupted_case_file_is_recomputed(tmp_path):
    sw.run_sweep(CASES, TINY, tmp_path, workers=0)
    good = _table(tmp_path)
    f = sw.case_path(tmp_path, CASES[2].case_id)
    f.write_text(f.read_text()[:40])  # half-written
    assert sw.read_case_file(f) is None
    g = sw.case_path(tmp_path, CASES[3].case_id)
    payload = json.loads(g.read_text())
    payload["record"]["features"]["dy_bar"] += 1.0  # silently altered: checksum fails
    g.write_text(json.dumps(payload))
    assert sw.status(tmp_path, CASES)["left"] == 2
    sw.run_sweep(CASES, TINY, tmp_path, workers=0)
    assert _table(tmp_path) == good


def test_kill_and_resume(tmp_path):
    out = tmp_path / "sweep"
    cmd = [sys.executable, "-m", "biofoil", "sweep", "--random", "12", "--seed", "3",
           "-o", str(out), "--dt", "0.01", "--n-panels", "16", "--t-cmd0", "0.1", "--dt2",
           "0.05", "--dt1", "0.3", "--max-deg", "5", "--workers", "2", "--quiet"]
    base = tmp_path / "base.toml"
    base.write_text("[vehicle]\nmax_te_rate_deg_s = 5000.0\n")
    cmd += ["--base", str(base)]
    p = subprocess.Popen(cmd, start_new_session=True)
    deadline = time.time() + 120
    cases_dir = out / "cases"
    while time.time() < deadline:
        if cases_dir.exists() and len(list(cases_dir.glob("*.json"))) >= 3:
            break
        time.sleep(0.05)
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    # a temporary of the atomic write may be caught by the kill: not a finished case
    done_before = {f.name: f.stat().st_mtime_ns for f in cases_dir.glob("*.json")
                   if not f.name.startswith(".tmp-")}
    assert 0 < len(done_before) < 12
    st = json.loads(subprocess.run([sys.executable, "-m", "biofoil", "sweep", "--status",
                                    str(out)], capture_output=True, text=True).stdout)
    assert st["done"] + st["failed"] == len(done_before) and st["left"] > 0
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    after = {f.name: f.stat().st_mtime_ns for f in cases_dir.glob("*.json")}
    assert len(after) == 12
    for name, mtime in done_before.items():  # finished before the kill: not recomputed
        assert after[name] == mtime
    assert not list(cases_dir.glob(".tmp-*"))
    rows = (out / "cases.csv").read_text().strip().splitlines()
    assert len(rows) == 13 and len({r.split(",")[0] for r in rows[1:]}) == 12


def test_cli_bad_input(tmp_path):
    def run(*a):
        return subprocess.run([sys.executable, "-m", "biofoil", "sweep", *a],
                              capture_output=True, text=True)

    for args, needle in [(["-o", str(tmp_path)], "exactly one of"),
                         (["--paper", "--random", "3", "-o", str(tmp_path)], "exactly one of"),
                         (["--random", "0", "-o", str(tmp_path)], "--random"),
                         (["--paper", "-o", str(tmp_path), "--dt", "-1"], "--dt"),
                         (["--paper", "-o", str(tmp_path), "--n-panels", "7"], "--n-panels"),
                         (["--status", str(tmp_path)], "not a sweep directory")]:
        p = run(*args)
        assert p.returncode == 2 and needle in p.stderr and "Traceback" not in p.stderr, args


def test_mirror_ids_unique_with_zero_angles():
    c = sw.CaseSpec(0.0, -10.0, 20.0)
    m, mirrored = c.canonical()
    assert mirrored and m.case_id == sw.CaseSpec(0.0, 10.0, -20.0).case_id
    assert "-0" not in m.case_id


def test_bad_scheduler_fails_before_any_file(tmp_path):
    with pytest.raises(ValueError, match="tcp://HOST:PORT"):
        sw.run_sweep(CASES, TINY, tmp_path / "s", scheduler="localhost:8786")
    assert not (tmp_path / "s").exists()
    p = subprocess.run([sys.executable, "-m", "biofoil", "sweep", "--random", "2", "-o",
                        str(tmp_path / "c"), "--scheduler", "8786", "--quiet"],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "tcp://HOST:PORT" in p.stderr, p.stderr
    assert "Traceback" not in p.stderr and not (tmp_path / "c").exists()


def test_dask_is_optional(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # as if not installed
    with pytest.raises(ImportError, match=r"pip install 'biofoil\[dask\]'"):
        sw.run_sweep(CASES, TINY, tmp_path / "s", scheduler="tcp://127.0.0.1:8786")
    assert not (tmp_path / "s").exists()
    code = ("import sys; sys.modules['dask.distributed'] = sys.modules['distributed'] = None; "
            "from biofoil.apps.cli import main; main(sys.argv[1:])")
    p = subprocess.run([sys.executable, "-c", code, "sweep", "--random", "2", "-o",
                        str(tmp_path / "c"), "--scheduler", "tcp://127.0.0.1:8786", "--quiet"],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "pip install 'biofoil[dask]'" in p.stderr, p.stderr
    assert "Traceback" not in p.stderr and not (tmp_path / "c").exists()


def test_progress_and_resume_through_the_batch_runner(tmp_path):
    seen = []
    sw.run_sweep(CASES[:3], TINY, tmp_path, workers=0, progress=lambda k, n: seen.append((k, n)))
    assert seen == [(0, 2), (1, 2), (2, 2)]  # CASES[0] and [1] are one simulation
    first = _table(tmp_path)
    seen.clear()
    sw.run_sweep(CASES[:3], TINY, tmp_path, workers=2, progress=lambda k, n: seen.append((k, n)))
    assert seen == [(2, 2)] and _table(tmp_path) == first  # nothing left to simulate
    assert sw.read_case_file(sw.case_path(tmp_path, CASES[0].case_id))["status"] == "ok"
