"""`biofoil paper`: the paper's figures re-run (here --quick, about 30 s on 2 cores), the
table beside the paper's words, the page, resuming, and bad output refused."""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest

from biofoil.studies import batch, errormap, paper
from biofoil.studies import paper_claims as pc

ROOT = Path(__file__).resolve().parents[1]
PAPER_TEXT = Path("/work/shared/paper/000_1ac5a8c5c506ab00.txt")
FIGURES = {"Fig. 4", "Fig. 5", "Fig. 8", "Fig. 9", "network", "Fig. 11a", "Fig. 12",
           "Fig. 13", "Fig. 14", "Figs. 12-14"}


def biofoil(*args):
    return subprocess.run([sys.executable, "-m", "biofoil", *map(str, args)],
                          capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper") / "out"
    t0 = time.perf_counter()
    p = biofoil("paper", "--quick", "-o", out)
    return out, p, time.perf_counter() - t0


def test_quick_writes_every_figure_with_finite_numbers(quick):
    out, p, _ = quick
    assert p.returncode == 0, p.stderr
    table = json.loads((out / "paper.json").read_text())
    assert isinstance(table, list) and {e["figure"] for e in table} >= FIGURES
    for e in table:
        assert {"figure", "quantity", "paper", "measured", "units", "quote", "note"} <= set(e)
        assert isinstance(e["measured"], float) and math.isfinite(e["measured"]), e
    rows = {(e["figure"], e["quantity"]): e for e in table}
    # the numbers the paper states are there as numbers
    assert rows[("Fig. 11a", "rms error, R/c 16, V/c 1.2")]["paper"] == 0.037
    assert rows[("Fig. 11a", "max error, R/c 16, V/c 1.2")]["paper"] == 0.06
    assert rows[("network", "sum-squared error / sum-squared deviation of the targets")][
        "paper"] == 0.005
    assert rows[("Fig. 9", "mean Delta x bar (Eq. 10a)")]["paper"] == -1.0
    # the physics the paper describes, measured: Fig. 8's transient goes the other way first
    f8 = [e for e in table if e["figure"] == "Fig. 8"]
    assert f8[0]["measured"] < 0 < f8[1]["measured"] and all(e["agrees"] for e in f8)
    # the cylinder matches its exact solution and the tail stays within the paper's limits
    assert all(e["agrees"] for e in table if e["figure"] in ("Fig. 4", "Figs. 12-14"))
    assert "paper.json" in p.stdout and "Fig. 11a" in p.stdout


def test_page_shows_each_figure_beside_the_paper(quick):
    out, _, _ = quick
    page = (out / "index.html").read_text()
    refs = re.findall(r'(?:src|href)="([^"]+)"', page)
    assert all((out / r).is_file() for r in refs), refs
    for f in ("fig4.png", "fig5.png", "fig8.png", "fig9_domain.png", "error_trace_R16_V1.2",
              "fig12.png", "fig13.png", "fig14.png"):
        assert f in page, f
    for fig in FIGURES:
        assert f"<h2>{fig}:" in page
    assert "Quick mode" in page and "3.7%" in page and "better than 1 deg" in page


def test_rerun_reuses_what_finished(quick):
    out, _, first_s = quick
    recs = sorted((out / "figures-quick").glob("*.json"))
    stamps = {f: f.stat().st_mtime_ns for f in recs}
    before = json.loads((out / "paper.json").read_text())
    t0 = time.perf_counter()
    p = biofoil("paper", "--quick", "-o", out)
    again_s = time.perf_counter() - t0
    assert p.returncode == 0, p.stderr
    assert "reusing finished results" in p.stdout
    assert "'figures': 7" in p.stdout and "'errormap': 1" in p.stdout
    assert {f: f.stat().st_mtime_ns for f in recs} == stamps  # nothing was run again
    after = json.loads((out / "paper.json").read_text())
    assert [e["measured"] for e in after] == [e["measured"] for e in before]
    assert again_s < 0.6 * first_s


def test_a_record_from_other_inputs_is_stale(tmp_path):
    run = paper.FigureRun("fig8", quick=True)
    rec = {"format": paper.FORMAT, "run_id": run.run_id, "key": paper.run_key(run),
           "status": "ok", "min_y_mid_c": -0.1}
    batch.write_record(tmp_path / f"{run.run_id}.json", json.loads(json.dumps(rec)))
    assert paper.read_figure(tmp_path, run) is not None
    rec["key"]["biofoil_version"] = "0.0.0-other"
    batch.write_record(tmp_path / f"{run.run_id}.json", rec)
    assert paper.read_figure(tmp_path, run) is None
    other = paper.FigureRun("fig12", True, "case1_random", 1.0, 0.25, 2.5)
    assert paper.run_key(other)["controller_sha256"] == errormap.controller_fingerprint(
        "paper-nn")


def test_a_record_from_other_code_is_stale(tmp_path, monkeypatch):
    """The key carries the physics and control code's fingerprint (batch.code_fingerprint):
    a changed law flies the figure again instead of reusing its record."""
    run = paper.FigureRun("fig8", quick=True)
    rec = {"format": paper.FORMAT, "run_id": run.run_id, "key": paper.run_key(run),
           "status": "ok", "min_y_mid_c": -0.1}
    batch.write_record(tmp_path / f"{run.run_id}.json", json.loads(json.dumps(rec)))
    assert paper.read_figure(tmp_path, run) is not None
    monkeypatch.setattr(batch, "code_fingerprint", lambda: "0" * 64)
    assert paper.read_figure(tmp_path, run) is None


def test_bad_output_and_workers_refused(tmp_path):
    blocker = tmp_path / "blocker"
    blocker.write_text("x")
    for args, needle in ((("-o", blocker), "exists and is not a directory"),
                         (("-o", blocker / "sub"), "blocker"),
                         (("-o", tmp_path / "w", "--workers", "-1"), "--workers")):
        p = biofoil("paper", "--quick", *args)
        assert p.returncode == 2, p.stderr
        assert p.stderr.startswith("error:") and needle in p.stderr
        assert len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr
    assert not (tmp_path / "w").exists()


def test_runs_use_the_example_cases_and_the_paper_settings():
    """The navigation runs fly the example files' waypoints (errormap.PAPER_CASES), with the
    paper's 40 panels, dt, linear ramps and Fig. 12's speed and sampling variants."""
    for name, pcase in errormap.PAPER_CASES.items():
        t = tomllib.loads((ROOT / "examples" / f"{name}.toml").read_text())
        assert t["waypoints"]["points"] == pcase["points"], name
    assert paper.SETTINGS["n_panels"] == 40 and paper.SETTINGS["dt_s"] == 0.0025
    assert paper.SETTINGS["ramp"] == "linear"
    v = {(s, ts) for _, s, ts in paper.NAV_VARIANTS["fig12"]}
    assert {(1.5, 0.25), (1.0, 1.0), (0.5, 0.25)} <= v
    full = paper.arc_runs()
    assert len(full) == 15 and all(r.length_c == 20 and r.dt == 0.0025 for r in full)


def _norm(text: str) -> str:
    text = text.replace("\\pm", "pm").replace("±", "pm").replace("\\text", "")
    return re.sub(r"[^a-z0-9]", "", text.lower())


@pytest.mark.skipif(not PAPER_TEXT.is_file(), reason="the paper's text is not here")
def test_quotes_are_the_papers_words():
    text = _norm(PAPER_TEXT.read_text())
    quotes = [v for k, v in vars(pc).items() if k.startswith("Q_")]
    assert len(quotes) >= 12
    for q in quotes:
        for part in q.split("..."):
            assert _norm(part) in text, part


def test_ctrl_c_keeps_what_finished(tmp_path):
    """Ctrl-C once the sweep has started: exit 130, the figure records are kept and
    paper.json holds their rows (the unfinished ones null)."""
    import signal

    out = tmp_path / "out"
    p = subprocess.Popen([sys.executable, "-m", "biofoil", "paper", "--quick", "-o", str(out)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.perf_counter()
    while not (out / "sweep-quick" / "sweep.json").exists() and p.poll() is None:
        assert time.perf_counter() - t0 < 300
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err
    assert "re-run the same command to resume" in err
    table = json.loads((out / "paper.json").read_text())
    done = [e for e in table if e["measured"] is not None]
    assert {e["figure"] for e in done} >= {"Fig. 4", "Fig. 8", "Fig. 12"}
    assert any(e["measured"] is None for e in table)
