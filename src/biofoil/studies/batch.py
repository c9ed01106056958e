"""One batch runner for the studies (sweeps, error maps, tuning): a list of jobs, each a call
of one top-level function, run serially in this process, on a local process pool or on a Dask
cluster, with a progress callback.

A job with a ``path`` is resumable: its result (a JSON record) is written there atomically
(a temporary in the same folder, fsync, one rename) with a checksum, so a killed run leaves
either a finished file or a stale ``.tmp-<pid>-*`` temporary, never a half-written result.
On a rerun the stale temporaries (their writer's process gone) are removed, finished jobs
are skipped and failed, missing, half-written or corrupted ones are run again. A job without
a path just returns its result.

Workers (:func:`init_worker`) run single-threaded kernels and BLAS; local pool workers leave
Ctrl-C to the parent, and on an error or an interrupt the parent stops them (none outlives
it). Dask is optional (``pip install 'biofoil[dask]'``) and imported only when a scheduler is
given.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import re
import signal
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from ..io import pid_alive, remove_stale  # noqa: F401 (also this module's names)

DASK_HINT = "pip install 'biofoil[dask]'"
_ADDRESS = re.compile(r"(tcp|tls)://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9._-]+):(\d{1,5})")


class DaskMissing(ImportError, ValueError):
    """A scheduler was given but dask.distributed is not installed (a ValueError too, so the
    command line reports it in one line like its other input errors)."""


@dataclass(frozen=True)
class Job:
    """One call ``fn(*args)``; with a ``path`` its record is kept there (resumable)."""

    args: tuple = ()
    path: Path | None = None


# --------------------------------------------------------------------------------------------
# Job files: one JSON record per finished job, written atomically, checksummed
# --------------------------------------------------------------------------------------------
def checksum(rec: dict) -> str:
    return hashlib.sha256(json.dumps(rec, sort_keys=True).encode()).hexdigest()


def write_record(path: str | Path, rec: dict) -> None:
    """``{"record": rec, "sha256": ...}`` to ``path`` atomically (fsync before the rename)."""
    from ..io import write_text_atomic

    payload = {"record": rec, "sha256": checksum(rec)}
    write_text_atomic(path, json.dumps(payload), suffix=".json", fsync=True)


def read_record(path: str | Path, fmt: int | None = None) -> dict | None:
    """The record of a job file, or None if missing, half-written, corrupted or (``fmt``
    given) of another ``format``."""
    try:
        payload = json.loads(Path(path).read_text())
        rec = payload["record"]
        if payload["sha256"] != checksum(rec) or (fmt is not None and rec.get("format") != fmt):
            return None
        return rec
    except (OSError, ValueError, KeyError, TypeError):
        return None


def finished_ok(path: Path) -> bool:
    """The default test of a finished job: a valid file whose record has status "ok"."""
    rec = read_record(path)
    return rec is not None and rec.get("status") == "ok"


# The code that decides a study's results: a changed law or solver with the version unchanged
# must not reuse the records made by the old one.
CODE_PACKAGES = ("control", "sim", "flow", "body", "config", "defaults.py")


@functools.cache
def code_fingerprint() -> str:
    """SHA-256 of the installed source files (``*.py``, sorted by path, each path and its
    bytes) of the packages that decide a result (:data:`CODE_PACKAGES`); computed once per
    process. A study keys its records on it, so a changed law flies its runs again."""
    root = Path(__file__).resolve().parent.parent
    files = []
    for name in CODE_PACKAGES:
        p = root / name
        files += sorted(p.rglob("*.py")) if p.is_dir() else [p]
    h = hashlib.sha256()
    for f in sorted(files, key=lambda f: f.relative_to(root).as_posix()):
        h.update(f.relative_to(root).as_posix().encode() + b"\0")
        h.update(f.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


# --------------------------------------------------------------------------------------------
# Workers
# --------------------------------------------------------------------------------------------
_READY = False  # this process is a pool worker set up by init_worker


def init_worker(ignore_sigint: bool = True, parent: int | None = None) -> None:
    """Set up a worker: single-threaded compiled kernels (two pools of threads on two cores
    run slower than one) and single-threaded BLAS (its idle threads spin against the other
    workers); ``ignore_sigint`` leaves Ctrl-C to the parent (local pool workers), whose
    process id ``parent`` the worker watches (:func:`watch_parent`)."""
    global _READY
    if ignore_sigint:
        signal.signal(signal.SIGINT, signal.SIG_IGN)   # first: the imports below take a while
        watch_parent(parent)
    import numba

    numba.set_num_threads(1)
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:  # pragma: no cover (a dependency of scikit-learn)
        pass
    if ignore_sigint:
        _READY = True


PARENT_DEATH_SIGNAL = signal.SIGUSR2
"""The signal Linux sends a worker the moment its parent dies (:func:`watch_parent`)."""


def _on_parent_death(parent: int) -> None:
    """Linux: have the kernel send :data:`PARENT_DEATH_SIGNAL` when the parent dies
    (prctl PR_SET_PDEATHSIG), handled by exiting once the parent id has changed (the
    kernel also sends it when only the thread that started this process ends: the parent
    is then alive and the signal is ignored). From the main thread only (signal handlers
    live there); elsewhere, or without prctl, the polling watch alone serves."""
    import ctypes
    import sys
    import threading

    if (not sys.platform.startswith("linux")
            or threading.current_thread() is not threading.main_thread()):
        return

    def handler(signum, frame):
        if os.getppid() != parent:
            os._exit(1)

    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):  # pragma: no cover (no libc prctl)
        return
    signal.signal(PARENT_DEATH_SIGNAL, handler)
    prctl(1, int(PARENT_DEATH_SIGNAL), 0, 0, 0)  # PR_SET_PDEATHSIG = 1


def watch_parent(parent: int | None = None, period_s: float = 0.5) -> None:
    """Exit this (worker) process when its parent (process id ``parent``, given by the
    parent itself: a worker that starts after its parent died must not mistake its new
    parent for it; default: the current one) dies, even by SIGKILL, which the parent cannot
    pass on. On Linux the kernel signals the death at once (:func:`_on_parent_death`; the
    worker exits at its next Python instruction, after any compiled call in progress);
    everywhere a daemon thread also sees the parent id change (the orphan is re-parented)
    and ends the process within ``period_s``. No worker outlives its parent."""
    import threading
    import time

    parent = os.getppid() if parent is None else parent
    _on_parent_death(parent)
    if os.getppid() != parent:  # after arming the signal: a death in between is seen here
        os._exit(1)

    def watch():
        while True:
            time.sleep(period_s)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="biofoil-parent-watch", daemon=True).start()


def _call(fn: Callable, args: tuple, path: str | None, where: str = ""):
    """Run one job (in this process, ``where`` "", a pool worker, "pool", or a Dask worker,
    "dask") and keep its record."""
    if where == "dask":
        init_worker(ignore_sigint=False)  # Dask runs tasks in worker threads
    elif where == "pool" and not _READY:  # a pool made elsewhere, without the initializer
        init_worker()
    rec = fn(*args)
    if path is not None:
        write_record(path, rec)
    return rec


def check_scheduler(scheduler) -> None:
    """A one-line ValueError unless ``scheduler`` is None, a Dask client or an address of the
    form tcp://HOST:PORT; a :class:`DaskMissing` if one is given and Dask is not installed.
    Called before any file is written."""
    if scheduler is None:
        return
    if isinstance(scheduler, str):
        m = _ADDRESS.fullmatch(scheduler.strip())
        if m is None or not 0 < int(m.group(3)) < 65536:
            raise ValueError(f"--scheduler: expected an address tcp://HOST:PORT, got "
                             f"{scheduler!r}")
    _distributed()


def _distributed():
    try:
        import dask.distributed as dd
    except ImportError as exc:
        raise DaskMissing(f"running on a Dask scheduler needs Dask: {DASK_HINT}",
                          name="distributed") from exc
    return dd


CONNECT_TIMEOUT_S = 5.0
"""How long :func:`connect` waits for a Dask scheduler to answer [s]."""


def connect(scheduler, timeout_s: float | None = None):
    """The Dask client of ``scheduler``: an address is connected to now, within ``timeout_s``
    (default :data:`CONNECT_TIMEOUT_S`), and the caller closes the client; a Client is
    returned as it is, None as None. An address that does not answer as a Dask scheduler
    (unreachable, refused, silent, another service) is a one-line
    :class:`SchedulerUnreachable` after at most about ``timeout_s``: the attempt runs in a
    daemon thread given up at the deadline (distributed's own timeout does not cover a peer
    that accepts the connection and then stays silent), so a command can refuse it before
    writing anything."""
    check_scheduler(scheduler)
    if not isinstance(scheduler, str):
        return scheduler
    import logging
    import threading

    dd = _distributed()
    t = CONNECT_TIMEOUT_S if timeout_s is None else timeout_s
    box: dict = {}

    def attempt():
        try:
            box["client"] = dd.Client(scheduler.strip(), timeout=t)
        except BaseException as exc:  # timeout, refused, a service that is not Dask's
            box["error"] = exc

    log = logging.getLogger("distributed")
    level = log.level
    log.setLevel(logging.CRITICAL)  # its own error lines would repeat the one below
    try:
        th = threading.Thread(target=attempt, name="biofoil-dask-connect", daemon=True)
        th.start()
        th.join(t + 1.0)
    finally:
        log.setLevel(level)
    if "client" in box:
        return box["client"]
    exc = box.get("error")
    why = " ".join(str(exc).split())[:160] or exc.__class__.__name__ if exc else "no answer"
    raise SchedulerUnreachable(f"--scheduler: no Dask scheduler answered at {scheduler} "
                               f"within {t:g} s ({why})")


class SchedulerUnreachable(ValueError):
    """No Dask scheduler answered at the address (:func:`connect`)."""


def process_pool(workers: int):
    """A local pool of ``workers`` spawned processes set up by :func:`init_worker`, to run
    several batches on (``run_batch(..., pool=...)``); use it as a context manager."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    ex = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"),
                             initializer=init_worker, initargs=(True, os.getpid()))
    # the children that were there before: stop_pool leaves them alone
    ex.biofoil_preexisting = {c.pid for c in mp.active_children()}
    return ex


def stop_pool(ex) -> None:
    """Cancel a pool's queued jobs and terminate its workers now (on an error or an
    interrupt: the workers ignore Ctrl-C and would otherwise finish every queued job).
    Every child process started since the pool was made is stopped: the executor may still
    be spawning a worker when the batch fails, and its own table can miss it."""
    import multiprocessing as mp

    ex.shutdown(wait=False, cancel_futures=True)
    old = getattr(ex, "biofoil_preexisting", set())
    procs = [c for c in mp.active_children() if c.pid not in old]
    for p in procs:
        p.terminate()
    for p in procs:
        p.join(5)
        if p.is_alive() and pid_alive(p.pid):
            p.kill()
            p.join(5)


# --------------------------------------------------------------------------------------------
# The runner
# --------------------------------------------------------------------------------------------
def run_batch(fn: Callable, jobs: Sequence[Job], workers: int | None = None, scheduler=None,
              progress: Callable[[int, int], None] | None = None, finished=finished_ok,
              pool=None) -> list:
    """Run ``fn(*job.args)`` for every job not yet finished; returns the results in the order
    of ``jobs`` (None for a job skipped as finished).

    ``fn`` is a top-level function (it is pickled to the workers) returning the job's record;
    a job with a ``path`` has its record written there atomically, and is skipped when
    ``finished(path)`` is true (default: a valid record with status "ok"); the stale
    temporaries in the jobs' folders are removed first. Where: ``scheduler`` (an address
    tcp://HOST:PORT or a dask Client) runs on Dask; else ``pool`` (see :func:`process_pool`);
    else ``workers`` = 0 (or a single job) serially in this process, otherwise a local pool of
    ``workers`` processes (default: all cores). ``progress(done, total)`` is called once
    before and after every finished job. An exception of ``fn`` stops the batch and is
    raised here (the finished jobs are kept)."""
    check_scheduler(scheduler)
    for folder in dict.fromkeys(Path(j.path).parent for j in jobs if j.path is not None):
        remove_stale(folder)
    todo = [i for i, j in enumerate(jobs) if j.path is None or not finished(Path(j.path))]
    n = len(jobs)
    n0 = n - len(todo)
    results: list = [None] * n
    if progress:
        progress(n0, n)
    if not todo:
        return results
    calls = [(fn, jobs[i].args, None if jobs[i].path is None else str(jobs[i].path))
             for i in todo]
    if scheduler is not None:
        outs = _run_dask(calls, scheduler, progress, n0, n)
    elif pool is not None:
        outs = _run_pool(pool, calls, progress, n0, n)
    elif workers == 0 or len(todo) == 1:
        outs = []
        for k, c in enumerate(calls, start=1):
            outs.append(_call(*c))
            if progress:
                progress(n0 + k, n)
    else:
        with process_pool(workers or os.cpu_count() or 1) as ex:
            outs = _run_pool(ex, calls, progress, n0, n)
    for i, out in zip(todo, outs, strict=True):
        results[i] = out
    return results


def _run_pool(ex, calls, progress, n0, n) -> list:
    from concurrent.futures import as_completed

    try:
        futs = [ex.submit(_call, *c, "pool") for c in calls]
        for k, f in enumerate(as_completed(futs), start=1):
            f.result()
            if progress:
                progress(n0 + k, n)
        return [f.result() for f in futs]
    except BaseException:
        stop_pool(ex)
        raise


def _run_dask(calls, scheduler, progress, n0, n) -> list:
    dd = _distributed()
    client = connect(scheduler)
    futs = []
    try:
        futs = [client.submit(_call, *c, "dask", pure=False) for c in calls]
        for k, _ in enumerate(dd.as_completed(futs), start=1):
            if progress:
                progress(n0 + k, n)
        return [f.result() for f in futs]
    except BaseException:
        if futs:
            client.cancel(futs)
        raise
    finally:
        if isinstance(scheduler, str):
            client.close()
