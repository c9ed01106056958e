"""The network controller and waypoint navigation (issue [navigate])."""

import json
import subprocess
import sys

import numpy as np
import pytest

from biofoil.config import ConfigError, parse_case
from biofoil.control import network
from biofoil.control.navigation import Path2D, PathError, navigate
from biofoil.control.paper import PaperController
from biofoil.defaults import DATA_DIR

C = 0.612
DATA = DATA_DIR


def test_path_arc_length_and_projection():
    p = Path2D([[0.0, 0.0], [-3.0, 0.0]])
    assert p.length == pytest.approx(3.0, rel=1e-9)
    s, d = p.project(np.array([-1.0, 0.5]))
    assert s == pytest.approx(1.0, abs=1e-6) and d == pytest.approx(0.5, abs=1e-6)
    q = Path2D([[0, 0], [-1, 1], [-2, 0], [-3, -1], [-4, 0]])
    ss = np.linspace(0, q.length, 2000)
    step = np.hypot(*np.diff(q.point(ss), axis=0).T)
    assert np.allclose(step, step.mean(), rtol=1e-3)  # uniform in arc length


@pytest.mark.parametrize("pts,msg", [([[0, 0]], "at least 2"), ([[0, 0], [0, 0], [1, 1]],
                                                                 "duplicate"),
                                     ([[0, 0], [np.nan, 1]], "NaN|finite number")])
def test_bad_waypoints(pts, msg):
    with pytest.raises(PathError, match=msg):
        Path2D(pts)
    with pytest.raises(ConfigError, match=msg):
        parse_case({"waypoints": {"points": pts}})


def test_shipped_model_reproduced_by_train():
    shipped = network.load_shipped()
    net, rep = network.train(DATA / "paper_sweep_cases.csv")
    X, y, digest = network.training_table(DATA / "paper_sweep_cases.csv")
    assert shipped.meta["training_data_sha256"] == digest
    assert np.abs(net.predict(X) - shipped.predict(X)).max() < 0.05  # deg
    assert rep["chosen_held_out"]["rms_deg"] < 1.0  # the paper: better than 1 deg


def test_model_file_errors(tmp_path):
    with pytest.raises(network.ModelError, match="not found"):
        network.load(tmp_path / "none.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(network.ModelError, match="not a biofoil model"):
        network.load(bad)
    d = json.loads((DATA / "paper_nn.json").read_text())
    d["format"] = 99
    other = tmp_path / "other.json"
    other.write_text(json.dumps(d))
    with pytest.raises(network.ModelError, match="format"):
        network.load(other)
    d["format"] = 1
    d["weights"] = d["weights"][:1]
    broken = tmp_path / "broken.json"
    broken.write_text(json.dumps(d))
    with pytest.raises(network.ModelError, match="corrupt"):
        network.load(broken)


def _nav(points_c, t_max=4.0, sampling=0.25):
    case = parse_case({"waypoints": {"points": (np.asarray(points_c) * C).tolist()},
                       "output": {"n_snapshots": 0}})
    path = Path2D(case.waypoints.points)
    return navigate(case, path, PaperController(network.load_shipped(), 1.0, C), sampling, 1.0,
                    t_max)


def test_straight_path_is_held():
    res = _nav([[0, 0], [-5, 0]], t_max=4.0)
    s = res.summary(C)
    assert s["completed"] and s["max_error_c"] < 0.02
    assert np.abs(res.commands_deg).max() < 2.0


def test_gentle_curve_is_followed():
    res = _nav([[0, 0], [-3, 0.5], [-6, 1.5]], t_max=5.0)
    s = res.summary(C)
    assert s["completed"], s
    assert s["rms_error_c"] < 0.1 and s["final_distance_c"] < 1.0


def _run(*args):
    return subprocess.run([sys.executable, "-m", "biofoil", *map(str, args)],
                          capture_output=True, text=True, timeout=600)


def test_navigate_cli_outputs_and_bad_input(tmp_path):
    case = tmp_path / "nav.toml"
    case.write_text("[waypoints]\npoints = [[0.0, 0.0], [-2.5, 0.3]]\n"
                    "[navigation]\nmax_time_s = 3.0\n")
    out = tmp_path / "out"
    p = _run("navigate", case, "-o", out, "--json")
    assert p.returncode == 0, p.stderr
    s = json.loads(p.stdout)
    for k in ("rms_error_c", "max_error_c", "final_distance_c", "mean_speed", "duration_s",
              "completed"):
        assert k in s
    assert json.loads((out / "summary.json").read_text()) == s
    for f in ("trajectory.nc", "trajectory.png", "error.png"):
        assert (out / f).stat().st_size > 1000
    for text, needle in [("[waypoints]\npoints = [[0.0, 0.0]]\n", "at least 2"),
                         ("[waypoints]\npoints = [[0.0, 0.0], [nan, 1.0]]\n",
                          "points.1.0: Input should be a finite number"),
                         ("[waypoints]\npoints = [[0, 0], [0, 0], [1, 1]]\n", "duplicate"),
                         ("[navigation]\nsampling_s = 1\n", "waypoints")]:
        case.write_text(text)
        p = _run("navigate", case, "-o", tmp_path / "o2")
        assert p.returncode == 2 and needle in p.stderr and "Traceback" not in p.stderr, text
    case.write_text("[waypoints]\npoints = [[0.0, 0.0], [-2.5, 0.3]]\n")
    p = _run("navigate", case, "-o", tmp_path / "o3", "--model", tmp_path / "missing.json")
    assert p.returncode == 2 and "not found" in p.stderr
