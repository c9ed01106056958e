"""The batch runner of the studies: serial, pool and Dask give the same results in order,
job files are atomic and resumable (finished skipped, failed retried, stale temporaries
removed), progress, scheduler checks before any file is written, Dask optional, workers set
up by the public initialiser and stopped on an error."""

import json
import multiprocessing as mp
import signal
import sys

import pytest

from biofoil.studies import batch


def square(x, status="ok"):
    return {"x": x, "y": x * x, "status": status}


def boom(x):
    if x == 2:
        raise RuntimeError("forced failure")
    return {"x": x, "status": "ok"}


def worker_setup(_):
    import numba

    return {"threads": numba.get_num_threads(),
            "sigint_ignored": signal.getsignal(signal.SIGINT) == signal.SIG_IGN,
            "status": "ok"}


def _jobs(d, xs, status="ok"):
    return [batch.Job((x, status), d / f"job{x}.json") for x in xs]


def test_serial_pool_and_dask_agree(tmp_path):
    xs = [3, 1, 4, 1.5, 9]
    serial = batch.run_batch(square, [batch.Job((x,)) for x in xs], workers=0)
    pool = batch.run_batch(square, [batch.Job((x,)) for x in xs], workers=2)
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                      dashboard_address=None) as cluster, Client(cluster) as c:
        dask = batch.run_batch(square, _jobs(tmp_path / "dask", xs), scheduler=c)
    assert serial == pool == dask == [square(x) for x in xs]
    for x in xs:  # the job files hold the records
        assert batch.read_record(tmp_path / "dask" / f"job{x}.json") == square(x)


def test_resume_skips_finished_retries_failed_removes_stale(tmp_path):
    seen = []
    res = batch.run_batch(square, _jobs(tmp_path, [1, 2]) + _jobs(tmp_path, [3], "failed"),
                          workers=0, progress=lambda k, n: seen.append((k, n)))
    assert [r["status"] for r in res] == ["ok", "ok", "failed"]
    assert seen == [(0, 3), (1, 3), (2, 3), (3, 3)]
    before = {f.name: f.stat().st_mtime_ns for f in tmp_path.glob("*.json")}
    stale = tmp_path / ".tmp-abc.json"
    stale.write_text("{")
    (tmp_path / "job2.json").write_text('{"record": {"x": 2')  # half-written
    seen.clear()
    res = batch.run_batch(square, _jobs(tmp_path, [1, 2, 3]), workers=0,
                          progress=lambda k, n: seen.append((k, n)))
    assert res[0] is None and res[1]["y"] == 4 and res[2]["status"] == "ok"
    assert seen == [(1, 3), (2, 3), (3, 3)]
    assert not stale.exists()
    assert (tmp_path / "job1.json").stat().st_mtime_ns == before["job1.json"]
    payload = json.loads((tmp_path / "job3.json").read_text())
    assert payload["sha256"] == batch.checksum(payload["record"])
    assert batch.run_batch(square, _jobs(tmp_path, [1, 2, 3]), workers=0) == [None] * 3


def test_record_files(tmp_path):
    f = tmp_path / "r.json"
    batch.write_record(f, {"format": 1, "a": [1.5]})
    assert batch.read_record(f, 1) == {"format": 1, "a": [1.5]}
    assert batch.read_record(f, 2) is None and batch.read_record(tmp_path / "none") is None
    d = json.loads(f.read_text())
    d["record"]["a"] = [2.5]  # silently altered: the checksum fails
    f.write_text(json.dumps(d))
    assert batch.read_record(f) is None
    assert not list(tmp_path.glob(".tmp-*"))


@pytest.mark.parametrize("address", ["localhost:8786", "tcp://host", "tcp://:8786",
                                     "http://h:8786", "tcp://h:0", "tcp://h:99999",
                                     "tcp://a b:1"])
def test_bad_scheduler_address_fails_before_any_file(tmp_path, address):
    with pytest.raises(ValueError, match="tcp://HOST:PORT") as exc:
        batch.run_batch(square, _jobs(tmp_path / "d", [1]), scheduler=address)
    assert "\n" not in str(exc.value)
    assert not (tmp_path / "d").exists()


def test_good_scheduler_addresses_pass():
    for a in ("tcp://10.0.0.1:8786", "tcp://node-3.cluster:8786", "tcp://[::1]:8786"):
        batch.check_scheduler(a)
    batch.check_scheduler(None)


def test_dask_missing_names_the_extra(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # import fails
    with pytest.raises(ImportError, match=r"pip install 'biofoil\[dask\]'") as exc:
        batch.run_batch(square, _jobs(tmp_path / "d", [1]), scheduler="tcp://h:8786")
    assert isinstance(exc.value, ValueError)  # the command line's one-line error type
    assert not (tmp_path / "d").exists()
    assert batch.run_batch(square, [batch.Job((2,))], workers=0)[0]["y"] == 4  # no Dask needed


def test_pool_workers_use_the_public_initialiser():
    res = batch.run_batch(worker_setup, [batch.Job((i,)) for i in range(2)], workers=2)
    assert all(r["threads"] == 1 and r["sigint_ignored"] for r in res)
    with batch.process_pool(2) as pool:
        res = batch.run_batch(worker_setup, [batch.Job((i,)) for i in range(3)], pool=pool)
        assert all(r["threads"] == 1 and r["sigint_ignored"] for r in res)
        # the pool is reused for another batch
        assert batch.run_batch(square, [batch.Job((5,))], pool=pool) == [square(5)]


def test_error_stops_the_batch_and_its_workers(tmp_path):
    with pytest.raises(RuntimeError, match="forced failure"):
        batch.run_batch(boom, [batch.Job((x,), tmp_path / f"{x}.json") for x in range(6)],
                        workers=2)
    # no worker outlives the batch (asked of the OS: see batch.pid_alive)
    assert not [c for c in mp.active_children() if batch.pid_alive(c.pid)]
    assert not (tmp_path / "2.json").exists()
    # a worker stopped mid-write may leave a temporary: the next run removes it
    batch.run_batch(square, [batch.Job((x,), tmp_path / f"{x}.json") for x in range(6)],
                    workers=0)
    assert not list(tmp_path.glob(".tmp-*")) and len(list(tmp_path.glob("*.json"))) == 6
    with pytest.raises(RuntimeError, match="forced failure"):
        batch.run_batch(boom, [batch.Job((x,)) for x in range(4)], workers=0)
