"""The threading policy of the compiled kernels (issue [rl] 2; biofoil.flow.threads): its
decision function, the load sample and the modes. No timings: speed is measured in bench."""

import os

import numpy as np
import pytest

from biofoil.flow import singularities as sg
from biofoil.flow import threads as th


@pytest.mark.parametrize("text, mode", [
    (None, ("auto", None)), ("", ("auto", None)), (" AUTO ", ("auto", None)),
    ("serial", ("serial", None)), ("1", ("serial", None)), ("all", ("all", None)),
    ("2", ("all", 2)), ("16", ("all", 16))])
def test_modes(text, mode):
    assert th.parse_mode(text) == mode


@pytest.mark.parametrize("text", ["0", "-2", "two", "parallel"])
def test_bad_mode_is_one_line(text):
    with pytest.raises(th.ThreadsError, match="BIOFOIL_THREADS"):
        th.parse_mode(text)


def test_decision():
    big, mid, small = 10 * th.AUTO_MIN_WORK, th.PARALLEL_MIN_WORK, th.PARALLEL_MIN_WORK - 1
    # one thread or a small kernel: serial in every mode
    for mode in th.MODES:
        assert not th.use_parallel(big, mode, 1, 1.0)
        assert not th.use_parallel(small, mode, 2, 1.0)
    # serial: never; all: from the old threshold on, whatever the load
    assert not th.use_parallel(big, "serial", 2, 1.0)
    assert th.use_parallel(mid, "all", 2, None) and th.use_parallel(big, "all", 2, -1.0)
    # auto: only above the measured crossover, and only with a core to spare
    assert not th.use_parallel(mid, "auto", 2, 1.0)
    assert th.use_parallel(th.AUTO_MIN_WORK, "auto", 2, 1.0)
    assert th.use_parallel(big, "auto", 2, th.MIN_SPARE)
    assert not th.use_parallel(big, "auto", 2, th.MIN_SPARE - 0.01)
    assert not th.use_parallel(big, "auto", 2, None)  # load unknown: serial


def test_spare_cores():
    # 2 cores: this process alone on one -> one to spare; another program on the other -> none
    assert th.spare_cores(1.0, 1.0, 2) == pytest.approx(1.0)
    assert th.spare_cores(2.0, 1.0, 2) == pytest.approx(0.0)
    # this process's own threads are not another program's load
    assert th.spare_cores(2.0, 2.0, 2) == pytest.approx(1.0)
    assert th.spare_cores(0.5, 0.9, 4) == pytest.approx(3.0)  # sampling noise: never > cores


def test_monitor_samples_and_caches(monkeypatch):
    clock = iter([100.0, 100.1, 101.0])
    stat = iter([(50.0, 2), (50.5, 2)])
    monkeypatch.setattr(th.time, "monotonic", lambda: next(clock))
    monkeypatch.setattr(th, "_proc_stat", lambda: next(stat))

    class T:
        user, system = 10.0, 0.0

    monkeypatch.setattr(th.os, "times", lambda: T)
    m = th.LoadMonitor(period=0.5)
    assert m() is None           # one sample: unknown yet
    assert m() is None           # within the period: cached, /proc/stat not read again
    # 1 s later the machine spent 0.5 s busy and this process nothing: 0.5 core elsewhere
    assert m() == pytest.approx(2 - 0.5 - 1)


def test_monitor_without_proc_stat(monkeypatch):
    monkeypatch.setattr(th, "_proc_stat", lambda: None)
    assert th.LoadMonitor(period=0.0)() is None


def test_proc_stat_reads_where_it_exists():
    s = th._proc_stat()
    if s is not None:
        assert s[0] > 0 and s[1] >= 1


def test_modes_agree_bit_for_bit():
    """Serial, auto and all give the same blob velocities bit for bit, above every threshold
    (the default's choice never changes a result); the exact panels kernel stays serial under
    auto, and its parallel variant (all) differs in the last bit only. Skipped with fewer
    than 2 numba threads (every mode would run serially)."""
    import numba

    if numba.get_num_threads() < 2:
        pytest.skip("one numba thread: every mode runs serially")
    rng = np.random.default_rng(3)
    m = 1300
    pos, g = rng.normal(size=(m, 2)), rng.normal(size=m)
    nodes = np.column_stack([np.cos(np.linspace(0, 2 * np.pi, 41)),
                             0.1 * np.sin(np.linspace(0, 2 * np.pi, 41))])
    pts = 3 * rng.normal(size=(5000, 2))
    sigma, gamma = rng.normal(size=40), np.full(40, 0.3)
    got = []
    try:
        for mode in ("serial", "all", "auto"):
            th.set_mode(mode)
            got.append((sg.blob_velocity(pos, g, 0.01, pos),
                        sg.panels_velocity(nodes, sigma, gamma, pts)))
    finally:
        th.set_mode()
    for b, _ in got[1:]:  # the blobs: bit for bit in every mode
        assert np.array_equal(b, got[0][0])
    assert np.array_equal(got[2][1], got[0][1])  # the exact panels: serial under auto
    np.testing.assert_allclose(got[1][1], got[0][1], rtol=1e-14, atol=1e-15)  # all: 1 ulp
    assert np.allclose(got[0][0], sg.blob_velocity_np(pos, g, 0.01, pos), rtol=1e-9,
                       atol=1e-9)


PARENT = """import sys, time
from biofoil.studies import bench_load
if sys.argv[1] == "busy":
    with bench_load.busy_core() as p:
        print(p.pid, flush=True)
        time.sleep(120)
else:
    bench_load._child("import os, time; "
                      f"open({sys.argv[2]!r}, 'w').write(str(os.getpid())); time.sleep(120)")
"""


def _gone(pid: int) -> bool:
    """The process has exited (no /proc entry, or a zombie not yet reaped)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rpartition(")")[2].split()[0] == "Z"
    except FileNotFoundError:
        return True


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs /proc")
@pytest.mark.parametrize("what", ["busy", "child"])
def test_bench_children_end_with_a_killed_parent(tmp_path, what):
    """bench_load's busy core and its benchmark children watch their parent: the parent
    SIGKILLed (it cannot pass that on), they exit within a few seconds, not spin on."""
    import signal
    import subprocess
    import sys
    import time

    pidfile = tmp_path / "pid"
    parent = subprocess.Popen([sys.executable, "-c", PARENT, what, str(pidfile)],
                              stdout=subprocess.PIPE, text=True)
    pid = None
    try:
        if what == "busy":
            pid = int(parent.stdout.readline())
        else:
            deadline = time.monotonic() + 60
            while not pidfile.is_file() or not pidfile.read_text():
                assert time.monotonic() < deadline and parent.poll() is None
                time.sleep(0.05)
            pid = int(pidfile.read_text())
        assert not _gone(pid)
        parent.send_signal(signal.SIGKILL)
        parent.wait()
        deadline = time.monotonic() + 5.0  # the watch polls every 0.5 s at most
        while not _gone(pid) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert _gone(pid), f"{what} process {pid} outlived its killed parent"
    finally:
        if parent.poll() is None:
            parent.kill()
            parent.wait()
        if pid is not None and not _gone(pid):
            os.kill(pid, signal.SIGKILL)
