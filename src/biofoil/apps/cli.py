"""`biofoil ...`: parse -> config -> call the library -> write outputs.

Bad input: one line on stderr naming the key or file, exit code 2, no traceback. A run that
diverges: one line with the step, the time and the cause, exit code 3, and the partial record
is still written.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import typer

from .. import __version__

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="2-D unsteady panel method for a biomimetic underwater vehicle.")


def _one_line(msg: object) -> str:
    """``msg`` with its whitespace (newlines included) collapsed: messages are one line."""
    return " ".join(str(msg).split())


def _fail(msg: str, code: int = 2) -> None:
    typer.echo(f"error: {_one_line(msg)}", err=True)
    raise typer.Exit(code)


class _Out:
    """What a command prints, by verbosity. ``info``: normal results (stdout; nothing with
    --quiet). ``detail``: --verbose only, on stderr with the elapsed wall time [s], so that
    --json output on stdout stays machine-readable. ``warn``: stderr unless --quiet."""

    def __init__(self, quiet: bool = False, verbose: bool = False):
        import time

        self.quiet, self.verbose = quiet, verbose
        self.t0 = time.perf_counter()

    def elapsed(self) -> float:
        """Wall time since the command started [s]."""
        import time

        return time.perf_counter() - self.t0

    def info(self, msg: str) -> None:
        if not self.quiet:
            typer.echo(msg)

    def detail(self, msg: str) -> None:
        if self.verbose:
            typer.echo(f"[{self.elapsed():7.1f} s] {msg}", err=True)

    def warn(self, msg: object) -> None:
        if not self.quiet:
            typer.echo(f"warning: {_one_line(msg)}", err=True)

    def config(self, cfg: dict) -> None:
        """The resolved configuration (defaults filled in), one line of JSON."""
        self.detail(f"resolved config: {json.dumps(cfg, separators=(',', ':'))}")

    def wrote(self, *paths: Path) -> None:
        """One line per file written (directories: every file below them) with its size."""
        if not self.verbose:
            return
        for p in paths:
            files = sorted(f for f in Path(p).rglob("*") if f.is_file()) if Path(p).is_dir() \
                else [Path(p)]
            for f in files:
                if f.exists() and not f.name.startswith(".tmp-"):
                    self.detail(f"wrote {f} ({f.stat().st_size} bytes)")


def _setup(quiet: bool, verbose: bool) -> _Out:
    """Check --quiet/--verbose (both: exit 2) and route Python warnings and log records by them:
    --quiet hides warnings and log records below ERROR; the default shows warnings and
    WARNING records as one line each; --verbose also shows INFO records and every warning
    (DeprecationWarning included) with its category and source line."""
    import logging
    import warnings

    if quiet and verbose:
        _fail("--quiet and --verbose cannot be used together")
    if quiet:
        warnings.simplefilter("ignore")
    elif verbose:
        warnings.simplefilter("default")

    def show(message, category, filename, lineno, file=None, line=None):
        if quiet:
            return
        where = f" ({category.__name__}, {filename}:{lineno})" if verbose else ""
        typer.echo(f"warning: {_one_line(message)}{where}", err=True)

    warnings.showwarning = show

    class Echo(logging.Handler):
        def emit(self, record):
            typer.echo(f"{record.levelname.lower()}: {record.name}: "
                       f"{_one_line(record.getMessage())}", err=True)

    root = logging.getLogger()
    for h in [h for h in root.handlers if getattr(h, "_biofoil", False)]:
        root.removeHandler(h)
    h = Echo()
    h._biofoil = True
    root.addHandler(h)
    root.setLevel(logging.ERROR if quiet else logging.INFO if verbose else logging.WARNING)
    return _Out(quiet, verbose)


def _write_text_atomic(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (io.write_text_atomic)."""
    from ..io import write_text_atomic

    return write_text_atomic(path, text)


def _version(value: bool):
    if value:
        typer.echo(f"biofoil {__version__}")
        raise typer.Exit(0)


@app.callback()
def _main(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                       help="Print the version and exit.")):
    """biofoil command line."""


def _check_writable(path: Path, directory: bool = False) -> None:
    """Fail (exit 2) before any work when ``path`` cannot be written: as a file, or as a
    directory (created if missing) when ``directory``. Checks the nearest existing ancestor:
    it must be a writable directory."""
    import os

    if directory and path.exists() and not path.is_dir():
        _fail(f"{path}: exists and is not a directory")
    if not directory and path.is_dir():
        _fail(f"{path}: is a directory, expected a file name")
    probe = path.absolute() if directory else path.absolute().parent
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if not probe.is_dir():
        _fail(f"{path}: cannot create it, {probe} is a file, not a directory")
    if not os.access(probe, os.W_OK | os.X_OK):
        _fail(f"{path}: output location {probe} is not writable")


_QUIET = typer.Option(False, "--quiet", "-q", help="Errors only: no progress, no warnings, "
                      "no informational lines (results and --json still print)")
_VERBOSE = typer.Option(False, "--verbose", "-v", help="Also detail on stderr: resolved "
                        "configuration, per-step or per-case progress, timings, files written")


@app.command()
def run(case_file: Path = typer.Argument(..., help="TOML case file"),
        output: Path = typer.Option(..., "-o", "--output", help="NetCDF file to write"),
        json_out: bool = typer.Option(False, "--json", help="Print a one-object summary"),
        quiet: bool = _QUIET, verbose: bool = _VERBOSE):
    """Run a case file and write its NetCDF time history."""
    out = _setup(quiet, verbose)
    from ..body.geometry import GeometryError
    from ..config import ConfigError, load_case

    try:
        case = load_case(case_file)
        from ..config import FreeCase
        from ..sim.simulation import SimulationDiverged, make_flow, run_case

        free = isinstance(case, FreeCase)
        if free:
            from ..sim.freeswim import make_vehicle, run_free

            make_vehicle(case)  # geometry errors surface before any output
        else:
            flow = make_flow(case)
    except (ConfigError, GeometryError, ValueError) as exc:
        _fail(str(exc))
    _check_writable(output)
    from ..io import record_dataset, summary, write_atomic_netcdf

    sv = case.solver
    out.detail(f"{case_file}: {'free-swimming vehicle' if free else 'prescribed motion'}, "
               f"{case.body.n_panels} panels, dt = {sv.dt:g} s, t_end = {sv.t_end:g} s "
               f"({round(sv.t_end / sv.dt)} steps)")
    out.config(case.model_dump(mode="json"))
    status, message, code = "completed", "", 0
    t_sim = out.elapsed()
    try:
        if free:
            rec = _with_progress(lambda cb: run_free(case, progress=cb), quiet,
                                 f"run {case_file.name}", out)
        else:
            rec = _with_progress(lambda cb: run_case(case, progress=cb, flow=flow), quiet,
                                 f"run {case_file.name}", out)
    except SimulationDiverged as exc:
        rec, status, message, code = exc.record, "diverged", str(exc), 3
    t_sim = out.elapsed() - t_sim
    cfg = case.model_dump(mode="json")
    write_atomic_netcdf(record_dataset(rec, cfg, status, message), output)
    summ = summary(rec, status, message)
    out.detail(f"{status}: {summ['steps_recorded']} recorded steps in {t_sim:.2f} s wall")
    out.detail(f"summary: {json.dumps(summ)}")
    out.wrote(output)
    if json_out:
        typer.echo(json.dumps({**summ, "output": str(output)}))
    else:
        out.info(f"wrote {output}")
    if code:
        typer.echo(f"error: {message} (partial results written to {output})", err=True)
        raise typer.Exit(code)


def _text_progress(out: _Out | None, label: str):
    """A (k, n) progress callback that prints a --verbose line at every tenth of the way
    (when there is no terminal for a bar); None when not verbose."""
    if out is None or not out.verbose:
        return None
    last = [-1]

    def cb(k, n):
        tenth = int(10 * k / n) if n else 0
        if tenth != last[0]:
            last[0] = tenth
            out.detail(f"{label}: {k}/{n}" + (f" ({100 * k / n:.0f} %)" if n else ""))

    return cb


def _with_progress(fn, quiet: bool, label: str, out: _Out | None = None):
    if quiet or not sys.stderr.isatty():
        return fn(_text_progress(out, label))
    from rich.progress import BarColumn, Progress, TimeRemainingColumn

    with Progress("[progress.description]{task.description}", BarColumn(),
                  "{task.completed}/{task.total}", TimeRemainingColumn(),
                  transient=True) as prog:
        task = prog.add_task(label, total=None)

        def cb(k, n):
            prog.update(task, completed=k, total=n)

        return fn(cb)


@app.command()
def validate(names: list[str] | None = typer.Argument(  # noqa: UP007 (typer needs it)
                 None, help="Cases to run (default: all)"),
             json_out: bool = typer.Option(False, "--json", help="Print the report as JSON"),
             plots: Path | None = typer.Option(None, "--plots",  # noqa: UP007
                                                  help="Write figures and tables here"),
             quick: bool = typer.Option(False, "--quick", help="Reduced resolution"),
             quiet: bool = _QUIET, verbose: bool = _VERBOSE):
    """Run the named validation cases against their independent references."""
    out = _setup(quiet, verbose)
    from ..studies.validation.cases import CASES, run_validation

    for n in names or []:
        if n not in CASES:
            _fail(f"unknown validation case {n!r}; choose from {', '.join(CASES)}")
    if plots is not None:
        _check_writable(plots, directory=True)
    out.detail(f"cases: {', '.join(names or CASES)}; "
               f"{'quick' if quick else 'full'} resolution")
    last = [out.elapsed()]

    def prog(name):
        if verbose:
            out.detail(f"ran {name} in {out.elapsed() - last[0]:.1f} s")
            last[0] = out.elapsed()
        elif not quiet and not json_out:
            typer.echo(f"  ran {name}", err=True)

    results = run_validation(list(names) if names else None, quick=quick, progress=prog)
    report = {"biofoil_version": __version__, "quick": quick,
              "passed": all(r.passed for r in results),
              "cases": [r.to_dict() for r in results]}
    if plots is not None:
        from .plotting import validation_plots

        plots.mkdir(parents=True, exist_ok=True)
        files = validation_plots(results, plots)
        files.append(_write_text_atomic(plots / "validation.json", json.dumps(report, indent=2)))
        out.wrote(*files)
    if json_out:
        typer.echo(json.dumps(report, indent=2))
    else:
        for r in results:
            typer.echo(f"{'PASS' if r.passed else 'FAIL'}  {r.name}: {r.description}")
            for c in r.checks:
                tag = ("pass" if c.passed else "FAIL") if c.gating else "info"
                typer.echo(f"    [{tag}] {c.quantity}: measured {c.measured:.5g}, reference "
                           f"{c.reference:.5g}, deviation {c.deviation:+.3g} "
                           f"(tolerance {c.tolerance:.3g})")
    if not report["passed"]:
        raise typer.Exit(1)


@app.command()
def plot(netcdf: Path = typer.Argument(..., help="NetCDF written by `biofoil run`"),
         output: Path | None = typer.Option(None, "-o", "--output",
                                               help="PNG to write (default: beside the file)"),
         quiet: bool = _QUIET, verbose: bool = _VERBOSE):
    """Draw the trajectory with body outlines and the shed wake (paper Figs. 3 and 8)."""
    say = _setup(quiet, verbose)
    if not netcdf.exists():
        _fail(f"{netcdf}: file not found")
    if not netcdf.is_file():
        _fail(f"{netcdf}: not a file")
    out = output or netcdf.with_suffix(".png")
    _check_writable(out)
    try:  # a biofoil run file? (checked before anything is written)
        import xarray as xr

        with xr.open_dataset(netcdf, engine="h5netcdf") as ds:
            missing = [v for v in ("time", "x", "y", "theta") if v not in ds.variables]
            if missing:
                _fail(f"{netcdf}: not a `biofoil run` NetCDF file (no variable "
                      f"{missing[0]!r})")
            say.detail(f"{netcdf}: {ds.sizes.get('time', 0)} time steps, status "
                       f"{ds.attrs.get('status', '?')!r}, {ds.sizes.get('snapshot', 0)} "
                       f"snapshots, {ds.sizes.get('vortex', 0)} wake vortices at the end, "
                       f"{'free-swimming' if 'theta_te' in ds else 'prescribed motion'}")
    except (OSError, ValueError, KeyError, TypeError) as exc:
        _fail(f"{netcdf}: not a readable NetCDF file ({exc.__class__.__name__}: {exc})")
    from ..io import atomic_path
    from .plotting import plot_run

    try:  # drawn under a temporary name and renamed: never a half-written figure
        with atomic_path(out, out.suffix or ".png") as tmp:
            plot_run(netcdf, tmp)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        _fail(f"{netcdf}: cannot plot: {exc.__class__.__name__}: {exc}")
    say.wrote(out)
    say.info(f"wrote {out}")


@app.command()
def bench(json_out: bool = typer.Option(False, "--json", help="Print the figures as JSON"),
          quick: bool = typer.Option(False, "--quick", help="Smaller sizes, fewer repeats"),
          output: Path | None = typer.Option(None, "-o", "--output", help="Also write JSON"),
          quiet: bool = _QUIET, verbose: bool = _VERBOSE):
    """Speed benchmarks: wake kernel, step time, reference run, training cases."""
    out = _setup(quiet, verbose)
    if output is not None:
        _check_writable(output)
    from ..studies.bench import run_bench

    def prog(msg):
        if verbose:
            out.detail(f"bench: {msg}")
        elif not quiet and not json_out:
            typer.echo(f"  bench: {msg}", err=True)

    res = run_bench(quick=quick, progress=prog)
    for k, v in res.items():  # every measured figure, not only those against the targets
        if k not in ("vs_targets", "targets"):
            out.detail(f"{k}: {json.dumps(v)}")
    text = json.dumps(res, indent=2)
    if output is not None:
        _write_text_atomic(output, text)
        out.wrote(output)
    if json_out:
        typer.echo(text)
    else:
        for k, v in res["vs_targets"].items():
            if k != "note":
                t = res["targets"].get(k)
                typer.echo(f"{k}: {v:.4g}" + (f" (target {t:g})" if t is not None else ""))


@app.command()
def sweep(output: Path | None = typer.Option(None, "-o", "--output", help="Sweep directory"),
          paper: bool = typer.Option(False, "--paper", help="The paper's 343 schedules"),
          random: int | None = typer.Option(None, "--random", help="N random schedules"),
          seed: int = typer.Option(0, "--seed", help="Seed of --random"),
          workers: int | None = typer.Option(None, "--workers",
                                             help="Local processes (default: all cores; 0 = "
                                                  "serial in this process)"),
          scheduler: str | None = typer.Option(None, "--scheduler",
                                               help="Dask scheduler, tcp://HOST:PORT"),
          status_dir: Path | None = typer.Option(None, "--status", help="Report a directory"),
          base: Path | None = typer.Option(None, "--base", help="Free-swimming case file "
                                           "whose [vehicle]/[body]/[solver] the cases use"),
          dt: float = typer.Option(0.0025, "--dt", help="Time step [s]"),
          n_panels: int = typer.Option(40, "--n-panels"),
          t_cmd0: float = typer.Option(0.5, "--t-cmd0", help="First command time [s]"),
          dt2: float = typer.Option(0.25, "--dt2", help="Delta_T2 between commands [s]"),
          dt1: float = typer.Option(1.0, "--dt1", help="Delta_T1 look-ahead [s]"),
          max_deg: float = typer.Option(30.0, "--max-deg", help="--random: angle range [deg]"),
          quiet: bool = _QUIET, verbose: bool = _VERBOSE):
    """Training data: simulate deflection schedules, resumable, local pool or Dask."""
    import math
    import os
    from concurrent.futures.process import BrokenProcessPool

    from ..studies import sweep as sw

    out = _setup(quiet, verbose)
    if status_dir is not None:
        if not (status_dir / "sweep.json").is_file():
            _fail(f"{status_dir}: not a sweep directory (no sweep.json)")
        try:
            st = sw.status(status_dir)
        except (ValueError, KeyError, TypeError) as exc:
            _fail(f"{status_dir / 'sweep.json'}: corrupt sweep file ({exc.__class__.__name__}: "
                  f"{exc})")
        typer.echo(json.dumps(st))
        return
    if output is None:
        _fail("--output DIR is required")
    if paper == (random is not None):
        _fail("choose exactly one of --paper and --random N")
    if random is not None and random < 1:
        _fail(f"--random: must be >= 1 (got {random})")
    if not 0 < max_deg <= 60:
        _fail(f"--max-deg: must be in (0, 60] (got {max_deg})")
    if workers is not None and workers < 0:
        _fail(f"--workers: must be >= 0 (got {workers})")
    for name, v in (("--dt", dt), ("--dt2", dt2), ("--dt1", dt1), ("--t-cmd0", t_cmd0)):
        if not (v > 0 and math.isfinite(v)):
            _fail(f"{name}: must be a finite number > 0 (got {v})")
    if t_cmd0 < dt2:
        _fail(f"--t-cmd0 ({t_cmd0}) must be at least --dt2 ({dt2}): the first ramp starts "
              "one Delta_T2 earlier")
    if n_panels < 8 or n_panels % 2:
        _fail(f"--n-panels: must be an even number >= 8 (got {n_panels})")
    base_d = {}
    if base is not None:
        from ..config import ConfigError, load_toml

        try:
            base_all = load_toml(base)
        except ConfigError as exc:
            _fail(str(exc))
        known = ("body", "vehicle", "solver", "initial", "schedule", "output", "waypoints",
                 "navigation")
        for k, v in base_all.items():
            if k not in known:
                _fail(f"{base}: {k}: unknown key (a case file has {', '.join(known)})")
            if not isinstance(v, dict):
                _fail(f"{base}: {k}: expected a [{k}] table, got {v!r}")
        base_d = {k: v for k, v in base_all.items() if k in ("body", "vehicle", "solver")}
    spec = sw.SweepSpec(t_cmd0, dt2, dt1, dt, n_panels, base_d.get("body", {}).get("chord",
                                                                                 0.612), base_d)
    if paper:
        cases = sw.paper_cases()
    else:  # random first-command times within +-0.6 Delta_T2 of --t-cmd0
        lo = max(dt2, t_cmd0 - 0.6 * dt2)
        cases = sw.random_cases(random, seed, max_deg=max_deg,
                                t_cmd0=(lo, t_cmd0 + 0.6 * dt2))
    try:  # validate one case file before starting
        from ..config import ConfigError, parse_case

        parse_case(sw.case_dict(spec, cases[0]), f"{base}" if base else "sweep case")
    except ConfigError as exc:
        _fail(str(exc))
    _check_writable(output, directory=True)
    meta_file = output / "sweep.json"
    if meta_file.exists():
        try:
            json.loads(meta_file.read_text())["spec"]
        except (OSError, ValueError, KeyError, TypeError) as exc:
            _fail(f"{meta_file}: corrupt sweep file ({exc.__class__.__name__}); use another "
                  "output directory")
    pl = sw.plan(cases)
    out.detail(f"{len(cases)} table rows from {len(pl.canonical)} simulations (mirror "
               f"symmetry); spec {json.dumps(spec.key())}")
    if meta_file.exists():
        out.detail(f"resuming {output}: {json.dumps(sw.status(output, cases))}")
    where = (f"Dask at {scheduler}" if scheduler else "this process" if workers == 0
             else f"{workers or os.cpu_count()} local worker processes")
    out.detail(f"runs on {where}")
    from .. import __version__

    prov = {"command": "biofoil sweep " + ("--paper" if paper else f"--random {random} "
                                             f"--seed {seed}"), "biofoil_version": __version__}
    try:
        res = _with_sweep_progress(
            lambda cb: sw.run_sweep(cases, spec, output, workers, scheduler, cb, prov), quiet,
            out, "sweep simulations")
    except ValueError as exc:
        _fail(str(exc))
    except BrokenProcessPool:
        typer.echo(f"error: a sweep worker died; finished cases are kept in {output}; "
                   "re-run the same command to resume", err=True)
        raise typer.Exit(3) from None
    except KeyboardInterrupt:
        typer.echo(f"interrupted; finished cases are kept in {output}; re-run to resume",
                   err=True)
        raise typer.Exit(130) from None
    from .plotting import sweep_plot

    if res["rows"]:
        sweep_plot(output)
    if verbose:
        for cid in pl.canonical:
            rec = sw.read_case_file(sw.case_path(output, cid))
            if rec is not None and rec.get("status") != "ok":
                out.detail(f"failed {cid}: {rec.get('error', '')}")
        out.wrote(*sorted(f for f in output.iterdir() if f.is_file()))
        out.detail(f"{output / 'cases'}: {len(list((output / 'cases').glob('*.json')))} case "
                   "files")
    typer.echo(json.dumps(res) if quiet else f"sweep: {json.dumps(res)}; table in "
               f"{output / 'cases.csv'}, {output / 'cases.nc'}")
    if res["failed"]:
        raise typer.Exit(3)


def _with_sweep_progress(fn, quiet: bool, out: _Out | None = None, label: str = "sweep"):
    if quiet or not sys.stderr.isatty():
        if out is not None and out.verbose:  # every finished case
            return fn(lambda k, n: out.detail(f"{label}: {k}/{n} done"))
        return fn(None)
    from rich.progress import BarColumn, Progress, TimeElapsedColumn, TimeRemainingColumn

    with Progress("[progress.description]{task.description}", BarColumn(),
                  "{task.completed}/{task.total}", TimeElapsedColumn(), TimeRemainingColumn(),
                  transient=False) as prog:
        task = prog.add_task("sweep", total=None)
        return fn(lambda k, n: prog.update(task, completed=k, total=n))


@app.command()
def navigate(case_file: Path = typer.Argument(..., help="Navigation case file (TOML)"),
             output: Path = typer.Option(..., "-o", "--output", help="Output directory"),
             model: Path | None = typer.Option(None, "--model",
                                               help="The controller's model file (paper-nn: "
                                                    "network, mpc: forward model; default: "
                                                    "shipped)"),
             controller: str | None = typer.Option(
                 None, "--controller", help="paper-nn | los-pid | mpc | module:Class "
                                            "(default: the case's navigation.controller)"),
             json_out: bool = typer.Option(False, "--json", help="Print summary.json"),
             quiet: bool = _QUIET, verbose: bool = _VERBOSE):
    """Navigate the vehicle through the waypoints with a controller (default: the paper's
    network)."""
    import warnings

    out = _setup(quiet, verbose)
    from ..config import ConfigError, NavCase, load_case
    from ..control.controllers import ControllerContext, check_name, make_controller
    from ..control.navigation import ControllerError, Path2D, PathError

    try:
        case = load_case(case_file)
        if not isinstance(case, NavCase):
            raise ConfigError(f"{case_file}: waypoints: a navigation case needs [waypoints]")
        if controller is not None:
            case.navigation.controller = check_name(controller, "--controller")
        path = Path2D(case.waypoints.points)
        mpath = model or (Path(case.navigation.model) if case.navigation.model else None)
        if mpath is not None and not mpath.is_absolute() and model is None:
            mpath = case_file.parent / mpath
        ctrl = make_controller(case.navigation.controller,
                               ControllerContext.from_case(case, str(mpath) if mpath else None),
                               case.navigation.controller_options,
                               "--controller" if controller is not None
                               else f"{case_file}: navigation.controller")
    except (ConfigError, PathError) as exc:
        _fail(str(exc))
    _check_writable(output, directory=True)
    nav = case.navigation
    meta = getattr(getattr(ctrl, "net", None), "meta", None) or getattr(
        getattr(ctrl, "model", None), "meta", None) or {}
    out.detail(f"{case_file}: {len(case.waypoints.points)} waypoints, path "
               f"{path.length / case.body.chord:.2f} c long; controller {nav.controller}, model "
               f"{mpath or 'shipped'} ({json.dumps(meta.get('hidden'))} hidden, training "
               f"data sha256 {str(meta.get('training_data_sha256', '?'))[:12]})")
    out.config(case.model_dump(mode="json"))
    from ..control.navigation import navigate as run_nav
    from ..io import record_dataset, write_atomic_netcdf
    from ..sim.simulation import SimulationDiverged
    from .plotting import navigation_plots

    case.output.snapshot_times = [0.0]  # the start; navigate() adds the end
    status, message = "completed", ""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            res = _with_progress(lambda cb: run_nav(case, path, ctrl, nav.sampling_s,
                                                    nav.lookahead_s, nav.max_time_s,
                                                    (lambda f: cb(int(1000 * f), 1000))
                                                    if cb else None),
                                 quiet, f"navigate {case_file.name} (path fraction)", out)
        except SimulationDiverged as exc:  # keep what was computed
            write_atomic_netcdf(record_dataset(exc.record, case.model_dump(mode="json"),
                                               "diverged", str(exc)), output / "trajectory.nc")
            _fail(f"{exc} (partial trajectory written to {output / 'trajectory.nc'})", 3)
        except ControllerError as exc:
            _fail(str(exc))
    for w in caught:
        out.warn(w.message)
    for t, cmd in zip(res.t_sample, res.commands_deg, strict=True):
        out.detail(f"t = {t:7.3f} s: command theta_TE -> {cmd:+7.2f} deg")
    rec = res.record
    output.mkdir(parents=True, exist_ok=True)
    summ = {**res.summary(case.body.chord), "controller": nav.controller,
            "sampling_s": nav.sampling_s, "lookahead_s": nav.lookahead_s}
    write_atomic_netcdf(record_dataset(rec, case.model_dump(mode="json"), status, message),
                        output / "trajectory.nc")
    navigation_plots(res, case, output, title=case_file.stem)
    _write_text_atomic(output / "summary.json", json.dumps(summ, indent=1))
    out.detail(f"simulated {summ['duration_s']:.2f} s, {summ['n_commands']} controller calls")
    out.wrote(output)
    if json_out:
        typer.echo(json.dumps(summ))
    else:
        out.info(f"navigation: rms error {summ['rms_error_c']:.4f} c, max "
                   f"{summ['max_error_c']:.4f} c, completed {summ['completed']}; wrote "
                   f"{output}")


@app.command()
def train(table: Path = typer.Argument(..., help="Sweep directory (or its cases.csv)"),
          output: Path = typer.Option(..., "-o", "--output", help="Model file (JSON)"),
          seed: int = typer.Option(0, "--seed"),
          json_out: bool = typer.Option(False, "--json", help="Print the training report"),
          quiet: bool = _QUIET, verbose: bool = _VERBOSE):
    """Train the paper's controller network on a sweep table (mirror-augmented)."""
    out = _setup(quiet, verbose)
    from ..control.network import ModelError
    from ..control.network import train as fit_network

    _check_writable(output)
    out.detail(f"training table {table}, seed {seed}")
    try:
        net, rep = fit_network(table, seed=seed)
    except ModelError as exc:
        _fail(str(exc))
    out.detail(f"{rep['training_rows']} rows (mirror-augmented), sha256 "
               f"{rep['training_data_sha256'][:12]}")
    for t in rep["trials"]:
        out.detail(f"hidden {t['hidden']}: train rms {t['train']['rms_deg']:.3f} deg, "
                   f"held-out rms {t['held_out']['rms_deg']:.3f} deg, max "
                   f"{t['held_out']['max_abs_deg']:.3f} deg")
    out.detail(f"chose {rep['chosen_hidden']} (smallest within 10 % of the best held-out rms); "
               f"refit on all rows: sse fraction {rep['all_data']['sse_fraction']:.2e}")
    net.save(output)
    out.wrote(output)
    if json_out:
        typer.echo(json.dumps(rep, indent=1))
    else:
        h = rep["chosen_held_out"]
        out.info(f"trained {rep['chosen_hidden']} on {rep['training_rows']} rows: held-out "
                   f"rms {h['rms_deg']:.3f} deg, max {h['max_abs_deg']:.3f} deg; all data "
                   f"sse fraction {rep['all_data']['sse_fraction']:.2e}; wrote {output}")


@app.command("train-forward")
def train_forward(sources: list[Path] = typer.Argument(  # noqa: B008 (typer needs it)
                      ..., help="Sweep directories, or one forward-model table (CSV)"),
                  output: Path = typer.Option(..., "-o", "--output",
                                              help="Forward-model file (JSON)"),
                  table_out: Path | None = typer.Option(
                      None, "--table", help="Where the table built from sweep directories "
                                            "goes (default: OUTPUT with .csv)"),
                  seed: int = typer.Option(0, "--seed"),
                  json_out: bool = typer.Option(False, "--json", help="Print the report"),
                  quiet: bool = _QUIET, verbose: bool = _VERBOSE):
    """Train the MPC's forward model (displacement and heading change over Delta_T2 for a
    candidate command) on sweep data."""
    import math

    out = _setup(quiet, verbose)
    from ..control import forward
    from ..control.network import ModelError

    _check_writable(output)
    try:
        if len(sources) == 1 and sources[0].is_file():
            table = sources[0]
        else:
            for d in sources:
                if not (d / "sweep.json").is_file():
                    raise ModelError(f"{d}: not a sweep directory (no sweep.json)")
            table = table_out or output.with_suffix(".csv")
            _check_writable(table)
            n = forward.build_table(sources, table)
            out.detail(f"built {table}: {n} steps from {len(sources)} sweep(s)")
        model, rep = forward.train(table, seed=seed)
    except ModelError as exc:
        _fail(str(exc))
    for t in rep["trials"]:
        out.detail(f"hidden {t['hidden']}: held-out mean unexplained variance "
                   f"{t['score']:.2e}")
    model.save(output)
    out.wrote(output)
    if json_out:
        typer.echo(json.dumps(rep, indent=1))
    else:
        h, ch = rep["chosen_held_out"], rep["chained_held_out"]
        out.info(f"trained {rep['chosen_hidden']} on {rep['training_rows']} rows: held-out "
                 f"rms dy_bar {h['dy_bar']['rms']:.4f}, dtheta "
                 f"{math.degrees(h['dtheta']['rms']):.3f} deg; 4-step chain position rms "
                 f"{ch.get('position_rms_c', float('nan')):.4f} c; wrote {output}")


@app.command()
def tune(controller: str = typer.Argument(..., help="los-pid | mpc"),
         output: Path = typer.Option(..., "-o", "--output", help="Gains file (JSON)"),
         rounds: int = typer.Option(2, "--rounds", help="Rounds of the coordinate search"),
         workers: int = typer.Option(1, "--workers", help="Paths flown in parallel"),
         start_file: Path | None = typer.Option(
             None, "--start", help="Gains file to start from (default: the class defaults)"),
         quiet: bool = _QUIET, verbose: bool = _VERBOSE):
    """Tune a controller's gains on training paths that exclude the error-map arcs (a
    coordinate search; writes the gains file that biofoil ships as data/<name>.json)."""
    out = _setup(quiet, verbose)
    from ..config import ConfigError
    from ..control.controllers import load_gains
    from ..studies import tuning

    if controller not in tuning.PARAMS:
        _fail(f"controller: can tune {', '.join(tuning.PARAMS)} (got {controller!r})")
    if rounds < 0 or workers < 1:
        _fail(f"--rounds must be >= 0 and --workers >= 1 (got {rounds}, {workers})")
    try:
        start = load_gains(controller, defaults_only=True)
        if start_file is not None:
            start.update(load_gains(controller, start_file))
    except ConfigError as exc:
        _fail(str(exc))
    _check_writable(output)
    out.detail(f"start {start}; training paths "
               f"{[tp.name for tp in tuning.TRAINING_PATHS]}")
    doc = tuning.tune(controller, start, output, rounds, workers,
                      progress=lambda n, g, sc: out.info(f"evaluation {n}: score {sc:.5f} c "
                                                         f"for {g}"))
    out.wrote(output)
    out.info(f"best score {doc['score']:.5f} c with {doc['gains']}; wrote {output}")


def _floats(text: str, name: str) -> list[float]:
    import math

    try:
        vals = [float(v) for v in text.replace(" ", "").split(",") if v]
    except ValueError:
        _fail(f"{name}: expected comma-separated numbers, got {text!r}")
    if not vals or any(not (v > 0 and math.isfinite(v)) for v in vals):
        _fail(f"{name}: values must be finite and positive, got {text!r}")
    return vals


@app.command()
def errormap(output: Path = typer.Option(..., "-o", "--output", help="Output directory"),
             radii: str = typer.Option("2,4,8,16,32", "--radii", help="R/c values"),
             speeds: str = typer.Option("1.2,1.7,2.2", "--speeds", help="V/c values [1/s]"),
             length_c: float = typer.Option(20.0, "--length-c", help="Arc length / c"),
             controllers: str = typer.Option(
                 "paper-nn", "--controllers",
                 help="Comma-separated: paper-nn, los-pid, mpc, module:Class"),
             paper_cases: bool | None = typer.Option(
                 None, "--paper-cases/--no-paper-cases",
                 help="Also fly the paper's three sample cases (default: when comparing "
                      "several controllers)"),
             model: Path | None = typer.Option(None, "--model", help="paper-nn network file"),
             forward_model: Path | None = typer.Option(None, "--forward-model",
                                                       help="mpc forward-model file"),
             workers: int | None = typer.Option(None, "--workers"),
             scheduler: str | None = typer.Option(None, "--scheduler"),
             dt: float = typer.Option(0.0025, "--dt"),
             quiet: bool = _QUIET, verbose: bool = _VERBOSE):
    """The navigation error study (paper Fig. 11): arcs of several radii and speeds."""
    import math

    out = _setup(quiet, verbose)
    from ..studies import errormap as em

    rs, vs = _floats(radii, "--radii"), _floats(speeds, "--speeds")
    from ..config import ConfigError
    from ..control.controllers import ControllerContext, make_controller

    ctrls = list(dict.fromkeys(c.strip() for c in controllers.split(",") if c.strip()))
    if not ctrls:
        _fail(f"--controllers: no controller named (got {controllers!r})")
    for c in ctrls:  # build each once here so that bad names and model files fail now
        try:
            m = model if c == "paper-nn" else forward_model if c == "mpc" else None
            make_controller(c, ControllerContext(model=str(m) if m else None),
                            key="--controllers")
        except ConfigError as exc:
            _fail(str(exc))
    with_cases = len(ctrls) > 1 if paper_cases is None else paper_cases
    for name, v in (("--length-c", length_c), ("--dt", dt)):
        if not (v > 0 and math.isfinite(v)):
            _fail(f"{name}: must be a finite number > 0 (got {v})")
    if workers is not None and workers < 0:
        _fail(f"--workers: must be >= 0 (got {workers})")
    if model is not None:
        from ..control.network import ModelError, load

        try:
            load(model)
        except ModelError as exc:
            _fail(str(exc))
    if forward_model is not None:
        from ..control.forward import load as load_forward
        from ..control.network import ModelError

        try:
            load_forward(forward_model)
        except ModelError as exc:
            _fail(str(exc))
    _check_writable(output, directory=True)
    runs = [em.ArcRun(r, v, c, length_c=length_c, dt=dt) for c in ctrls for r in rs for v in vs]
    if with_cases:
        runs += [em.CaseRun(name, c, dt=dt) for c in ctrls for name in em.PAPER_CASES]
    where = (f"Dask at {scheduler}" if scheduler else "this process" if workers == 0
             else "local worker processes")
    out.detail(f"{len(runs)} runs: controllers {ctrls}, R/c {rs}, V/c {vs}, length "
               f"{length_c:g} c, dt {dt:g} s, paper cases {with_cases}; model "
               f"{model or 'shipped'}, forward model {forward_model or 'shipped'}; on {where}")
    rows = _with_sweep_progress(
        lambda cb: em.run_errormap(runs, output, workers, scheduler,
                                   str(model) if model else None, cb,
                                   str(forward_model) if forward_model else None),
        quiet, out, "errormap runs")
    from .plotting import errormap_plots

    errormap_plots([r for r in rows if "case" not in r], output)
    if len(ctrls) > 1:
        em.write_comparison(rows, output)
    for r in rows:
        where = (r["case"] if "case" in r else f"R/c={r['radius_c']:g} V/c={r['speed_c']:g}")
        out.info(f"{r['controller']} {where}: rms {r['rms_error_c']:.4f} c, max "
                 f"{r['max_error_c']:.4f} c, completed {r['completed']}")
        if r.get("status") != "ok":
            out.detail(f"{r['controller']} {where}: {r.get('status')}: {r.get('error', '')}")
    out.wrote(*sorted(f for f in output.iterdir() if f.is_file()))
    out.info(f"wrote {output / ('comparison.md' if len(ctrls) > 1 else 'errormap.csv')}")


@app.command()
def demo(output: Path = typer.Option(Path("biofoil-demo"), "-o", "--output",
                                     help="Output directory"),
         quick: bool = typer.Option(False, "--quick", help="A short path (smoke test)"),
         quiet: bool = _QUIET, verbose: bool = _VERBOSE):
    """The main job: validation summary, square navigation, figures, GIF, index.html."""
    out = _setup(quiet, verbose)
    _check_writable(output, directory=True)
    from .demo import run_demo

    if verbose:  # a line with the wall time at each stage and every tenth of the navigation
        def prog(msg, frac):
            key = (msg, int(10 * frac))
            if getattr(prog, "last", None) != key:
                prog.last = key
                out.detail(f"demo: {msg} ({100 * frac:.0f} %)")

        res = run_demo(output, prog, quick)
    elif quiet or not sys.stderr.isatty():
        def prog(msg, frac):
            if not quiet:
                pct = int(100 * frac)
                if pct % 10 == 0 and getattr(prog, "last", None) != pct:
                    prog.last = pct
                    typer.echo(f"  demo: {msg} ({pct} %)", err=True)

        res = run_demo(output, prog, quick)
    else:
        from rich.progress import BarColumn, Progress, TimeElapsedColumn

        with Progress("[progress.description]{task.description}", BarColumn(),
                      TimeElapsedColumn()) as p:
            task = p.add_task("demo", total=1.0)
            res = run_demo(output, lambda m, f: p.update(task, completed=f, description=m),
                           quick)
    nav = res["navigation"]
    out.wrote(output)
    out.info(f"validation passed: {res['validation_passed']}; navigation rms error "
             f"{nav['rms_error_c']:.4f} c, max {nav['max_error_c']:.4f} c")
    out.info(f"open {output / 'index.html'} (figures, animation.gif, navigation.nc, "
             "summary.json are beside it)")


def main(argv: list[str] | None = None) -> None:
    """Console-script entry point: runs the command in ``argv`` (default: sys.argv[1:]) and
    exits with its code. Usage errors (unknown option, bad option type, missing argument) are
    one line on stderr with exit code 2, like every other bad input."""
    try:  # typer >= 0.2x vendors click as typer._click; older typer runs on click itself
        from typer._click import exceptions as ce
    except ImportError:  # pragma: no cover
        from click import exceptions as ce
    try:
        rv = app(args=argv, standalone_mode=False, prog_name="biofoil")
    except getattr(ce, "NoArgsIsHelpError", ()) as exc:
        from typer import rich_utils

        rich_utils.rich_format_error(exc)
        sys.exit(exc.exit_code)
    except ce.ClickException as exc:
        cmd = exc.ctx.command_path if getattr(exc, "ctx", None) is not None else "biofoil"
        msg = _one_line(exc.format_message())
        try:  # typer's option coercion hides the rejected value in the pydantic cause
            got = exc.__cause__.errors()[0]["input"]
            msg += f" (got {got!r})"
        except (AttributeError, IndexError, KeyError, TypeError):
            pass
        typer.echo(f"error: {msg} (see `{cmd} --help`)", err=True)
        sys.exit(exc.exit_code)
    except typer.Abort:
        typer.echo("aborted", err=True)
        sys.exit(130)
    sys.exit(rv if isinstance(rv, int) else 0)


if __name__ == "__main__":  # pragma: no cover
    main()
