"""The navigation pipeline's commands: sweep -> train / train-forward -> navigate, tune,
errormap (registered on the app by apps/cli.py)."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from ..defaults import PAPER
from ..io import json_text
from .cli_output import (
    MAX_PANELS_HELP,
    MAX_STEPS_HELP,
    Out,
    check_writable,
    command,
    cost_warning,
    fail,
    interrupted,
    write,
    write_failed,
)


@command
def sweep(out: Out,
          output: Path | None = typer.Option(None, "-o", "--output", help="Sweep directory"),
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
          dt: float = typer.Option(PAPER.dt, "--dt", help="Time step [s]"),
          n_panels: int = typer.Option(PAPER.n_panels, "--n-panels",
                                       help="Body panels of every case (even, 8 to 1000)"),
          t_cmd0: float = typer.Option(PAPER.t_cmd0, "--t-cmd0", help="First command time [s]"),
          dt2: float = typer.Option(PAPER.dt2, "--dt2", help="Delta_T2 between commands [s]"),
          dt1: float = typer.Option(PAPER.dt1, "--dt1", help="Delta_T1 look-ahead [s]"),
          max_deg: float = typer.Option(PAPER.max_te_deg, "--max-deg",
                                        help="--random: angle range [deg]")):
    """Training data: simulate deflection schedules, resumable, local pool or Dask."""
    import os
    from concurrent.futures.process import BrokenProcessPool

    from ..io import directory_lock
    from ..options import SweepOptions
    from ..studies import batch
    from ..studies import sweep as sw

    if status_dir is not None:
        return typer.echo(json_text(sw.read_status(status_dir)))
    o = SweepOptions.check(output=output, paper=paper, random=random, seed=seed,
                           max_deg=max_deg, workers=workers, dt=dt, dt2=dt2, dt1=dt1,
                           t_cmd0=t_cmd0, n_panels=n_panels, base=base)
    spec, cases = sw.setup(o)
    check_writable(output, directory=True)
    o.check_resumable()
    out.detail(f"{len(cases)} table rows from {len(sw.plan(cases).canonical)} simulations "
               f"(mirror symmetry); spec {json.dumps(spec.key())}")
    if (output / "sweep.json").exists():
        out.detail(f"resuming {output}: {json.dumps(sw.status(output, cases))}")
    out.detail("runs on " + (f"Dask at {scheduler}" if scheduler else "this process"
                             if workers == 0 else f"{workers or os.cpu_count()} local worker "
                             "processes"))
    kept = (f"finished cases are kept in {output}; free some space and re-run the same "
            "command to resume")
    client, locked = None, False
    try:  # the scheduler answers (within seconds) before the lock creates the directory
        client = batch.connect(scheduler)
        with directory_lock(output, "biofoil sweep"):
            locked = True
            res = out.progress(lambda cb: sw.run_sweep(cases, spec, output, workers, client,
                                                       cb, sw.provenance(o)),
                               "sweep simulations", every_case=True)
            if res["rows"]:
                from .plotting import sweep_plot

                sweep_plot(output)
    except OSError as exc:  # a full disk: one line, what finished is kept
        write_failed(exc, kept if locked else None)
    except BrokenProcessPool:
        fail(f"a sweep worker died; finished cases are kept in {output}; re-run the same "
             "command to resume", 3)
    except KeyboardInterrupt as exc:  # the table of the finished cases is written
        interrupted(exc, f"finished cases are kept in {output} (cases.csv holds them); re-run "
                         "the same command to resume")
    except (ValueError, ImportError) as exc:  # bad or silent scheduler, Dask not installed
        fail(exc)
    finally:
        if client is not None and client is not scheduler:
            client.close()
    if out.verbose:
        for cid, error in sw.failures(output, cases):
            out.detail(f"failed {cid}: {error}")
        out.wrote(*sorted(f for f in output.iterdir() if f.is_file()))
        out.detail(f"{output / 'cases'}: {len(list((output / 'cases').glob('*.json')))} case "
                   "files")
    typer.echo(json_text(res) if out.quiet else f"sweep: {json_text(res)}; table in "
               f"{output / 'cases.csv'}, {output / 'cases.nc'}")
    if res["failed"]:
        raise typer.Exit(3)


@command
def navigate(out: Out, case_file: Path = typer.Argument(..., help="Navigation case file (TOML)"),
             output: Path = typer.Option(..., "-o", "--output", help="Output directory"),
             model: Path | None = typer.Option(None, "--model",
                                               help="The controller's model file (paper-nn: "
                                                    "network, mpc: forward model; default: "
                                                    "shipped)"),
             controller: str | None = typer.Option(
                 None, "--controller", help="paper-nn | los-pid | mpc | module:Class "
                                            "(default: the case's navigation.controller)"),
             json_out: bool = typer.Option(False, "--json", help="Print summary.json"),
             max_steps: int | None = typer.Option(None, "--max-steps", help=MAX_STEPS_HELP),
             max_panels: int | None = typer.Option(None, "--max-panels",
                                                   help=MAX_PANELS_HELP)):
    """Navigate the vehicle through the waypoints with a controller (default: the paper's
    network)."""
    import warnings

    from ..control.navigation import prepare_case
    from ..io import directory_lock, record_sheet, write_atomic_netcdf
    from ..options import check_cost, limit
    from ..sim.simulation import SimulationDiverged, SimulationInterrupted
    from .plotting import navigation_plots

    limit(max_steps, "--max-steps")
    limit(max_panels, "--max-panels")
    nc = prepare_case(case_file, controller, model)
    case, nav, meta = nc.case, nc.case.navigation, nc.meta
    est = check_cost(case, case_file, round(nav.max_time_s / case.solver.dt),
                     "navigation.max_time_s / solver.dt", max_steps, max_panels)
    check_writable(output, directory=True)
    cost_warning(out, est, case_file)
    out.detail(f"{case_file}: {len(case.waypoints.points)} waypoints, path "
               f"{nc.path.length / case.body.chord:.2f} c long; controller {nav.controller}, "
               f"model {nc.model_path or 'shipped'} ({json.dumps(meta.get('hidden'))} hidden, "
               f"training data sha256 {str(meta.get('training_data_sha256', '?'))[:12]})")
    out.config(case.model_dump(mode="json"))
    traj = output / "trajectory.nc"
    with directory_lock(output, "biofoil navigate"):  # one run at a time writes there
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                res = out.progress(nc.run, f"navigate {case_file.name} (path fraction)")
            except (SimulationDiverged, SimulationInterrupted) as exc:  # keep what it computed
                stopped = isinstance(exc, SimulationInterrupted)
                write_atomic_netcdf(record_sheet(exc.record, case.model_dump(mode="json"),
                                                 "interrupted" if stopped else "diverged",
                                                 str(exc)), traj)
                if stopped:
                    interrupted(exc, f"partial trajectory written to {traj}")
                fail(f"{exc} (partial trajectory written to {traj})", 3)
        for w in caught:
            out.warn(w.message)
        for t, cmd in zip(res.t_sample, res.commands_deg, strict=True):
            out.detail(f"t = {t:7.3f} s: command theta_TE -> {cmd:+7.2f} deg")
        summ = nc.summary(res)
        write_atomic_netcdf(record_sheet(res.record, case.model_dump(mode="json"),
                                         "completed", ""), traj)
        navigation_plots(res, case, output, title=case_file.stem)
        write(output / "summary.json", json_text(summ, indent=1))
    out.detail(f"simulated {summ['duration_s']:.2f} s, {summ['n_commands']} controller calls")
    out.wrote(output)
    out.result(json_out, summ, f"navigation: rms error {summ['rms_error_c']:.4f} c, max "
               f"{summ['max_error_c']:.4f} c, completed {summ['completed']}; wrote {output}")


@command
def train(out: Out, table: Path = typer.Argument(..., help="Sweep directory (or its cases.csv)"),
          output: Path = typer.Option(..., "-o", "--output", help="Model file (JSON)"),
          seed: int = typer.Option(0, "--seed", help="Seed of the weights and the held-out "
                                                     "split"),
          json_out: bool = typer.Option(False, "--json", help="Print the training report")):
    """Train the paper's controller network on a sweep table (mirror-augmented)."""
    from ..control.network import train as fit_network

    check_writable(output, inputs=(table, table / "cases.csv"))
    out.detail(f"training table {table}, seed {seed}")
    net, rep = fit_network(table, seed=seed)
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
    h = rep["chosen_held_out"]
    out.result(json_out, rep, f"trained {rep['chosen_hidden']} on {rep['training_rows']} rows: "
               f"held-out rms {h['rms_deg']:.3f} deg, max {h['max_abs_deg']:.3f} deg; all data "
               f"sse fraction {rep['all_data']['sse_fraction']:.2e}; wrote {output}", indent=1)


@command
def train_forward(out: Out, sources: list[Path] = typer.Argument(  # noqa: B008 (typer needs it)
                      ..., help="Sweep directories, or one forward-model table (CSV)"),
                  output: Path = typer.Option(..., "-o", "--output",
                                              help="Forward-model file (JSON)"),
                  table_out: Path | None = typer.Option(
                      None, "--table", help="Where the table built from sweep directories "
                                            "goes (default: OUTPUT with .csv)"),
                  seed: int = typer.Option(0, "--seed", help="Seed of the weights and the "
                                                             "held-out split"),
                  json_out: bool = typer.Option(False, "--json", help="Print the report")):
    """Train the MPC's forward model (displacement and heading change over Delta_T2 for a
    candidate command) on sweep data."""
    import math

    from ..control import forward
    from ..control.network import ModelError
    from ..studies.training import build_table

    check_writable(output, inputs=(*sources, table_out))
    if len(sources) == 1 and sources[0].is_file():
        table = sources[0]
    else:
        for d in sources:
            if not (d / "sweep.json").is_file():
                raise ModelError(f"{d}: not a sweep directory (no sweep.json)")
        table = table_out or output.with_suffix(".csv")
        check_writable(table, inputs=(*sources, output))
        n = build_table(sources, table)
        out.detail(f"built {table}: {n} steps from {len(sources)} sweep(s)")
    model, rep = forward.train(table, seed=seed)
    for t in rep["trials"]:
        out.detail(f"hidden {t['hidden']}: held-out mean unexplained variance {t['score']:.2e}")
    model.save(output)
    out.wrote(output)
    h, ch = rep["chosen_held_out"], rep["chained_held_out"]
    out.result(json_out, rep, f"trained {rep['chosen_hidden']} on {rep['training_rows']} rows: "
               f"held-out rms dy_bar {h['dy_bar']['rms']:.4f}, dtheta "
               f"{math.degrees(h['dtheta']['rms']):.3f} deg; 4-step chain position rms "
               f"{ch.get('position_rms_c', float('nan')):.4f} c; wrote {output}", indent=1)


@command
def tune(out: Out, controller: str = typer.Argument(..., help="los-pid | mpc"),
         output: Path = typer.Option(..., "-o", "--output", help="Gains file (JSON)"),
         rounds: int = typer.Option(2, "--rounds", help="Rounds of the coordinate search"),
         workers: int = typer.Option(1, "--workers", help="Paths flown in parallel"),
         start_file: Path | None = typer.Option(
             None, "--start", help="Gains file to start from (default: the class defaults)")):
    """Tune a controller's gains on training paths that exclude the error-map arcs (a
    coordinate search; writes the gains file that biofoil ships as data/<name>.json)."""
    from ..control.controllers import load_gains
    from ..options import TuneOptions
    from ..studies import tuning

    if controller not in tuning.PARAMS:
        fail(f"controller: can tune {', '.join(tuning.PARAMS)} (got {controller!r})")
    TuneOptions.check(rounds=rounds, workers=workers)
    start = load_gains(controller, defaults_only=True)
    if start_file is not None:
        start.update(TuneOptions.check_gains(load_gains(controller, start_file), start_file))
    check_writable(output, inputs=(start_file,))
    out.detail(f"start {start}; training paths {[tp.name for tp in tuning.TRAINING_PATHS]}")
    doc = tuning.tune(controller, start, output, rounds, workers,
                      progress=lambda n, g, sc: out.info(f"evaluation {n}: score {sc:.5f} c "
                                                         f"for {g}"))
    out.wrote(output)
    out.info(f"best score {doc['score']:.5f} c with {doc['gains']}; wrote {output}")


@command
def errormap(out: Out, output: Path = typer.Option(..., "-o", "--output",
                                                   help="Output directory"),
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
             workers: int | None = typer.Option(None, "--workers",
                                                help="Local processes (default: all cores; "
                                                     "0 = serial in this process)"),
             scheduler: str | None = typer.Option(None, "--scheduler",
                                                  help="Dask scheduler, tcp://HOST:PORT"),
             dt: float = typer.Option(PAPER.dt, "--dt", help="Time step [s]")):
    """The navigation error study (paper Fig. 11): arcs of several radii and speeds."""
    from concurrent.futures.process import BrokenProcessPool

    from ..io import directory_lock
    from ..options import ErrormapOptions
    from ..studies import batch
    from ..studies import errormap as em
    from ..studies.comparison import write_comparison
    from .cli_swim import study_stopped
    from .plotting import errormap_plots

    o = ErrormapOptions.check(radii=radii, speeds=speeds, controllers=controllers,
                              length_c=length_c, dt=dt, paper_cases=paper_cases, model=model,
                              forward_model=forward_model, workers=workers, scheduler=scheduler)
    ctrls, runs = o.controllers, em.plan_runs(o)
    check_writable(output, directory=True)
    where = (f"Dask at {scheduler}" if scheduler else "this process" if workers == 0
             else "local worker processes")
    out.detail(f"{len(runs)} runs: controllers {ctrls}, R/c {o.radii}, V/c {o.speeds}, length "
               f"{length_c:g} c, dt {dt:g} s, paper cases {o.paper_cases}; model "
               f"{model or 'shipped'}, forward model {forward_model or 'shipped'}; on {where}")
    n_reused = em.reusable(runs, output, str(model) if model else None,
                           str(forward_model) if forward_model else None)
    if n_reused:
        out.info(f"reusing {n_reused} of {len(runs)} finished runs in {output}")
    client, locked = None, False
    try:  # the scheduler answers (within seconds) before the lock creates the directory
        client = batch.connect(scheduler)
        with directory_lock(output, "biofoil errormap"):
            locked = True
            rows = out.progress(lambda cb: em.run_errormap(
                runs, output, workers, client, str(model) if model else None, cb,
                str(forward_model) if forward_model else None), "errormap runs",
                every_case=True)
            errormap_plots([r for r in rows if "case" not in r], output)
            if len(ctrls) > 1:
                write_comparison(rows, output)
    except (KeyboardInterrupt, BrokenProcessPool, OSError) as exc:
        study_stopped(exc, output, "runs", "errormap.csv", locked)
    except ValueError as exc:  # a scheduler that does not answer
        fail(exc)
    finally:
        if client is not None and client is not scheduler:
            client.close()
    for r in rows:
        where = (r["case"] if "case" in r else f"R/c={r['radius_c']:g} V/c={r['speed_c']:g}")
        out.info(f"{r['controller']} {where}: rms {r['rms_error_c']:.4f} c, max "
                 f"{r['max_error_c']:.4f} c, completed {r['completed']}")
        if r.get("status") != "ok":
            out.detail(f"{r['controller']} {where}: {r.get('status')}: {r.get('error', '')}")
    out.wrote(*sorted(f for f in output.iterdir() if f.is_file()))
    out.info(f"wrote {output / ('comparison.md' if len(ctrls) > 1 else 'errormap.csv')}")
    failed = [r for r in rows if r.get("status") != "ok"]
    if failed:  # the finished runs are kept; a re-run retries only the failed ones
        fail(f"{len(failed)} of {len(rows)} error-map runs failed (first: "
             f"{failed[0].get('error', '')}); the others are written to {output}", 3)
