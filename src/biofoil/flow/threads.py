"""When the compiled kernels run on numba's thread pool (issue [rl] 2; docs/performance.md).

A parallel region waits for its slowest thread. When another program keeps a core busy, the
thread that lands there runs in that program's time slices, and a kernel that takes a tenth
of a millisecond waits milliseconds; the self-propelled mission took 2.65 x as long with one
core busy on two threads, 1.18 x on one. Hence the default, ``BIOFOIL_THREADS=auto``:

- serial below :data:`AUTO_MIN_WORK` pair interactions, where the pool buys nothing even on
  an idle machine (docs/performance.md, "Threading");
- above it, parallel only while another core is idle: the CPU time the machine spent busy
  (``/proc/stat``) less this process's own (``os.times``), sampled at most every
  :data:`SAMPLE_S` seconds, leaves at least :data:`MIN_SPARE` of a core to spare beside the
  calling thread. Where ``/proc/stat`` cannot be read it runs serially.

``BIOFOIL_THREADS=1`` (or ``serial``) always runs serially; ``all`` (or a number N > 1, the
pool's size) runs every kernel above :data:`PARALLEL_MIN_WORK` in parallel whatever the load
(the behaviour before). Read once, at the first kernel call; :func:`set_mode` changes it.
One process's pool of one thread (``numba.set_num_threads(1)``, as sweep workers set) is
always serial. The blob kernel's serial and parallel variants give bit-identical results
(each target's sum runs in the same order in both), so the default's choice never changes a
result; the exact panels kernel, whose variants differ in the last bit, stays serial under
``auto`` (:data:`AUTO_MIN_PANEL_WORK`).

Core module: the standard library only (numba is asked for its thread count lazily).
"""

from __future__ import annotations

import os
import time

PARALLEL_MIN_WORK = 200_000
"""Pair interactions below which no kernel runs in parallel: waking the pool costs more."""
AUTO_MIN_WORK = 1_500_000
"""The default's serial/parallel crossover [pair interactions] (a wake of about 1,200
vortices acting on itself), set from the idle-machine figures in docs/performance.md: the
mission's 4e5 pairs gained nothing from two threads."""
AUTO_MIN_PANEL_WORK = None
"""The same for the exact panels kernel (non-lifting bodies' wakes, field grids): None, never
under ``auto``. Its serial and parallel variants differ in the last bit (1 ulp on a third of
the points), and the default's results must not depend on the machine's load; ``all`` runs it
in parallel from :data:`PARALLEL_MIN_WORK` on, as before."""
SAMPLE_S = 0.5
"""How often the default looks at the machine's load [s]."""
MIN_SPARE = 0.75
"""Idle cores (beside the calling thread) the default needs before it runs in parallel."""
MODES = ("auto", "serial", "all")


class ThreadsError(ValueError):
    """A BIOFOIL_THREADS value that is not auto, serial, 1, all or a thread count."""


def parse_mode(text: str | None) -> tuple[str, int | None]:
    """(mode, thread count or None) of a ``BIOFOIL_THREADS`` value: ``auto`` (also empty or
    unset), ``serial`` (also ``1``), ``all`` or a number N >= 2 (``all`` on N threads)."""
    t = (text or "auto").strip().lower() or "auto"
    if t in ("auto", "serial", "all"):
        return t, None
    if t.isdigit() and int(t) >= 1:
        return ("serial", None) if int(t) == 1 else ("all", int(t))
    raise ThreadsError(f"BIOFOIL_THREADS: {text!r} is not auto, serial, 1, all or a thread "
                       "count")


def use_parallel(work: int, mode: str, threads: int, spare: float | None,
                 min_work: int = PARALLEL_MIN_WORK, auto_min_work: int = AUTO_MIN_WORK,
                 min_spare: float = MIN_SPARE) -> bool:
    """Whether a kernel of ``work`` pair interactions runs on the pool: never with one
    thread or below ``min_work``; ``all``: always above it; ``serial``: never; ``auto``:
    from ``auto_min_work`` on, and only when ``spare`` (idle cores beside the caller; None:
    unknown) is at least ``min_spare``."""
    if threads < 2 or work < min_work or mode == "serial":
        return False
    if mode == "all":
        return True
    return work >= auto_min_work and spare is not None and spare >= min_spare


def spare_cores(machine_busy: float, own_busy: float, cores: int) -> float:
    """Idle cores beside the calling thread: ``cores`` less the cores other processes kept
    busy (the machine's busy cores ``machine_busy`` less this process's ``own_busy``, both
    averaged over one interval) less one for the caller."""
    return cores - max(0.0, machine_busy - own_busy) - 1.0


def _proc_stat() -> tuple[float, int] | None:
    """(busy CPU seconds of the whole machine, cores) from /proc/stat, or None."""
    try:
        with open("/proc/stat", "rb") as f:
            fields = f.readline().split()
        tick = os.sysconf("SC_CLK_TCK")
        vals = [int(v) for v in fields[1:]]
    except (OSError, ValueError, AttributeError):
        return None
    idle = vals[3] + (vals[4] if len(vals) > 4 else 0)      # idle + iowait
    total = sum(vals[:8])                                    # guest time is inside user
    return (total - idle) / tick, os.cpu_count() or 1


class LoadMonitor:
    """The spare cores of the last interval (:func:`spare_cores`), refreshed at most every
    ``period`` seconds; None until two samples (or where /proc/stat is missing)."""

    def __init__(self, period: float = SAMPLE_S):
        self.period = period
        self._last = None
        self._next = 0.0
        self.spare: float | None = None

    def __call__(self) -> float | None:
        now = time.monotonic()
        if now < self._next:
            return self.spare
        self._next = now + self.period
        stat = _proc_stat()
        if stat is None:
            self.spare = None
            return None
        t = os.times()
        sample = (now, stat[0], t.user + t.system)
        if self._last is not None and now > self._last[0]:
            dt = now - self._last[0]
            self.spare = spare_cores((sample[1] - self._last[1]) / dt,
                                     (sample[2] - self._last[2]) / dt, stat[1])
        self._last = sample
        return self.spare


_STATE: dict = {}


def set_mode(text: str | None = None) -> str:
    """Set the policy from ``text`` (a BIOFOIL_THREADS value; None: the environment
    variable) and return the mode; a number N >= 2 also sets numba's pool to N threads."""
    mode, n = parse_mode(os.environ.get("BIOFOIL_THREADS") if text is None else text)
    if n is not None:
        import numba

        numba.set_num_threads(min(n, numba.config.NUMBA_NUM_THREADS))
    _STATE.update(mode=mode, monitor=LoadMonitor())
    return mode


def parallel(work: int, auto_min_work: int | None = AUTO_MIN_WORK) -> bool:
    """Whether a kernel of ``work`` pair interactions runs in parallel now
    (:func:`use_parallel` with this process's mode, pool size and load; ``auto_min_work``:
    the kernel's crossover, :data:`AUTO_MIN_WORK` for the blobs, :data:`AUTO_MIN_PANEL_WORK`
    for the panels)."""
    if work < PARALLEL_MIN_WORK:
        return False
    if not _STATE:
        set_mode()
    import numba

    mode = _STATE["mode"]
    if mode == "auto" and auto_min_work is None:
        return False
    spare = _STATE["monitor"]() if mode == "auto" and work >= auto_min_work else None
    return use_parallel(work, mode, numba.get_num_threads(), spare,
                        auto_min_work=auto_min_work)
