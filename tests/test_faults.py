"""Fault injection (issue [harden]): a full or failing disk, runaway work, progress without a
terminal, one run per output directory, stale temporaries, .dat paths, sweep cases checked up
front. In-process through the console entry point, with the disk's refusal injected by a
monkeypatched ``open``. The one-line refusals of bad counts and limits are in
tests/test_errors.py's battery (with the help-text checks), the .dat contour checks in
tests/test_harden.py."""

from __future__ import annotations

import builtins
import errno
import io
import os
import pickle
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import invoke

CASE = "[body]\nn_panels = 24\n[solver]\ndt = 0.05\nt_end = 0.15\n"



class _Refusing(io.RawIOBase):
    """A file the disk fills up under: the first ``room`` bytes go in, then ENOSPC (or
    ``code``)."""

    def __init__(self, fh, room: int, code: int):
        self.fh, self.room, self.code = fh, room, code

    def writable(self):
        return True

    def write(self, b):
        n = min(len(b), self.room)
        self.fh.write(bytes(b[:n]))
        self.room -= n
        if n < len(b):
            raise OSError(self.code, os.strerror(self.code))
        return n

    def close(self):
        self.fh.close()
        super().close()


@pytest.fixture
def full_disk(monkeypatch):
    """``full_disk(folder, names=None, code=ENOSPC)``: every file opened for writing below
    ``folder`` (or only those whose final name is in ``names``: a temporary ``.tmp-*`` counts
    by its suffix) takes 10 bytes, then the write fails with ``code``."""
    real = io.open

    def install(folder: Path, names=None, code=errno.ENOSPC):
        folder = Path(folder).resolve()

        def fake(file, mode="r", *args, **kw):
            p = Path(os.fsdecode(file)) if isinstance(file, str | bytes | os.PathLike) else None
            if p is not None and any(m in mode for m in "wax") and \
                    folder in p.resolve().parents and \
                    (names is None or any(p.name.endswith(Path(n).suffix) and
                                          (p.name == n or p.name.startswith(".tmp-"))
                                          for n in names)):
                fh = _Refusing(real(file, "wb"), 10, code)
                return fh if "b" in mode else io.TextIOWrapper(io.BufferedWriter(fh, 4))
            return real(file, mode, *args, **kw)

        monkeypatch.setattr(io, "open", fake)
        monkeypatch.setattr(builtins, "open", fake)

    return install


@pytest.fixture
def case(tmp_path) -> Path:
    """A 3-step prescribed case file."""
    (tmp_path / "c.toml").write_text(CASE)
    return tmp_path / "c.toml"


def _one_error_line(err: str) -> str:
    assert "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    return lines[0]


def _leftovers(d: Path) -> list[str]:
    return [p.name for p in d.rglob(".tmp-*")]


# 1. Full disk
@pytest.mark.parametrize("code", [errno.ENOSPC, errno.EIO])
def test_run_into_a_full_disk_is_one_line_and_leaves_nothing(tmp_path, case, full_disk, code):
    out = tmp_path / "out"
    out.mkdir()
    full_disk(out, code=code)
    rc, stdout, err = invoke("run", case, "-o", out / "o.nc")
    line = _one_error_line(err)
    assert rc == 2, (rc, err)
    assert str(out / "o.nc") in line and os.strerror(code) in line, line
    assert not (out / "o.nc").exists() and _leftovers(out) == []


def test_run_into_a_full_disk_keeps_the_previous_output(tmp_path, case, full_disk):
    nc = tmp_path / "o.nc"
    nc.write_bytes(b"previous output")
    full_disk(tmp_path, names=["o.nc"])
    rc, _, err = invoke("run", case, "-o", nc)
    assert rc == 2 and "No space left on device" in _one_error_line(err)
    assert nc.read_bytes() == b"previous output" and _leftovers(tmp_path) == []


def test_plot_into_a_full_disk_leaves_no_partial_figure(tmp_path, case, full_disk):
    nc = tmp_path / "o.nc"
    assert invoke("run", case, "-o", nc)[0] == 0
    full_disk(tmp_path, names=["o.png"])
    rc, _, err = invoke("plot", nc, "-o", tmp_path / "o.png")
    assert rc == 2 and str(tmp_path / "o.png") in _one_error_line(err)
    assert not (tmp_path / "o.png").exists() and _leftovers(tmp_path) == []


def test_figures_are_written_atomically(tmp_path, full_disk):
    """A figure the disk refuses leaves neither a figure nor a temporary."""
    from biofoil.apps.plotting import pyplot
    from biofoil.io import WriteError, save_figure

    fig = pyplot().figure()
    full_disk(tmp_path)
    with pytest.raises(WriteError, match="fig.png: cannot write: No space left on device"):
        save_figure(fig, tmp_path / "fig.png")
    assert list(tmp_path.iterdir()) == []


def test_a_write_error_crosses_process_boundaries():
    """A pool worker's refused write reaches the parent whole (path and cause)."""
    from biofoil.io import WriteError, is_write_error, write_error

    exc = write_error(OSError(errno.ENOSPC, "No space left on device"), "/d/cases/x.json")
    back = pickle.loads(pickle.dumps(exc))
    assert isinstance(back, WriteError) and is_write_error(back)
    assert str(back) == "/d/cases/x.json: cannot write: No space left on device"


SWEEP = ("sweep", "--random", "1", "--seed", "3", "--workers", "0", "--dt", "0.01")
EMAP = ("errormap", "--radii", "8", "--speeds", "2.2", "--length-c", "2", "--workers", "0")


@pytest.mark.parametrize("argv,fig,table", [(SWEEP, "fig9_domain.png", "cases"),
                                            (EMAP, "errormap.png", "errormap")])
def test_a_study_into_a_full_disk_keeps_finished_jobs(tmp_path, full_disk, monkeypatch, argv,
                                                      fig, table):
    """The figure the disk refuses: exit 3 in one line naming it; the job file and table kept,
    no 0-byte figure under its final name; the re-run reuses the job (none recomputed)."""
    out = tmp_path / "out"
    full_disk(out, names=[fig])
    rc, _, err = invoke(*argv, "-o", out)
    line = _one_error_line(err)
    assert rc == 3 and f"{fig}: cannot write" in line and "kept" in line, err
    assert not (out / fig).exists() and _leftovers(out) == []
    assert (out / f"{table}.csv").is_file() and len(list(out.glob("*/*.json"))) == 1
    monkeypatch.undo()  # space again
    rc, stdout, err = invoke(*argv, "-o", out)
    assert rc == 0 and ('"reused": 1' in stdout or "reusing 1 of 1" in stdout), stdout
    assert (out / fig).is_file()


def _enospc(*_):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_a_lock_the_disk_refuses_is_one_line_and_leaves_nothing(tmp_path, monkeypatch):
    """Too full for the directory's lock: exit 2 naming it (was 3, 'an output'), no folder."""
    monkeypatch.setattr(os, "ftruncate", _enospc)  # only the lock truncates a file
    for argv in (SWEEP, EMAP):
        rc, _, err = invoke(*argv, "-o", tmp_path / argv[0])
        line = _one_error_line(err)
        assert rc == 2 and ".biofoil.lock: cannot write: No space" in line, err
        assert "nothing was run" in line and not (tmp_path / argv[0]).exists()


def test_sweep_whose_case_file_is_refused_stops_in_one_line(tmp_path, full_disk):
    out = tmp_path / "sw"
    full_disk(out / "cases")
    rc, _, err = invoke(*SWEEP, "-o", out)
    line = _one_error_line(err)
    assert rc == 3 and "cases" in line and "No space left on device" in line, err
    assert list((out / "cases").glob("*.json")) == [] and _leftovers(out) == []


# 2. Runaway work: refused before any heavy allocation, or announced
NAV = ("[waypoints]\npoints = [[0.0, 0.0], [-2.5, 0.3]]\n[body]\nn_panels = 24\n"
       "[solver]\ndt = 0.01\n")


def _refused(tmp_path, *argv, needles=()):
    before = sorted(p.name for p in tmp_path.rglob("*"))
    rc, out, err = invoke(*argv)
    line = _one_error_line(err)
    assert rc == 2, (rc, err)
    for n in needles:
        assert n in line, (n, line)
    assert sorted(p.name for p in tmp_path.rglob("*")) == before, "something was written"
    return line


def test_max_steps_is_configurable(tmp_path, case):
    _refused(tmp_path, "run", case, "-o", tmp_path / "o.nc", "--max-steps", "2",
             needles=("3 steps is more than the limit of 2",))
    _refused(tmp_path, "run", case, "-o", tmp_path / "o.nc", "--max-steps", "0",
             needles=("--max-steps: must be >= 1",))
    assert invoke("run", case, "-o", tmp_path / "o.nc", "--max-steps", "3")[0] == 0
    case.write_text(CASE + "max_steps = 3\n")  # the case file's own limit is honoured too
    assert invoke("run", case, "-o", tmp_path / "o2.nc")[0] == 0


def test_huge_panel_counts_are_refused_before_any_allocation(tmp_path):
    case = tmp_path / "c.toml"
    case.write_text("[body]\nn_panels = 4000\n[solver]\ndt = 0.05\nt_end = 0.1\n")
    t0 = time.perf_counter()
    _refused(tmp_path, "run", case, "-o", tmp_path / "o.nc",
             needles=("body.n_panels", "4000 panels", "--max-panels 4000"))
    assert time.perf_counter() - t0 < 5
    _refused(tmp_path, "run", case, "-o", tmp_path / "o.nc", "--max-panels", "2000",
             needles=("limit of 2000",))
    nav = tmp_path / "nav.toml"
    nav.write_text(NAV.replace("n_panels = 24", "n_panels = 1200"))
    _refused(tmp_path, "navigate", nav, "-o", tmp_path / "nav",
             needles=("body.n_panels", "--max-panels"))


def test_a_huge_dat_file_is_refused_quickly(tmp_path):
    import numpy as np

    s = np.linspace(0, 2 * np.pi, 30001)
    dat = tmp_path / "big.dat"
    dat.write_text("big\n" + "\n".join(f"{0.5 + 0.5 * np.cos(a):.8f} {0.06 * np.sin(a):.8f}"
                                       for a in s) + "\n")
    case = tmp_path / "c.toml"
    case.write_text('[body]\nshape = "big.dat"\nn_panels = 24\n[solver]\ndt = 0.05\n'
                    't_end = 0.1\n')
    t0 = time.perf_counter()
    _refused(tmp_path, "run", case, "-o", tmp_path / "o.nc",
             needles=("big.dat", "30001 points, more than 5000"))
    assert time.perf_counter() - t0 < 5


def test_the_navigation_library_honours_max_steps(tmp_path):
    """max_time_s no longer bypasses solver.max_steps (a 1e7 s limit used to fly on)."""
    from biofoil.config import ConfigError
    from biofoil.control.navigation import navigate, prepare_case

    nav = tmp_path / "nav.toml"
    nav.write_text(NAV + "max_steps = 180\n[navigation]\nmax_time_s = 2.0\n")
    nc = prepare_case(nav)
    with pytest.raises(ConfigError, match="200 steps of 0.01 s, more than solver.max_steps"):
        navigate(nc.case, nc.path, nc.controller, 0.25, 1.0, 2.0)


def test_a_long_run_is_announced(tmp_path, case, monkeypatch):
    from biofoil.apps import cli_output

    monkeypatch.setattr(cli_output, "LONG_RUN_S", 0.0)
    rc, out, err = invoke("run", case, "-o", tmp_path / "o.nc", "--json")
    assert rc == 0 and err.startswith("warning: ") and "estimated" in err
    assert out.strip().startswith("{")  # --json stays pure


def test_the_estimate_matches_the_benchmarks():
    """docs/performance.md: the 5,000-step reference run takes 13.9 s direct, 2.3 s with the
    far wake amalgamated; a paper training case (700 deforming steps) 0.30 s."""
    from biofoil.defaults import estimate_seconds

    assert 13.9 / 2 < estimate_seconds(5000, 40, False, False) < 13.9 * 2
    assert 2.3 / 2 < estimate_seconds(5000, 40, True, True) < 2.3 * 2
    assert 0.3 / 2 < estimate_seconds(700, 40, True, True) < 0.3 * 2.5
    assert estimate_seconds(10**6, 40, False, False) > 86400 * 30


# 3. Progress without a terminal
def test_progress_lines_without_a_terminal(tmp_path, case, monkeypatch):
    """No terminal: lines every $BIOFOIL_PROGRESS_S s (here every step), --json stays pure."""
    import json

    monkeypatch.setenv("BIOFOIL_PROGRESS_S", "0")
    rc, out, err = invoke("run", case, "-o", tmp_path / "o.nc", "--json")
    assert rc == 0 and json.loads(out)["steps_recorded"] == 3
    lines = err.splitlines()
    assert lines and all(ln.startswith("progress: run c.toml: ") for ln in lines), err
    assert "3/3 (100 %)" in lines[-1] and "s elapsed" in lines[-1]
    assert any("left" in ln for ln in lines[:-1])
    rc, out, err = invoke("run", case, "-o", tmp_path / "o.nc", "-q")
    assert rc == 0 and err == ""


def test_progress_lines_are_spaced_in_time():
    import contextlib

    from biofoil.apps.cli_output import Out

    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        cb = Out().ticker("job", period=3600.0)
        for k in range(100):
            cb(k, 100)
    assert err.getvalue() == ""  # none within the first hour


def test_sweep_progress_without_a_terminal(tmp_path, monkeypatch):
    monkeypatch.setenv("BIOFOIL_PROGRESS_S", "0")
    rc, _, err = invoke(*SWEEP, "-o", tmp_path / "sw")
    assert rc == 0, err
    assert "progress: sweep simulations: 1/1 (100 %)" in err


# 4. One run per output directory; stale temporaries
HOLD = """import sys, time
from biofoil.io import directory_lock
with directory_lock(sys.argv[1], "test holder"):
    print("locked", flush=True)
    time.sleep(60)
"""


def test_a_second_sweep_into_a_busy_directory_is_refused(tmp_path):
    out = tmp_path / "sw"
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(out)], stdout=subprocess.PIPE,
                              text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        rc, _, err = invoke(*SWEEP, "-o", out)
        line = _one_error_line(err)
        assert rc == 2 and f"process {holder.pid} (test holder)" in line, err
        assert "in use by another run" in line
        assert [p.name for p in out.iterdir()] == [".biofoil.lock"]  # nothing else written
    finally:
        holder.send_signal(signal.SIGKILL)  # the kernel drops the lock of a killed holder
        holder.wait()
    rc, _, err = invoke(*SWEEP, "-o", out)
    assert rc == 0, err
    assert not (out / ".biofoil.lock").exists()  # released at the end


def test_the_lock_is_one_per_directory(tmp_path):
    from biofoil.config import ConfigError
    from biofoil.io import directory_lock

    with directory_lock(tmp_path / "a"):
        with pytest.raises(ConfigError, match=f"process {os.getpid()}"):
            with directory_lock(tmp_path / "a"):
                pass
        with directory_lock(tmp_path / "b"):  # another directory is free
            pass
    with directory_lock(tmp_path / "a"):  # free again
        pass


def test_only_provably_stale_temporaries_are_removed(tmp_path):
    """A dead writer's temporary is removed at the next run's start, a live one's kept."""
    from biofoil.io import atomic_path
    from biofoil.studies import batch

    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    with atomic_path(tmp_path / "x.json", ".json") as live:
        assert live.name.startswith(f".tmp-{os.getpid()}-")
        stale = tmp_path / f".tmp-{dead}-abcd.json"
        stale.write_text("{")
        legacy = tmp_path / ".tmp-abcd.json"
        legacy.write_text("{")
        assert sorted(batch.remove_stale(tmp_path)) == sorted([stale, legacy])
        assert live.exists() and not stale.exists() and not legacy.exists()


# 5. .dat files: found beside the case file, contours checked
def _naca_dat(path: Path, title: str = "naca 0012", n: int = 40) -> Path:
    from biofoil.body.geometry import naca4

    p = naca4("0012", n)
    path.write_text(title + "\n" + "\n".join(f"{x:.7f} {y:.7f}" for x, y in p) + "\n")
    return path


def test_a_relative_dat_is_read_beside_the_case_file(tmp_path, monkeypatch):
    """Not from the working folder: a .dat of that name there is ignored."""
    (tmp_path / "cases").mkdir()
    case = tmp_path / "cases" / "c.toml"
    case.write_text('[body]\nshape = "foil.dat"\nn_panels = 24\n[solver]\ndt = 0.05\n'
                    't_end = 0.1\n')
    _naca_dat(tmp_path / "foil.dat")  # in the working folder only
    monkeypatch.chdir(tmp_path)
    line = _refused(tmp_path, "run", case, "-o", tmp_path / "o.nc",
                    needles=("body.shape", "'foil.dat' not found", str(tmp_path / "cases")))
    assert "beside the case file" in line
    _naca_dat(tmp_path / "cases" / "foil.dat")
    assert invoke("run", case, "-o", tmp_path / "o.nc")[0] == 0


# 6. Every sweep case validated before the first runs
def test_every_sweep_case_is_validated_not_only_the_first(tmp_path):
    """A base whose tail rate limit the first random case keeps and a later one breaks:
    refused before anything runs, naming that case (it used to give failed rows, exit 3)."""
    from biofoil.defaults import PAPER
    from biofoil.studies.sweep import random_cases

    def rate(c):
        a = [0.0, c.prev_deg, c.cur_deg, c.next_deg]
        return max(abs(b - a0) for a0, b in zip(a, a[1:], strict=False)) / PAPER.dt2

    cases = random_cases(8, 5)  # the angles --random 8 --seed 5 draws
    first = rate(cases[0])
    assert max(map(rate, cases)) > first + 1
    base = tmp_path / "base.toml"
    base.write_text(f"[vehicle]\nmax_te_rate_deg_s = {first + 0.5}\n")
    line = _refused(tmp_path, "sweep", "-o", tmp_path / "sw", "--random", "8", "--seed", "5",
                    "--base", base, needles=("sweep case te", "max_te_rate_deg_s"))
    assert cases[0].canonical()[0].case_id not in line


def test_a_dead_unreaped_writer_counts_as_gone(tmp_path):
    """A killed run's unreaped (zombie) workers' temporaries are stale all the same."""
    from biofoil.studies import batch

    p = subprocess.Popen([sys.executable, "-c", "pass"])
    try:
        deadline = time.time() + 30
        while time.time() < deadline and "Z" not in Path(f"/proc/{p.pid}/stat").read_text():
            time.sleep(0.05)
        assert not batch.pid_alive(p.pid)
        stale = tmp_path / f".tmp-{p.pid}-abcd.json"
        stale.write_text("{")
        assert batch.remove_stale(tmp_path) == [stale]
    finally:
        p.wait()
