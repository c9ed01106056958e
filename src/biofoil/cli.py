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

from . import __version__

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="2-D unsteady panel method for a biomimetic underwater vehicle.")


def _fail(msg: str, code: int = 2) -> None:
    typer.echo(f"error: {msg}", err=True)
    raise typer.Exit(code)


def _version(value: bool):
    if value:
        typer.echo(f"biofoil {__version__}")
        raise typer.Exit(0)


@app.callback()
def _main(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                       help="Print the version and exit.")):
    """biofoil command line."""


def _check_writable(path: Path) -> None:
    parent = path.resolve().parent
    if parent.exists() and not parent.is_dir():
        _fail(f"{path}: parent {parent} is not a directory")
    probe = parent
    while not probe.exists():
        probe = probe.parent
    import os

    if not os.access(probe, os.W_OK):
        _fail(f"{path}: output location is not writable")


@app.command()
def run(case_file: Path = typer.Argument(..., help="TOML case file"),
        output: Path = typer.Option(..., "-o", "--output", help="NetCDF file to write"),
        json_out: bool = typer.Option(False, "--json", help="Print a one-object summary"),
        quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar")):
    """Run a case file and write its NetCDF time history."""
    from .config import ConfigError, load_case
    from .geometry import GeometryError

    try:
        case = load_case(case_file)
        from .config import FreeCase
        from .simulation import SimulationDiverged, make_flow, run_case

        free = isinstance(case, FreeCase)
        if free:
            from .freeswim import make_vehicle, run_free

            make_vehicle(case)  # geometry errors surface before any output
        else:
            flow = make_flow(case)
    except (ConfigError, GeometryError, ValueError) as exc:
        _fail(str(exc))
    _check_writable(output)
    from .io import record_dataset, summary, write_atomic_netcdf

    status, message, code = "completed", "", 0
    try:
        if free:
            rec = _with_progress(lambda cb: run_free(case, progress=cb), quiet,
                                 f"run {case_file.name}")
        else:
            rec = _with_progress(lambda cb: run_case(case, progress=cb, flow=flow), quiet,
                                 f"run {case_file.name}")
    except SimulationDiverged as exc:
        rec, status, message, code = exc.record, "diverged", str(exc), 3
    cfg = case.model_dump(mode="json")
    write_atomic_netcdf(record_dataset(rec, cfg, status, message), output)
    if json_out:
        typer.echo(json.dumps({**summary(rec, status, message), "output": str(output)}))
    elif not quiet:
        typer.echo(f"wrote {output}")
    if code:
        typer.echo(f"error: {message} (partial results written to {output})", err=True)
        raise typer.Exit(code)


def _with_progress(fn, quiet: bool, label: str):
    if quiet or not sys.stderr.isatty():
        return fn(None)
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
             quiet: bool = typer.Option(False, "--quiet", "-q")):
    """Run the named validation cases against their independent references."""
    from .validation.cases import CASES, run_validation

    for n in names or []:
        if n not in CASES:
            _fail(f"unknown validation case {n!r}; choose from {', '.join(CASES)}")
    if plots is not None:
        _check_writable(plots / "x")

    def prog(name):
        if not quiet and not json_out:
            typer.echo(f"  ran {name}", err=True)

    results = run_validation(list(names) if names else None, quick=quick, progress=prog)
    report = {"biofoil_version": __version__, "quick": quick,
              "passed": all(r.passed for r in results),
              "cases": [r.to_dict() for r in results]}
    if plots is not None:
        from .plotting import validation_plots

        plots.mkdir(parents=True, exist_ok=True)
        validation_plots(results, plots)
        (plots / "validation.json").write_text(json.dumps(report, indent=2))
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
         quiet: bool = typer.Option(False, "--quiet", "-q")):
    """Draw the trajectory with body outlines and the shed wake (paper Figs. 3 and 8)."""
    if not netcdf.is_file():
        _fail(f"{netcdf}: file not found")
    out = output or netcdf.with_suffix(".png")
    _check_writable(out)
    from .plotting import plot_run

    try:
        plot_run(netcdf, out)
    except (OSError, ValueError, KeyError) as exc:
        _fail(f"{netcdf}: cannot plot: {exc.__class__.__name__}: {exc}")
    if not quiet:
        typer.echo(f"wrote {out}")


@app.command()
def bench(json_out: bool = typer.Option(False, "--json", help="Print the figures as JSON"),
          quick: bool = typer.Option(False, "--quick", help="Smaller sizes, fewer repeats"),
          output: Path | None = typer.Option(None, "-o", "--output", help="Also write JSON"),
          quiet: bool = typer.Option(False, "--quiet", "-q")):
    """Speed benchmarks: wake kernel, step time, reference run, training cases."""
    if output is not None:
        _check_writable(output)
    from .bench import run_bench

    def prog(msg):
        if not quiet and not json_out:
            typer.echo(f"  bench: {msg}", err=True)

    res = run_bench(quick=quick, progress=prog)
    text = json.dumps(res, indent=2)
    if output is not None:
        output.write_text(text)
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
          quiet: bool = typer.Option(False, "--quiet", "-q")):
    """Training data: simulate deflection schedules, resumable, local pool or Dask."""
    from concurrent.futures.process import BrokenProcessPool

    from . import sweep as sw

    if status_dir is not None:
        if not (status_dir / "sweep.json").is_file():
            _fail(f"{status_dir}: not a sweep directory (no sweep.json)")
        typer.echo(json.dumps(sw.status(status_dir)))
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
        if not v > 0:
            _fail(f"{name}: must be > 0 (got {v})")
    if t_cmd0 < dt2:
        _fail(f"--t-cmd0 ({t_cmd0}) must be at least --dt2 ({dt2}): the first ramp starts "
              "one Delta_T2 earlier")
    if n_panels < 8 or n_panels % 2:
        _fail(f"--n-panels: must be an even number >= 8 (got {n_panels})")
    base_d = {}
    if base is not None:
        from .config import ConfigError, load_toml

        try:
            base_d = {k: v for k, v in load_toml(base).items()
                      if k in ("body", "vehicle", "solver")}
        except ConfigError as exc:
            _fail(str(exc))
    spec = sw.SweepSpec(t_cmd0, dt2, dt1, dt, n_panels, base_d.get("body", {}).get("chord",
                                                                                 0.612), base_d)
    if paper:
        cases = sw.paper_cases()
    else:  # random first-command times within +-0.6 Delta_T2 of --t-cmd0
        lo = max(dt2, t_cmd0 - 0.6 * dt2)
        cases = sw.random_cases(random, seed, max_deg=max_deg,
                                t_cmd0=(lo, t_cmd0 + 0.6 * dt2))
    try:  # validate one case file before starting
        from .config import ConfigError, parse_case

        parse_case(sw.case_dict(spec, cases[0]), "sweep case")
    except ConfigError as exc:
        _fail(str(exc))
    _check_writable(output / "x")
    from . import __version__

    prov = {"command": "biofoil sweep " + ("--paper" if paper else f"--random {random} "
                                             f"--seed {seed}"), "biofoil_version": __version__}
    try:
        res = _with_sweep_progress(
            lambda cb: sw.run_sweep(cases, spec, output, workers, scheduler, cb, prov), quiet)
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
    typer.echo(json.dumps(res) if quiet else f"sweep: {json.dumps(res)}; table in "
               f"{output / 'cases.csv'}, {output / 'cases.nc'}")
    if res["failed"]:
        raise typer.Exit(3)


def _with_sweep_progress(fn, quiet: bool):
    if quiet or not sys.stderr.isatty():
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
                                               help="Network file (default: shipped)"),
             json_out: bool = typer.Option(False, "--json", help="Print summary.json"),
             quiet: bool = typer.Option(False, "--quiet", "-q")):
    """Navigate the vehicle through the waypoints with the network controller."""
    import warnings

    from .config import ConfigError, NavCase, load_case
    from .navigation import PaperController, Path2D, PathError
    from .network import ModelError, load, load_shipped

    try:
        case = load_case(case_file)
        if not isinstance(case, NavCase):
            raise ConfigError(f"{case_file}: waypoints: a navigation case needs [waypoints]")
        path = Path2D(case.waypoints.points)
        mpath = model or (Path(case.navigation.model) if case.navigation.model else None)
        if mpath is not None and not mpath.is_absolute() and model is None:
            mpath = case_file.parent / mpath
        net = load(mpath) if mpath is not None else load_shipped()
    except (ConfigError, PathError, ModelError) as exc:
        _fail(str(exc))
    _check_writable(output / "x")
    nav = case.navigation
    from .io import record_dataset, write_atomic_netcdf
    from .navigation import navigate as run_nav
    from .plotting import navigation_plots
    from .simulation import SimulationDiverged

    case.output.snapshot_times = [0.0]  # the start; navigate() adds the end
    ctrl = PaperController(net, nav.lookahead_s, case.body.chord)
    status, message = "completed", ""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            res = _with_progress(lambda cb: run_nav(case, path, ctrl, nav.sampling_s,
                                                    nav.lookahead_s, nav.max_time_s,
                                                    (lambda f: cb(int(1000 * f), 1000))
                                                    if cb else None),
                                 quiet, f"navigate {case_file.name}")
        except SimulationDiverged as exc:
            _fail(str(exc), 3)
    for w in caught:
        typer.echo(f"warning: {w.message}", err=True)
    rec = res.record
    output.mkdir(parents=True, exist_ok=True)
    summ = {**res.summary(case.body.chord), "controller": nav.controller,
            "sampling_s": nav.sampling_s, "lookahead_s": nav.lookahead_s}
    write_atomic_netcdf(record_dataset(rec, case.model_dump(mode="json"), status, message),
                        output / "trajectory.nc")
    navigation_plots(res, case, output, title=case_file.stem)
    (output / "summary.json").write_text(json.dumps(summ, indent=1))
    if json_out:
        typer.echo(json.dumps(summ))
    elif not quiet:
        typer.echo(f"navigation: rms error {summ['rms_error_c']:.4f} c, max "
                   f"{summ['max_error_c']:.4f} c, completed {summ['completed']}; wrote "
                   f"{output}")


@app.command()
def train(table: Path = typer.Argument(..., help="Sweep directory (or its cases.csv)"),
          output: Path = typer.Option(..., "-o", "--output", help="Model file (JSON)"),
          seed: int = typer.Option(0, "--seed"),
          json_out: bool = typer.Option(False, "--json", help="Print the training report"),
          quiet: bool = typer.Option(False, "--quiet", "-q")):
    """Train the paper's controller network on a sweep table (mirror-augmented)."""
    from .network import ModelError
    from .network import train as fit_network

    _check_writable(output)
    try:
        net, rep = fit_network(table, seed=seed)
    except ModelError as exc:
        _fail(str(exc))
    net.save(output)
    if json_out:
        typer.echo(json.dumps(rep, indent=1))
    elif not quiet:
        h = rep["chosen_held_out"]
        typer.echo(f"trained {rep['chosen_hidden']} on {rep['training_rows']} rows: held-out "
                   f"rms {h['rms_deg']:.3f} deg, max {h['max_abs_deg']:.3f} deg; all data "
                   f"sse fraction {rep['all_data']['sse_fraction']:.2e}; wrote {output}")


def _floats(text: str, name: str) -> list[float]:
    try:
        vals = [float(v) for v in text.replace(" ", "").split(",") if v]
    except ValueError:
        _fail(f"{name}: expected comma-separated numbers, got {text!r}")
    if not vals or any(not v > 0 for v in vals):
        _fail(f"{name}: values must be positive, got {text!r}")
    return vals


@app.command()
def errormap(output: Path = typer.Option(..., "-o", "--output", help="Output directory"),
             radii: str = typer.Option("2,4,8,16,32", "--radii", help="R/c values"),
             speeds: str = typer.Option("1.2,1.7,2.2", "--speeds", help="V/c values [1/s]"),
             length_c: float = typer.Option(20.0, "--length-c", help="Arc length / c"),
             controllers: str = typer.Option("paper-nn", "--controllers"),
             model: Path | None = typer.Option(None, "--model"),
             workers: int | None = typer.Option(None, "--workers"),
             scheduler: str | None = typer.Option(None, "--scheduler"),
             dt: float = typer.Option(0.0025, "--dt"),
             quiet: bool = typer.Option(False, "--quiet", "-q")):
    """The navigation error study (paper Fig. 11): arcs of several radii and speeds."""
    from . import errormap as em

    rs, vs = _floats(radii, "--radii"), _floats(speeds, "--speeds")
    ctrls = [c for c in controllers.split(",") if c]
    for c in ctrls:
        if c != "paper-nn":
            _fail(f"--controllers: unknown controller {c!r} (available: paper-nn)")
    if not length_c > 0 or not dt > 0:
        _fail("--length-c and --dt must be positive")
    if model is not None:
        from .network import ModelError, load

        try:
            load(model)
        except ModelError as exc:
            _fail(str(exc))
    _check_writable(output / "x")
    runs = [em.ArcRun(r, v, c, length_c=length_c, dt=dt) for c in ctrls for r in rs for v in vs]
    rows = _with_sweep_progress(
        lambda cb: em.run_errormap(runs, output, workers, scheduler,
                                   str(model) if model else None, cb), quiet)
    from .plotting import errormap_plots

    errormap_plots(rows, output)
    if not quiet:
        for r in rows:
            typer.echo(f"{r['controller']} R/c={r['radius_c']:g} V/c={r['speed_c']:g}: rms "
                       f"{r['rms_error_c']:.4f} c, max {r['max_error_c']:.4f} c, "
                       f"completed {r['completed']}")
        typer.echo(f"wrote {output / 'errormap.csv'}")


@app.command()
def demo(output: Path = typer.Option(Path("biofoil-demo"), "-o", "--output",
                                     help="Output directory"),
         quick: bool = typer.Option(False, "--quick", help="A short path (smoke test)"),
         quiet: bool = typer.Option(False, "--quiet", "-q")):
    """The main job: validation summary, square navigation, figures, GIF, index.html."""
    _check_writable(output / "x")
    from .demo import run_demo

    if quiet or not sys.stderr.isatty():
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
    typer.echo(f"validation passed: {res['validation_passed']}; navigation rms error "
               f"{nav['rms_error_c']:.4f} c, max {nav['max_error_c']:.4f} c")
    typer.echo(f"open {output / 'index.html'} (figures, animation.gif, navigation.nc, "
               "summary.json are beside it)")


def main() -> None:
    """Console-script entry point."""
    app()


if __name__ == "__main__":  # pragma: no cover
    main()
