"""`biofoil paper -o DIR`: re-run the paper's figures on its settings and write DIR/index.html
(each figure beside the paper's stated numbers and ours) and DIR/paper.json (registered on
the app by apps/cli.py)."""

from __future__ import annotations

from pathlib import Path

import typer

from ..io import json_text
from .cli_output import Out, check_writable, command, fail, interrupted, write, write_failed


@command
def paper(out: Out, output: Path = typer.Option(..., "-o", "--output", help="Output directory"),
          quick: bool = typer.Option(False, "--quick",
                                     help="Reduced runs (quick resolution, a 27-schedule sweep, "
                                          "one short arc, short navigation runs): a smoke test, "
                                          "not the paper's numbers"),
          workers: int | None = typer.Option(None, "--workers",
                                             help="Local processes (default: all cores; 0 = "
                                                  "serial in this process)"),
          json_out: bool = typer.Option(False, "--json", help="Print paper.json")):
    """The paper regenerated: Figs. 4, 5, 8, 9, 11 and 12-14 and the network fit on the
    paper's settings (40 panels, dt 0.0025 s, linear ramps, the shipped network), resumable."""
    from .. import __version__
    from ..io import directory_lock
    from ..studies import paper as pp
    from ..studies import paper_claims as pc

    if workers is not None and workers < 0:
        fail(f"--workers: must be >= 0 (got {workers})")
    check_writable(output, directory=True)
    f = pp.folders(output, quick)
    runs = pp.figure_runs(quick)
    out.detail(f"{len(runs)} figure runs, {len(pp.arc_runs(quick))} error-study arcs, "
               f"{len(pp.sweep_cases(quick))} sweep schedules; settings {pp.SETTINGS}; "
               f"{'quick' if quick else 'full'}; results under {output}")
    reused = pp.reusable(output, quick) if output.is_dir() else {}
    if any(reused.values()):
        out.info(f"reusing finished results in {output}: {reused}")
    stop = None
    images: dict = {}
    try:
        with directory_lock(output, "biofoil paper"):
            try:
                recs = out.progress(lambda cb: pp.run_figures(output, quick, workers, cb),
                                    "paper: Figs. 4, 5, 8, 12-14", every_case=True)
                for r, rec in zip(runs, recs, strict=True):
                    if rec is None:
                        out.warn(f"{r.run_id}: failed; see {f['figures'] / r.run_id}.json")
                out.progress(lambda cb: pp.run_training_sweep(output, quick, workers, cb),
                             "paper: Fig. 9 sweep", every_case=True)
                rows = out.progress(lambda cb: pp.run_error_study(output, quick, workers, cb),
                                    "paper: Fig. 11 arcs", every_case=True)
            except KeyboardInterrupt as exc:  # what finished is on disk; tabulate it
                stop = exc
            table = pc.entries(output, quick)
            write(output / "paper.json", json_text(table, indent=1))
            if stop is None:
                images = figures(output, quick, rows)
                from .paper_page import write_index

                write_index(output, table, images,
                            {"quick": quick, "settings": pp.SETTINGS, "version": __version__,
                             "wall_s": out.elapsed(), "reused": reused})
    except KeyboardInterrupt as exc:  # while tabulating or drawing: the results are on disk
        stop = exc
    except OSError as exc:  # a full disk: one line, what finished is kept
        write_failed(exc, f"finished figures are kept in {output}; free some space and re-run "
                          "the same command to resume")
    if stop is not None:
        interrupted(stop, f"finished figures are kept in {output} (paper.json holds their "
                          "rows); re-run the same command to resume")
    out.wrote(output)
    if json_out:
        typer.echo(json_text(table, indent=1))
    else:
        for e in table:
            m = "not run" if e["measured"] is None else f"{e['measured']:.4g}"
            tag = "" if e["agrees"] is None else " (agrees)" if e["agrees"] else " (DIFFERS)"
            out.info(f"{e['figure']}: {e['quantity']}: paper {e['paper']}, ours {m} "
                     f"{e['units']}{tag}")
        out.info(f"wrote {output / 'index.html'} and {output / 'paper.json'}")
    missing = [e for e in table if e["measured"] is None]
    if missing:
        fail(f"{len(missing)} of {len(table)} rows have no result (first: {missing[0]['figure']}"
             f" {missing[0]['quantity']}); the others are written to {output}", 3)


def figures(output: Path, quick: bool, rows: list[dict]) -> dict:
    """Every figure's images (figure name -> files)."""
    from ..studies import paper as pp
    from .paper_page import flow_figures, navigation_figures, study_figures

    f = pp.folders(output, quick)
    runs = pp.figure_runs(quick)
    recs = {r.run_id: pp.read_figure(f["figures"], r) for r in runs}
    nav: dict[str, list] = {}
    for r in runs:
        if r.case:
            nav.setdefault(r.figure, []).append(recs[r.run_id])
    return {**flow_figures({r.figure: recs[r.run_id] for r in runs if not r.case}, output),
            **navigation_figures(nav, output), **study_figures(f["sweep"], f["errormap"], rows)}
