"""`biofoil benchmark street -o DIR`: the point-to-point benchmark through a von Karman street
(studies.street; docs/flow.md "Navigating through a vortex street"), the `benchmark` command
group registered on the app by apps/cli.py."""

from __future__ import annotations

from pathlib import Path

import typer

from ..io import json_text
from .cli_output import Out, check_writable, command, fail

benchmark_app = typer.Typer(no_args_is_help=True, add_completion=False,
                            help="Navigation benchmarks in moving water.")


@command
def street(out: Out, output: Path = typer.Option(..., "-o", "--output",
                                                 help="Output directory"),
           controllers: str = typer.Option(
               "naive,los-pid,mpc", "--controllers",
               help="Comma-separated: naive, los-pid, mpc, paper-nn, module:Class"),
           episodes: int = typer.Option(20, "--episodes", help="Episodes per controller (the "
                                        "same episodes for every controller)"),
           seed: int = typer.Option(0, "--seed", help="Seed of the episodes (start, target, "
                                    "street phase; episode i from SeedSequence([seed, i]))"),
           quick: bool = typer.Option(False, "--quick", help="A small configuration (20 "
                                      "panels, dt 5 ms, a 3 c crossing): a smoke test, not "
                                      "the benchmark's numbers"),
           still: bool = typer.Option(False, "--still-water", help="No current (the street "
                                      "alone in water at rest): the harness check"),
           no_street: bool = typer.Option(False, "--no-street", help="No street (the current "
                                          "alone): the control experiment"),
           workers: int | None = typer.Option(None, "--workers",
                                              help="Local processes (default: all cores; 0 = "
                                                   "serial in this process)"),
           scheduler: str | None = typer.Option(None, "--scheduler",
                                                help="Dask scheduler, tcp://HOST:PORT"),
           json_out: bool = typer.Option(False, "--json", help="Print summary.json")):
    """Point-to-point through a von Karman street (after Gunnarson et al. 2021), resumable.

    Start and target on opposite sides of the street; success: within 1 c of the target
    before the time limit. Writes DIR/benchmark.csv, summary.json, summary.md and
    benchmark.png."""
    from concurrent.futures.process import BrokenProcessPool

    from ..io import directory_lock
    from ..studies import batch
    from ..studies import street as sb
    from .cli_swim import study_stopped

    spec, names = sb.check_options(controllers, episodes, seed, quick, workers, scheduler,
                                   current=not still, street=not no_street)
    check_writable(output, directory=True)
    opts = sb.options_record(spec, names, episodes, seed)
    if output.is_dir():
        sb.check_directory(output, opts)       # other options there: exit 2, nothing written
    jobs = sb.plan(spec, names, seed, episodes)
    say = out.detail if json_out else out.info
    n_reused = sb.reusable(jobs, output) if output.is_dir() else 0
    if n_reused:
        say(f"reusing {n_reused} of {len(jobs)} finished episodes in {output}")
    where = (f"Dask at {scheduler}" if scheduler else "this process" if workers == 0
             else "local worker processes")
    out.detail(f"{len(jobs)} episodes ({', '.join(names)} x {episodes}), seed {seed}: {spec}; "
               f"on {where}")
    cmd = (f"biofoil benchmark street --controllers {','.join(names)} --episodes {episodes} "
           f"--seed {seed}" + (" --quick" if quick else "") + (" --still-water" if still
                                                               else "")
           + (" --no-street" if no_street else ""))
    client, locked = None, False
    try:
        client = batch.connect(scheduler)
        with directory_lock(output, "biofoil benchmark street"):
            locked = True
            summ = out.progress(lambda cb: sb.run_benchmark(
                spec, names, episodes, seed, output, workers, client, cb, {"command": cmd}),
                "street episodes", every_case=True)
    except (KeyboardInterrupt, BrokenProcessPool, OSError) as exc:
        study_stopped(exc, output, "episodes", "benchmark.csv", locked)
    except ValueError as exc:  # a scheduler that does not answer
        fail(exc)
    finally:
        if client is not None and client is not scheduler:
            client.close()
    out.wrote(output)
    if json_out:
        typer.echo(json_text(summ, indent=1))
    else:
        for name, r in summ["controllers"].items():
            if not r["episodes"]:
                out.info(f"{name}: no episode flown")
                continue
            lo, hi = r["wilson95"]
            mt = r["mean_time_success_s"]
            out.info(f"{name}: {r['successes']} of {r['episodes']} reached the target "
                     f"({100 * r['success_rate']:.1f} %, Wilson 95 % {100 * lo:.1f}-"
                     f"{100 * hi:.1f} %), mean time {'-' if mt is None else f'{mt:.2f} s'}, "
                     f"median final distance {r['median_final_distance_c']:.2f} c"
                     + (f", {r['diverged']} diverged" if r["diverged"] else ""))
        out.info(f"wrote {output / 'benchmark.csv'}, summary.json, summary.md, benchmark.png")
    if summ["failed"]:  # the finished episodes are kept; a re-run retries the failed ones
        f0 = summ["failed"][0]
        fail(f"{len(summ['failed'])} episode(s) failed (first: {f0['controller']} episode "
             f"{f0['episode']}: {f0['error']}); the others are written to {output}", 3)


benchmark_app.command("street")(street)
