"""`biofoil ...`: parse -> config -> call the library -> write outputs.

Bad input: one line on stderr naming the key or file, exit code 2, no traceback. A run that
diverges: one line with the step, the time and the cause, exit code 3, and the partial record
is still written. What every command shares (output levels, the error line, output checks,
progress) is in cli_output; the option checks are options.py's models.
"""

from __future__ import annotations

import json
from pathlib import Path

import typer

from .. import __version__
from ..io import json_text
from .cli_flow import benchmark_app
from .cli_output import (
    MAX_PANELS_HELP,
    MAX_STEPS_HELP,
    Out,
    check_writable,
    command,
    cost_warning,
    fail,
    interrupted,
    run_app,
    write,
)
from .cli_output import setup as _setup  # noqa: F401 (tests route warnings through cli._setup)
from .cli_paper import paper
from .cli_pipeline import errormap, navigate, sweep, train, train_forward, tune
from .cli_rl import rl_train
from .cli_swim import swimmap

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="2-D unsteady panel method for a biomimetic underwater vehicle.")


def _version(value: bool):
    if value:
        typer.echo(f"biofoil {__version__}")
        raise typer.Exit(0)


@app.callback()
def _main(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                       help="Print the version and exit.")):
    """biofoil command line."""


@command
def run(out: Out, case_file: Path = typer.Argument(..., help="TOML case file"),
        output: Path = typer.Option(..., "-o", "--output", help="NetCDF file to write"),
        json_out: bool = typer.Option(False, "--json", help="Print a one-object summary"),
        max_steps: int | None = typer.Option(None, "--max-steps", help=MAX_STEPS_HELP),
        max_panels: int | None = typer.Option(None, "--max-panels", help=MAX_PANELS_HELP)):
    """Run a case file and write its NetCDF time history."""
    from ..config import ConfigError, FreeCase, NavCase, load_case
    from ..io import record_sheet, summary, write_atomic_netcdf
    from ..options import check_cost, limit
    from ..sim.freeswim import make_vehicle, run_free
    from ..sim.simulation import SimulationDiverged, SimulationInterrupted, make_flow, run_case

    try:
        case = load_case(case_file)
        if isinstance(case, NavCase):
            raise ConfigError(f"{case_file}: waypoints: a navigation case; fly it with "
                              f"`biofoil navigate {case_file} -o DIR`")
        free = isinstance(case, FreeCase)
        est = check_cost(case, case_file, round(case.solver.t_end / case.solver.dt),
                         "solver.t_end / solver.dt", limit(max_steps, "--max-steps"),
                         limit(max_panels, "--max-panels"))  # before the body's matrices
        flow = make_vehicle(case) if free else make_flow(case)  # geometry errors surface now
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    check_writable(output, inputs=(case_file,))
    cost_warning(out, est, case_file)
    sv = case.solver
    out.detail(f"{case_file}: {'free-swimming vehicle' if free else 'prescribed motion'}, "
               f"{case.body.n_panels} panels, dt = {sv.dt:g} s, t_end = {sv.t_end:g} s "
               f"({round(sv.t_end / sv.dt)} steps)")
    out.config(case.model_dump(mode="json"))
    status, message, code, stop = "completed", "", 0, None
    t_sim = out.elapsed()
    try:
        rec = out.progress(lambda cb: run_free(case, progress=cb) if free else
                           run_case(case, progress=cb, flow=flow), f"run {case_file.name}")
    except SimulationDiverged as exc:
        rec, status, message, code = exc.record, "diverged", str(exc), 3
    except SimulationInterrupted as exc:  # Ctrl-C or SIGTERM: keep what was computed
        rec, status, message, stop = exc.record, "interrupted", str(exc), exc
    t_sim = out.elapsed() - t_sim
    write_atomic_netcdf(record_sheet(rec, case.model_dump(mode="json"), status, message),
                        output)
    summ = summary(rec, status, message)
    out.detail(f"{status}: {summ['steps_recorded']} recorded steps in {t_sim:.2f} s wall")
    out.detail(f"summary: {json.dumps(summ)}")
    out.wrote(output)
    out.result(json_out, {**summ, "output": str(output)}, f"wrote {output}")
    if stop is not None:
        interrupted(stop, f"partial results written to {output}")
    if code:
        fail(f"{message} (partial results written to {output})", code)


@command
def validate(out: Out, names: list[str] | None = typer.Argument(  # noqa: UP007 (typer needs it)
                 None, help="Cases to run (default: all but the long studies impulse, "
                 "freeswim, swim, flow)"),
             json_out: bool = typer.Option(False, "--json", help="Print the report as JSON"),
             plots: Path | None = typer.Option(None, "--plots",  # noqa: UP007
                                                  help="Write figures and tables here"),
             quick: bool = typer.Option(False, "--quick", help="Reduced resolution")):
    """Run the named validation cases against their independent references."""
    from ..studies.validation.cases import CASES, EXTRA, run_validation

    for n in names or []:
        if n not in CASES + EXTRA:
            fail(f"unknown validation case {n!r}; choose from {', '.join(CASES + EXTRA)}")
    if plots is not None:
        check_writable(plots, directory=True)
    out.detail(f"cases: {', '.join(names or CASES)}; {'quick' if quick else 'full'} resolution")
    last = [out.elapsed()]

    def prog(name):
        if out.verbose:
            out.detail(f"ran {name} in {out.elapsed() - last[0]:.1f} s")
            last[0] = out.elapsed()
        elif not out.quiet and not json_out:
            typer.echo(f"  ran {name}", err=True)

    results = run_validation(list(names) if names else None, quick=quick, progress=prog)
    from ..flow.singularities import resolve_backend

    report = {"biofoil_version": __version__, "backend": resolve_backend(), "quick": quick,
              "passed": all(r.passed for r in results),
              "cases": [r.to_dict() for r in results]}
    if plots is not None:
        from .plotting import validation_plots

        plots.mkdir(parents=True, exist_ok=True)
        files = validation_plots(results, plots)
        out.wrote(*files, write(plots / "validation.json", json_text(report, indent=2)))
    if json_out:
        typer.echo(json_text(report, indent=2))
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


@command
def plot(out: Out, netcdf: Path = typer.Argument(..., help="NetCDF written by `biofoil run`"),
         output: Path | None = typer.Option(None, "-o", "--output",
                                               help="PNG to write (default: beside the file)"),
         field: bool = typer.Option(False, "--field", help="draw the velocity field ([output] "
                                    "field_grid): speed, streamlines, body, wake, ambient "
                                    "vortices, a panel per snapshot (default PNG: "
                                    "<file>_field.png)")):
    """Draw the trajectory with body outlines and the shed wake (paper Figs. 3 and 8), or
    with --field the velocity field at the snapshot times (docs/flow.md)."""
    if not netcdf.exists():
        fail(f"{netcdf}: file not found")
    if not netcdf.is_file():
        fail(f"{netcdf}: not a file")
    png = output or (netcdf.with_name(netcdf.stem + "_field.png") if field
                     else netcdf.with_suffix(".png"))
    check_writable(png, inputs=(netcdf,))
    try:  # a biofoil run file? (checked before anything is written)
        import xarray as xr

        with xr.open_dataset(netcdf, engine="h5netcdf") as ds:
            missing = [v for v in ("time", "x", "y", "theta") if v not in ds.variables]
            if missing:
                fail(f"{netcdf}: not a `biofoil run` NetCDF file (no variable {missing[0]!r})")
            out.detail(f"{netcdf}: {ds.sizes.get('time', 0)} time steps, status "
                       f"{ds.attrs.get('status', '?')!r}, {ds.sizes.get('snapshot', 0)} "
                       f"snapshots, {ds.sizes.get('vortex', 0)} wake vortices at the end, "
                       f"{'free-swimming' if 'theta_te' in ds else 'prescribed motion'}")
            if field and ds.sizes.get("field_time", 0) == 0:
                fail(f"{netcdf}: no velocity field (field_u, field_v) in the file: run the "
                     "case with [output] field_grid")
    except (OSError, ValueError, KeyError, TypeError) as exc:
        fail(f"{netcdf}: not a readable NetCDF file ({exc.__class__.__name__}: {exc})")
    from ..io import is_write_error
    from .plotting import plot_field, plot_run

    try:  # drawn under a temporary name and renamed: never a half-written figure
        (plot_field if field else plot_run)(netcdf, png)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        if is_write_error(exc):
            raise
        fail(f"{netcdf}: cannot plot: {exc.__class__.__name__}: {exc}")
    out.wrote(png)
    out.info(f"wrote {png}")


def _say(out: Out, json_out: bool, what: str):
    """A per-stage progress callback: a --verbose line, else a plain stderr line (not with
    --quiet or --json)."""
    def prog(msg):
        if out.verbose:
            out.detail(f"{what}: {msg}")
        elif not out.quiet and not json_out:
            typer.echo(f"  {what}: {msg}", err=True)

    return prog


@command
def bench(out: Out, json_out: bool = typer.Option(False, "--json", help="Print the figures as "
                                                                       "JSON"),
          quick: bool = typer.Option(False, "--quick", help="Smaller sizes, fewer repeats"),
          output: Path | None = typer.Option(None, "-o", "--output", help="Also write JSON")):
    """Speed benchmarks: wake kernel, step time, reference run, training cases."""
    if output is not None:
        check_writable(output)
    from ..studies.bench import run_bench, verdicts

    say = _say(out, json_out, "bench")
    res = run_bench(quick=quick, progress=say)
    try:                                   # [rl] 4: the environment's figures (apps.gym_bench)
        import gymnasium  # noqa: F401
    except ImportError:
        res["env_throughput"] = "not measured: gymnasium (the [rl] extra) is not installed"
    else:
        from .gym_bench import env_throughput

        say("environment throughput: one env quiet and with a busy core, the vector env")
        res["env_throughput"] = env = env_throughput(20 if quick else 40)
        res["vs_targets"]["env_actions_per_s"] = env["single"]["actions_per_s"]
        res["vs_targets"]["env_busy_over_quiet"] = env["busy_ratio"]
    res["verdicts"] = verdicts(res["vs_targets"], res["targets"])
    prof = res.get("fused", {}).get("step_profile")
    if prof:  # what stands in the way of the step's targets, largest part first
        res["in_the_way"] = sorted(({"part": k, "share": v, "us_per_step":
                                     prof["parts_us_per_step"][k]}
                                    for k, v in prof["shares"].items()),
                                   key=lambda r: -r["share"])
    for k, v in res.items():  # every measured figure, not only those against the targets
        if k not in ("vs_targets", "targets", "verdicts"):
            out.detail(f"{k}: {json.dumps(v)}")
    text = json_text(res, indent=2)
    if output is not None:
        out.wrote(write(output, text))
    if json_out:
        typer.echo(text)
    else:
        for k, v in res["vs_targets"].items():
            if k == "note":
                continue
            vd = res["verdicts"].get(k)
            line = f"{k}: " + (f"{v:.4g}" if isinstance(v, int | float) else str(v))
            if vd:
                line += (f" (target {vd['bound']} {vd['target']:g}: "
                         + ("not measured)" if vd["met"] is None else "met)" if vd["met"]
                            else f"{vd['factor_off']:.2f} x off)"))
            typer.echo(line)
        for r in res.get("in_the_way", [])[:4]:
            typer.echo(f"in the way (training case): {r['part']} {100 * r['share']:.0f} %, "
                       f"{r['us_per_step']:.0f} us a step")


@command
def demo(out: Out, output: Path = typer.Option(Path("biofoil-demo"), "-o", "--output",
                                               help="Output directory"),
         quick: bool = typer.Option(False, "--quick", help="A short path (smoke test)")):
    """The main job: validation summary, square navigation, figures, GIF, index.html."""
    import sys

    from ..io import directory_lock
    from .demo import run_demo

    check_writable(output, directory=True)
    last = [None]

    def prog(msg, frac):  # --verbose: a line at each stage and every tenth of the navigation
        key = (msg, int(10 * frac)) if out.verbose else int(100 * frac)
        if out.quiet or key == last[0] or not (out.verbose or key % 10 == 0):
            return
        last[0] = key
        if out.verbose:
            out.detail(f"demo: {msg} ({100 * frac:.0f} %)")
        else:
            typer.echo(f"  demo: {msg} ({key} %)", err=True)

    with directory_lock(output, "biofoil demo"):  # one run at a time writes there
        if out.verbose or out.quiet or not sys.stderr.isatty():
            res = run_demo(output, prog, quick)
        else:
            from rich.progress import BarColumn, Progress, TimeElapsedColumn

            with Progress("[progress.description]{task.description}", BarColumn(),
                          TimeElapsedColumn()) as p:
                task = p.add_task("demo", total=1.0)
                res = run_demo(output, lambda m, f: p.update(task, completed=f,
                                                             description=m), quick)
    nav = res["navigation"]
    out.wrote(output)
    out.info(f"validation passed: {res['validation_passed']}; navigation rms error "
             f"{nav['rms_error_c']:.4f} c, max {nav['max_error_c']:.4f} c")
    out.info(f"open {output / 'index.html'} (figures, animation.gif, navigation.nc, "
             "summary.json are beside it)")


for _cmd in (run, validate, plot, bench, sweep, navigate, train, train_forward, tune, errormap,
             demo, paper, swimmap):
    app.command()(_cmd)
app.command("rl-train")(rl_train)  # apps.cli_rl (the [rl] extra)
app.add_typer(benchmark_app, name="benchmark")  # `biofoil benchmark street` (cli_flow)


def main(argv: list[str] | None = None) -> None:
    """Console-script entry point: :func:`run_app` on ``argv`` (default: sys.argv[1:]).

    The interpreter's exit ends with a cyclic garbage collection over every object, numba's
    type system's included: 0.37 s of a one-step ``run``'s 1.8 s (issue [rl] 3). The process
    ends there, so the objects alive at exit are frozen first (:func:`gc.freeze`, an exit
    handler registered before the command runs, so it runs after every handler the command
    registers): that collection skips them, refcounting still releases them, and every file
    the package writes is closed (and renamed into place) by its own ``with`` block before.
    Only an object in a reference cycle whose ``__del__`` would still have work to do is
    left unfinalized; the package leaves none."""
    import atexit
    import gc

    atexit.unregister(gc.freeze)  # once, however often main runs in one process (tests)
    atexit.register(gc.freeze)
    run_app(app, argv)


if __name__ == "__main__":  # pragma: no cover
    main()
