"""What every `biofoil` command shares: output levels, the bad-input line and its exit code,
progress, the console entry point."""

from __future__ import annotations

import functools
import inspect
import json
import os
import sys
import time
import typing
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import typer
from rich.markup import escape

from ..io import json_text

QUIET = typer.Option(False, "--quiet", "-q", help="Errors only: no progress, no warnings, "
                     "no informational lines (results and --json still print)")
VERBOSE = typer.Option(False, "--verbose", "-v", help="Also detail on stderr: resolved "
                       "configuration, per-step or per-case progress, timings, files written")

MAX_STEPS_HELP = ("Refuse more simulation steps than this (default: the case's "
                  "solver.max_steps if it sets one, else 100000)")
MAX_PANELS_HELP = "Refuse more body panels than this (default: 1000)"
LONG_RUN_S = 300.0
"""A run estimated to take longer than this [s] says so before it starts."""


def cost_warning(out, seconds: float, source) -> None:
    """A warning line (stderr) before work estimated at more than LONG_RUN_S."""
    from ..defaults import duration_text

    if seconds > LONG_RUN_S:
        out.warn(f"{source}: estimated {duration_text(seconds)} of wall time (on the 2-core "
                 "machine of docs/performance.md); Ctrl-C stops it and keeps what it computed")


def one_line(msg: object) -> str:
    """``msg`` with its whitespace (newlines included) collapsed: messages are one line."""
    return " ".join(str(msg).split())


def fail(msg: object, code: int = 2) -> typing.NoReturn:
    """One ``error: ...`` line on stderr, then exit ``code`` (2: bad input)."""
    typer.echo(f"error: {one_line(msg)}", err=True)
    raise typer.Exit(code)


class Out:
    """What a command prints, by verbosity. ``info``: normal results (stdout; nothing with
    --quiet). ``detail``: --verbose only, on stderr with the elapsed wall time [s], so that
    --json output on stdout stays machine-readable. ``warn``: stderr unless --quiet."""

    def __init__(self, quiet: bool = False, verbose: bool = False):
        self.quiet, self.verbose, self.t0 = quiet, verbose, time.perf_counter()

    def elapsed(self) -> float:
        """Wall time since the command started [s]."""
        return time.perf_counter() - self.t0

    def info(self, msg: str) -> None:
        if not self.quiet:
            typer.echo(msg)

    def detail(self, msg: str) -> None:
        if self.verbose:
            typer.echo(f"[{self.elapsed():7.1f} s] {msg}", err=True)

    def warn(self, msg: object) -> None:
        if not self.quiet:
            typer.echo(f"warning: {one_line(msg)}", err=True)

    def result(self, json_out: bool, obj, line: str, indent: int | None = None) -> None:
        """The result: ``obj`` as JSON on stdout with --json (--quiet too), else ``line``."""
        if json_out:
            typer.echo(json_text(obj, indent=indent))
        else:
            self.info(line)

    def config(self, cfg: dict) -> None:
        """The resolved configuration (defaults filled in), one line of JSON."""
        self.detail(f"resolved config: {json.dumps(cfg, separators=(',', ':'))}")

    def wrote(self, *paths: Path) -> None:
        """One line per file written (directories: every file below them) with its size."""
        if not self.verbose:
            return
        for p in map(Path, paths):
            for f in sorted(f for f in p.rglob("*") if f.is_file()) if p.is_dir() else [p]:
                if f.exists() and not f.name.startswith(".tmp-"):
                    self.detail(f"wrote {f} ({f.stat().st_size} bytes)")

    def progress(self, fn, label: str, every_case: bool = False):
        """``fn(cb)`` with a (k, n) progress callback: a bar on a terminal (``every_case``: kept
        on screen, with the elapsed time), else --verbose lines (``every_case``: each finished
        case; otherwise every tenth of the way), else (no terminal, a log or a pipe) a
        ``progress:`` line on stderr at most every PROGRESS_S seconds
        (:meth:`ticker`); nothing with --quiet."""
        if self.quiet:
            return fn(None)
        if not sys.stderr.isatty():
            if not self.verbose:
                return fn(self.ticker(label))
            if every_case:
                return fn(lambda k, n: self.detail(f"{label}: {k}/{n} done"))
            last = [-1]

            def cb(k, n):
                tenth = int(10 * k / n) if n else 0
                if tenth != last[0]:
                    last[0] = tenth
                    self.detail(f"{label}: {k}/{n}" + (f" ({100 * k / n:.0f} %)" if n else ""))

            return fn(cb)
        from rich.progress import BarColumn, Progress, TimeElapsedColumn, TimeRemainingColumn

        cols = (TimeElapsedColumn(), TimeRemainingColumn()) if every_case else \
            (TimeRemainingColumn(),)
        with Progress("[progress.description]{task.description}", BarColumn(),
                      "{task.completed}/{task.total}", *cols, transient=not every_case) as bar:
            task = bar.add_task("sweep" if every_case else label, total=None)
            return fn(lambda k, n: bar.update(task, completed=k, total=n))


    def ticker(self, label: str, period: float | None = None):
        """A (k, n) progress callback printing ``progress: LABEL: k/n (p %), elapsed, left``
        on stderr when ``period`` [s] (default: $BIOFOIL_PROGRESS_S, else PROGRESS_S) has
        passed since the last line (or the start) and k has moved."""
        import os

        if period is None:
            try:
                period = float(os.environ.get("BIOFOIL_PROGRESS_S", PROGRESS_S))
            except ValueError:
                period = PROGRESS_S
        t0 = time.perf_counter()
        last = {"t": t0, "k": None}

        def cb(k, n):
            now = time.perf_counter()
            if k == last["k"] or now - last["t"] < period:
                return
            last.update(t=now, k=k)
            msg = f"progress: {label}: {k}/{n}" if n else f"progress: {label}: {k}"
            if n:
                msg += f" ({100 * k / n:.0f} %)"
            msg += f", {now - t0:.0f} s elapsed"
            if n and 0 < k < n:
                msg += f", about {(now - t0) * (n - k) / k:.0f} s left"
            typer.echo(msg, err=True)

        return cb


PROGRESS_S = 30.0
"""Without a terminal, a progress line at most this often [s] ($BIOFOIL_PROGRESS_S)."""


def setup(quiet: bool, verbose: bool) -> Out:
    """Check --quiet/--verbose (both: exit 2) and route Python warnings and log records by them:
    --quiet hides warnings and log records below ERROR; the default shows warnings and
    WARNING records as one line each; --verbose also shows INFO records and every warning
    (DeprecationWarning included) with its category and source line."""
    import logging
    import warnings

    if quiet and verbose:
        fail("--quiet and --verbose cannot be used together")
    from ..flow.singularities import BackendError, resolve_backend
    from ..flow.threads import ThreadsError, parse_mode

    try:
        resolve_backend()  # a bad BIOFOIL_BACKEND stops every command before any work
        parse_mode(os.environ.get("BIOFOIL_THREADS"))  # and so does a bad BIOFOIL_THREADS
    except (BackendError, ThreadsError) as exc:
        fail(exc)
    if quiet:
        warnings.simplefilter("ignore")
    elif verbose:
        warnings.simplefilter("default")

    def show(message, category, filename, lineno, file=None, line=None):
        if not quiet:
            where = f" ({category.__name__}, {filename}:{lineno})" if verbose else ""
            typer.echo(f"warning: {one_line(message)}{where}", err=True)

    warnings.showwarning = show

    class Echo(logging.Handler):
        biofoil = True

        def emit(self, record):
            typer.echo(f"{record.levelname.lower()}: {record.name}: "
                       f"{one_line(record.getMessage())}", err=True)

    root = logging.getLogger()
    root.handlers = [h for h in root.handlers if not getattr(h, "biofoil", False)] + [Echo()]
    root.setLevel(logging.ERROR if quiet else logging.INFO if verbose else logging.WARNING)
    return Out(quiet, verbose)


def command(fn):
    """``fn(out, ...)`` as a command callback that also takes -q/--quiet and -v/--verbose:
    ``out`` is :func:`setup`'s :class:`Out`, and a bad-input exception the command lets
    through is its ``error:`` line with exit code 2, and so is a write the disk refused
    (full, I/O error: :func:`biofoil.io.is_write_error`), naming the file and the cause."""
    sig = inspect.signature(fn, eval_str=True)
    for p in sig.parameters.values():  # help shown as written: rich took [s] for markup
        if getattr(p.default, "help", None):
            p.default.help = escape(p.default.help)
    params = list(sig.parameters.values())[1:] + [
        inspect.Parameter(n, inspect.Parameter.KEYWORD_ONLY, default=d, annotation=bool)
        for n, d in (("quiet", QUIET), ("verbose", VERBOSE))]

    @functools.wraps(fn)
    def wrapper(*args, quiet: bool = False, verbose: bool = False, **kw):
        out = setup(quiet, verbose)
        try:
            return fn(out, *args, **kw)
        except KeyboardInterrupt as exc:  # Ctrl-C or SIGTERM where no command keeps a part
            interrupted(exc, f"{fn.__name__.replace('_', '-')} stopped before it finished; "
                             "its outputs are written only when complete")
        except BrokenProcessPool:  # a pool worker killed (SIGKILL, the OOM killer)
            fail("a worker process died (killed, or out of memory); finished jobs are kept "
                 "where the command keeps them; re-run the same command to resume", 3)
        except OSError as exc:  # a full disk or a failing one: the path and the cause
            from ..io import is_write_error, write_error

            if is_write_error(exc):
                fail(write_error(exc, exc.filename or "an output"))
            raise
        except ValueError as exc:  # the ones that mean bad input (one-line messages)
            from ..body.geometry import GeometryError
            from ..config import ConfigError
            from ..control.navigation import ControllerError, PathError
            from ..control.network import ModelError

            if isinstance(exc, ConfigError | GeometryError | PathError | ControllerError
                          | ModelError):
                fail(exc)
            raise

    wrapper.__signature__ = sig.replace(parameters=params)
    wrapper.__annotations__ = {p.name: p.annotation for p in params}
    return wrapper


def write_failed(exc: OSError, kept: str | None) -> typing.NoReturn:
    """The one line of a write the disk refused in a command that kept finished work
    (``kept`` says where), exit 3; exit 2 when it refused before any work (``kept`` None:
    the output directory's lock); any other OSError is raised again."""
    from ..io import is_write_error, write_error

    if not is_write_error(exc):
        raise exc
    fail(f"{write_error(exc, exc.filename or 'an output')}; "
         f"{kept or 'nothing was run or written'}", 3 if kept else 2)


def write(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically."""
    from ..io import write_text_atomic

    return write_text_atomic(path, text)


def check_writable(path: Path, directory: bool = False, inputs=()) -> None:
    """:func:`biofoil.options.check_writable` (the options load when a command first needs them)."""
    from ..options import check_writable as check

    check(path, directory, inputs)


def interrupt_code(exc: BaseException) -> int:
    """The exit code of an interrupt: 143 for SIGTERM, 130 for Ctrl-C."""
    return 143 if getattr(exc, "signum", 2) == 15 else 130


def interrupted(exc: BaseException, kept: str) -> typing.NoReturn:
    """One line on stderr saying what was interrupted and what was kept; exit 130 or 143."""
    what = str(exc) or ("by SIGTERM" if interrupt_code(exc) == 143 else "by Ctrl-C")
    typer.echo(f"interrupted: {one_line(what)}; {kept}", err=True)
    raise typer.Exit(interrupt_code(exc))


def _signal_handlers():
    """Ctrl-C and SIGTERM stop the command (``sim.clock.GATE``: at once, or at the end of the
    simulation step under way); the command then keeps what it finished. A second Ctrl-C
    exits at once."""
    import os
    import signal

    from ..interrupts import GATE

    presses = [0]

    def on_int(signum, frame):
        presses[0] += 1
        if presses[0] > 1:
            os.write(2, b"interrupted twice: exiting now\n")
            os._exit(130)
        GATE.pending = signal.SIGINT  # noted first: see on_term
        GATE.signal(signal.SIGINT)

    def on_term(signum, frame):
        # noted before it is raised: where Python swallows the raise (a __del__ or a weakref
        # callback running then: 'Exception ignored in ...'), the clock still takes it at
        # the end of the next step (a Ctrl-C so swallowed let a run go on to exit 0)
        GATE.pending = signal.SIGTERM
        GATE.signal(signal.SIGTERM)

    return {signal.SIGINT: on_int, signal.SIGTERM: on_term}


def run_app(app: typer.Typer, argv: list[str] | None = None) -> typing.NoReturn:
    """Run the command in ``argv`` (default: sys.argv[1:]) and exit with its code. Usage errors
    (unknown option, bad option type, missing argument) are one line on stderr with exit code
    2, like every other bad input."""
    try:  # typer >= 0.2x vendors click as typer._click; older typer runs on click itself
        from typer._click import exceptions as ce
    except ImportError:  # pragma: no cover
        from click import exceptions as ce
    import signal
    import threading

    old = {}
    if threading.current_thread() is threading.main_thread():
        for sig, handler in _signal_handlers().items():
            old[sig] = signal.signal(sig, handler)
    try:
        rv = app(args=argv, standalone_mode=False, prog_name="biofoil")
    except getattr(ce, "NoArgsIsHelpError", ()) as exc:
        from typer import rich_utils

        rich_utils.rich_format_error(exc)
        sys.exit(exc.exit_code)
    except ce.ClickException as exc:
        cmd = exc.ctx.command_path if getattr(exc, "ctx", None) is not None else "biofoil"
        msg = one_line(exc.format_message())
        try:  # typer's option coercion hides the rejected value in the pydantic cause
            msg += f" (got {exc.__cause__.errors()[0]['input']!r})"
        except (AttributeError, IndexError, KeyError, TypeError):
            pass
        typer.echo(f"error: {msg} (see `{cmd} --help`)", err=True)
        sys.exit(exc.exit_code)
    except typer.Abort as exc:  # an interrupt no command caught (click turns it into Abort)
        typer.echo("interrupted", err=True)
        sys.exit(interrupt_code(exc.__cause__ or exc))
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
        from ..interrupts import GATE

        GATE.pending = None  # a signal noted for this command is not the next one's
    sys.exit(rv if isinstance(rv, int) else 0)
