"""`biofoil benchmark street` (issue [flow] part 6) on its --quick configuration (20 panels,
dt 5 ms, a 3 c crossing): the table, resume, bad options, the naive controller's sign, the
episode generator and the Dask path. docs/flow.md "Navigating through a vortex street" has
the real benchmark."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from biofoil.studies import street as sb
from conftest import invoke

PUBLIC = ["controller", "episode", "success", "time_s", "final_distance_c"]
ARGS = ["--quick", "--episodes", "2", "--controllers", "naive,los-pid", "--seed", "3",
        "--workers", "0"]


def _table(d: Path) -> tuple[list[str], list[dict]]:
    with open(d / "benchmark.csv", newline="") as fh:
        header = next(csv.reader(fh))
    with open(d / "benchmark.csv", newline="") as fh:
        return header, list(csv.DictReader(fh))


def _files(d: Path) -> dict:
    return {p.relative_to(d).as_posix(): (p.stat().st_mtime_ns, p.read_bytes())
            for p in sorted(d.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    d = tmp_path_factory.mktemp("street") / "bench"
    code, out, err = invoke("benchmark", "street", "-o", d, *ARGS, "--json")
    assert code == 0, (out, err)
    return d, json.loads(out)


def test_table_columns_and_rows(quick):
    d, summ = quick
    header, rows = _table(d)
    assert header[:5] == PUBLIC and header == PUBLIC + ["note"]
    assert [(r["controller"], int(r["episode"])) for r in rows] == [
        ("naive", 0), ("naive", 1), ("los-pid", 0), ("los-pid", 1)]
    eps = sb.episodes(sb.StreetSpec(**sb.QUICK), 3, 2)
    for r in rows:
        assert r["success"] in ("True", "False")
        t, dist = float(r["time_s"]), float(r["final_distance_c"])
        ep = eps[int(r["episode"])]
        limit = sb.time_limit(sb.StreetSpec(**sb.QUICK), ep)
        assert 0 < t <= limit + 1e-9 and dist >= 0
        if r["success"] == "False" and "diverged" not in r["note"]:
            assert dist > 1.0       # a failure that did not diverge ended outside 1 c
    for name in ("naive", "los-pid"):
        s = summ["controllers"][name]
        k = sum(r["success"] == "True" for r in rows if r["controller"] == name)
        assert s["episodes"] == 2 and s["successes"] == k
        lo, hi = s["wilson95"]
        assert 0 <= lo <= s["success_rate"] <= hi <= 1
        lost = sum(r["success"] == "False" and "diverged" in r["note"]
                   for r in rows if r["controller"] == name)
        assert s["resolved"] == 2 - lost
    for f in ("summary.json", "summary.md", "benchmark.png", "options.json"):
        assert (d / f).is_file(), f
    assert (d / "benchmark.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert summ["spec"]["current"] is True and summ["flow_speed"] == pytest.approx(1.0)


def test_success_matches_the_track(quick):
    """success <=> the recorded track came within success_c of the target."""
    d, _ = quick
    spec = sb.StreetSpec(**sb.QUICK)
    eps = sb.episodes(spec, 3, 2)
    for p in sorted((d / "episodes").glob("*.json")):
        rec = json.loads(p.read_text())["record"]
        ep = eps[rec["episode"]]
        tr = rec["track"]
        dmin = np.min(np.hypot(np.asarray(tr["x"]) - ep.target[0],
                               np.asarray(tr["y"]) - ep.target[1])) / spec.chord
        assert rec["min_distance_c"] <= dmin + 1e-4 / spec.chord  # a subsample, rounded
        assert rec["success"] == (rec["min_distance_c"] <= spec.success_c)
        if rec["success"]:
            assert rec["time_s"] == rec["arrival_s"] <= rec["duration_s"]


def test_resume_writes_nothing_new(quick):
    d, _ = quick
    before = _files(d)
    code, out, err = invoke("benchmark", "street", "-o", d, *ARGS)
    assert code == 0, err
    assert "reusing 4 of 4 finished episodes" in out
    assert _files(d) == before


def test_other_options_in_the_directory_exit_2(quick):
    d, _ = quick
    before = _files(d)
    for extra in (["--seed", "4"], ["--episodes", "3"]):
        args = [a for a in ARGS]
        i = args.index(extra[0])
        args[i + 1] = extra[1]
        code, out, err = invoke("benchmark", "street", "-o", d, *args)
        assert code == 2 and err.count("\n") == 1 and extra[0] in err and "-o" in err, err
    assert _files(d) == before


@pytest.mark.parametrize("args,needle", [
    (["--controllers", "naive,foo"], "--controllers"),
    (["--controllers", "naive,naive"], "--controllers"),
    (["--controllers", ""], "--controllers"),
    (["--episodes", "0"], "--episodes"),
    (["--seed", "-1"], "--seed"),
    (["--seed", "abc"], "--seed"),
    (["--workers", "-2"], "--workers"),
    (["--scheduler", "nowhere"], "--scheduler"),
    (["--still-water", "--no-street"], "--no-street"),
])
def test_bad_options_exit_2(tmp_path, args, needle):
    d = tmp_path / "out"
    code, out, err = invoke("benchmark", "street", "-o", d, "--quick", *args)
    assert code == 2 and needle in err and err.count("\n") == 1, err
    assert not d.exists()


def _obs(x, heading, target, max_te=0.26):
    from biofoil.control.path import Path2D

    path = Path2D([list(x), list(target)])
    return {"x": np.asarray(x, float), "heading": heading, "path": path,
            "path_length": path.length}


def test_naive_turns_toward_the_target():
    """theta_TE > 0 turns the vehicle clockwise (docs/controllers.md): a target to the left
    of the nose takes a negative command, to the right a positive one, ahead none."""
    from biofoil.control.protocol import ControllerContext, make_controller

    ctrl = make_controller("naive", ControllerContext(max_te=math.radians(15)))
    ctrl.reset()
    east = 0.0
    left = ctrl.act(_obs((0, 0), east, (5, 1)))
    right = ctrl.act(_obs((0, 0), east, (5, -1)))
    assert left < 0 < right and left == pytest.approx(-right)
    assert left == pytest.approx(-0.72 * 1.5 * math.atan2(1, 5))
    assert ctrl.act(_obs((0, 0), east, (5, 0))) == 0.0
    assert ctrl.act(_obs((0, 0), east, (-5, 0.1))) == pytest.approx(-math.radians(15))
    # heading -x (the paper's default), target toward +y: to its right, so positive
    assert ctrl.act(_obs((0, 0), math.pi, (-5, 2))) > 0


def test_naive_points_at_a_given_target():
    from biofoil.control.protocol import ControllerContext, make_controller

    ctrl = make_controller("naive", ControllerContext(), {"target_x": 5.0, "target_y": -1.0})
    assert ctrl.act(_obs((0, 0), 0.0, (5, 1))) > 0        # the given target, to the right


def test_naive_in_the_protocol():
    from biofoil.config import ConfigError
    from biofoil.control.protocol import BUILTIN, ControllerContext, make_controller

    assert "naive" in BUILTIN
    with pytest.raises(ConfigError, match="--controllers: naive has no option 'ki'"):
        make_controller("naive", ControllerContext(), {"ki": 1.0}, "--controllers")
    for given, missing in (("target_x", "target_y"), ("target_y", "target_x")):
        with pytest.raises(ConfigError, match=f"--controllers: naive option '{given}' needs "
                                              f"'{missing}' too"):
            make_controller("naive", ControllerContext(), {given: 1.0}, "--controllers")


def test_episodes_deterministic_and_across_the_street():
    spec = sb.StreetSpec()
    a, b = sb.episodes(spec, 11, 20), sb.episodes(spec, 11, 20)
    assert a == b and sb.episodes(spec, 11, 5) == a[:5]          # i does not depend on n
    assert sb.episodes(spec, 12, 20) != a
    sides = set()
    for ep in a:
        st = sb.street_table(spec, ep)
        yc = st["centre"][1]
        assert (ep.start[1] - yc) * (ep.target[1] - yc) < 0     # opposite sides
        assert np.sign(ep.start[1] - yc) == ep.side
        assert abs(ep.start[1] - yc) > st["row_distance"] / 2   # outside the rows
        assert abs(ep.target[1] - yc) > st["row_distance"] / 2
        beta = math.atan2(abs(ep.target[1] - ep.start[1]), ep.target[0] - ep.start[0])
        assert beta < math.asin(spec.speed_ratio)               # reachable with V < U
        assert 0 <= ep.phase < 1
        sides.add(ep.side)
    assert sides == {-1, 1}


def test_ground_speed_and_limit():
    """The crabbing swimmer's ground speed closes the velocity triangle."""
    spec = sb.StreetSpec()
    g, U, V = spec.ground_speed(), spec.flow_speed, spec.speed
    beta = math.radians(spec.angle_deg)
    heading = beta + math.asin(U * math.sin(beta) / V)   # V e_psi + U e_x along beta
    vel = U * np.array([1, 0]) + V * np.array([math.cos(heading), math.sin(heading)])
    assert vel @ [-math.sin(beta), math.cos(beta)] == pytest.approx(0, abs=1e-12)
    assert np.hypot(*vel) == pytest.approx(g)
    # Lamb's drift of the street the circulation was set for
    a = spec.spacing_c * spec.chord
    assert spec.circulation / (2 * a) * math.tanh(math.pi * spec.row_ratio) == \
        pytest.approx(spec.drift_ratio * U)


def test_dask_flies_the_same_episode(quick, tmp_path):
    pytest.importorskip("dask.distributed", reason="dask is not installed")
    from dask.distributed import Client, LocalCluster

    d, _ = quick
    spec = sb.StreetSpec(**sb.QUICK)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster, Client(cluster) as c:
        summ = sb.run_benchmark(spec, ["naive"], 1, 3, tmp_path / "dask", scheduler=c,
                                figures=False)
    assert summ["controllers"]["naive"]["episodes"] == 1
    mine = json.loads((tmp_path / "dask" / "episodes" / "naive_00000.json").read_text())
    ref = json.loads((d / "episodes" / "naive_00000.json").read_text())
    assert mine["record"]["key"] == ref["record"]["key"]
    for k in ("success", "end"):
        assert mine["record"][k] == ref["record"][k]
    for k in ("time_s", "final_distance_c"):
        assert mine["record"][k] == pytest.approx(ref["record"][k], abs=1e-6)


def test_reuse_keyed_on_code_and_policy_file(tmp_path, monkeypatch):
    """An episode file is reused only if made by the same code (batch.code_fingerprint) and,
    for the learned policy, the same policy file (control.rl.SHIPPED): a changed law or
    policy flies it again; the same inputs reuse it."""
    from biofoil.control import rl
    from biofoil.studies import batch

    policy = tmp_path / "policy.json"
    policy.write_text('{"a": 1}')
    monkeypatch.setattr(rl, "SHIPPED", policy)
    spec = sb.StreetSpec(**sb.QUICK)
    jobs = sb.plan(spec, ["rl", "naive"], 3, 1)
    for c, ep, key in jobs:
        assert key["code_sha256"] == batch.code_fingerprint()
        batch.write_record(sb.episode_path(tmp_path, c, ep.index),
                           {"format": sb.FORMAT, "status": "ok", "key": key})
    assert sb.reusable(sb.plan(spec, ["rl", "naive"], 3, 1), tmp_path) == 2
    policy.write_text('{"a": 2}')                       # a retrained policy: rl flies again
    assert sb.reusable(sb.plan(spec, ["rl"], 3, 1), tmp_path) == 0
    assert sb.reusable(sb.plan(spec, ["naive"], 3, 1), tmp_path) == 1
    policy.write_text('{"a": 1}')
    assert sb.reusable(sb.plan(spec, ["rl", "naive"], 3, 1), tmp_path) == 2
    monkeypatch.setattr(batch, "code_fingerprint", lambda: "0" * 64)   # a changed law
    assert sb.reusable(sb.plan(spec, ["rl", "naive"], 3, 1), tmp_path) == 0


@pytest.mark.parametrize("flag", ["--still-water", "--no-street"])
def test_directory_made_without_a_water_option_names_it(quick, flag):
    d, _ = quick
    before = _files(d)
    code, out, err = invoke("benchmark", "street", "-o", d, *ARGS, flag)
    assert code == 2 and err.count("\n") == 1 and flag in err and "--quick" not in err, err
    assert "without" in err and _files(d) == before


@pytest.mark.parametrize("k,flag", [("current", "--still-water"), ("street", "--no-street")])
def test_directory_made_with_a_water_option_names_it(tmp_path, k, flag):
    from biofoil.config import ConfigError

    spec = sb.StreetSpec(**sb.QUICK)
    old = sb.options_record(sb.StreetSpec(**{**sb.QUICK, k: False}), ["naive"], 2, 3)
    (tmp_path / "options.json").write_text(json.dumps(old))
    with pytest.raises(ConfigError, match=f"made with {flag};"):
        sb.check_directory(tmp_path, sb.options_record(spec, ["naive"], 2, 3))
    sb.check_directory(tmp_path, old)                  # the same options: accepted
