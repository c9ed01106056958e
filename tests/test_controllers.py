"""Controller protocol, registry, LOS-PID, MPC, forward model, comparison (issue 8)."""

import json
import math
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from biofoil.config import ConfigError, parse_case
from biofoil.control import controllers as ctl
from biofoil.control import forward
from biofoil.control.navigation import ControllerError, Path2D, arc_points, navigate
from biofoil.studies import errormap as em
from biofoil.studies.comparison import write_comparison

C = 0.612
ROOT = Path(__file__).resolve().parents[1]


# --------------------------------------------------------------------------------------------
# registry
# --------------------------------------------------------------------------------------------
def test_unknown_name_is_a_config_error():
    with pytest.raises(ConfigError, match="unknown controller 'nope'"):
        ctl.make_controller("nope")
    with pytest.raises(ConfigError, match="navigation.controller: unknown controller"):
        parse_case({"waypoints": {"points": [[0, 0], [-1, 0]]},
                    "navigation": {"controller": "nope"}})
    case = parse_case({"waypoints": {"points": [[0, 0], [-1, 0]]},
                       "navigation": {"controller": "los-pid"}})
    assert case.navigation.controller == "los-pid"


USER_MODULE = '''
class Hold:
    """Holds a fixed trailing-edge angle."""
    def __init__(self, angle=0.0):
        self.angle = angle
        self.calls = 0
    def reset(self):
        self.calls = 0
    def act(self, obs):
        self.calls += 1
        return self.angle

class WithContext(Hold):
    @classmethod
    def from_context(cls, ctx, **options):
        obj = cls(**options)
        obj.chord = ctx.chord
        return obj

class NotAController:
    pass

class Bad(Hold):
    def act(self, obs):
        return float("nan")
'''


@pytest.fixture
def user_module(tmp_path, monkeypatch):
    (tmp_path / "userctrl_mod.py").write_text(USER_MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    return "userctrl_mod"


def test_module_class_loads_a_user_class(user_module):
    c = ctl.make_controller(f"{user_module}:Hold", options={"angle": 0.1})
    assert isinstance(c, ctl.Controller) and c.act({}) == 0.1
    w = ctl.make_controller(f"{user_module}:WithContext", ctl.ControllerContext(chord=0.5))
    assert w.chord == 0.5
    with pytest.raises(ConfigError, match="not a controller"):
        ctl.make_controller(f"{user_module}:NotAController")
    with pytest.raises(ConfigError, match="has no 'Missing'"):
        ctl.make_controller(f"{user_module}:Missing")
    with pytest.raises(ConfigError, match="cannot import module"):
        ctl.make_controller("no_such_module_xyz:Hold")
    with pytest.raises(ConfigError, match="cannot build"):
        ctl.make_controller(f"{user_module}:Hold", options={"bogus": 1})


def test_builtin_options_are_checked():
    with pytest.raises(ConfigError, match="no option 'gain'"):
        ctl.make_controller("los-pid", options={"gain": 1.0})
    with pytest.raises(ConfigError, match="must be > 0"):
        ctl.make_controller("los-pid", options={"delta_c": 0.0})
    with pytest.raises(ConfigError, match="takes no options"):
        ctl.make_controller("paper-nn", options={"kp": 1.0})
    c = ctl.make_controller("los-pid", options={"kp": 2.5})
    assert c.kp == 2.5 and c.ki == ctl.load_los_pid_gains()["ki"]


# --------------------------------------------------------------------------------------------
# LOS-PID
# --------------------------------------------------------------------------------------------
def _obs(path, x, theta=0.0, t=0.0, omega=0.0, speed=1.0, te=0.0):
    """A synthetic observation of a vehicle at x [m] moving along its nose (pitch theta)."""
    x = np.asarray(x, float)
    s, _ = path.project(x)
    e, chi_p = path.frame(x, s)
    u, v = -speed * math.cos(theta), -speed * math.sin(theta)
    return {"t": t, "dt": 0.0025, "sampling_s": 0.25, "lookahead_s": 1.0, "chord": C,
            "max_te": math.radians(30), "max_te_rate": math.radians(240), "x": x, "u": u,
            "v": v, "speed": speed, "u_body": -speed, "v_body": 0.0, "omega": omega,
            "theta": theta, "theta_prev": theta, "heading": math.remainder(theta + math.pi,
                                                                           2 * math.pi),
            "course": math.atan2(v, u), "theta_te": te, "theta_te_prev": te,
            "target": x, "dy": 0.0, "s": s, "path_length": path.length, "cross_track": e,
            "path_angle": chi_p, "curvature": float(path.signed_curvature(s)),
            "curvature_ahead": float(path.signed_curvature(s)), "path": path}


def test_los_pid_turns_toward_the_path():
    path = Path2D([[0.0, 0.0], [-10.0, 0.0]])   # along -x: its left is -y
    c = ctl.make_controller("los-pid")
    c.reset()
    # the vehicle 0.2 c to the path's left (y < 0) must turn right: clockwise, theta_TE > 0
    left = c.act(_obs(path, [-1.0, -0.2 * C]))
    c.reset()
    right = c.act(_obs(path, [-1.0, 0.2 * C]))
    assert left > 0 > right and left == pytest.approx(-right, rel=1e-9)
    # on the path and along it: no command; heading off to the left (ccw): turn back cw
    c.reset()
    assert c.act(_obs(path, [-1.0, 0.0])) == pytest.approx(0.0, abs=1e-12)
    c.reset()
    assert c.act(_obs(path, [-1.0, 0.0], theta=math.radians(5))) > 0


def test_los_pid_curvature_feedforward_sign():
    # an arc turning toward +y from heading -x is clockwise: it needs theta_TE > 0
    pts = arc_points(4 * C, 6 * C, 0.5 * C)
    path = Path2D(pts)
    c = ctl.make_controller("los-pid", options={"kp": 0.0, "ki": 0.0, "kd": 0.0})
    u = c.act(_obs(path, path.point(2.0)))
    assert u > 0
    # and its size is the steady-turn gain: theta_TE = k_te c kappa
    kappa = abs(float(path.signed_curvature(2.0 + c.preview_c * C)))
    assert u == pytest.approx(c.k_te * C * kappa, rel=1e-6)


def test_los_pid_saturates_without_windup():
    path = Path2D([[0.0, 0.0], [-40.0, 0.0]])
    c = ctl.make_controller("los-pid")
    c.reset()
    lim = math.radians(30)
    far = [c.act(_obs(path, [-1.0, -5.0], t=0.25 * k)) for k in range(40)]
    assert all(u == pytest.approx(lim, abs=1e-15) for u in far)  # clipped at the limit
    i_sat = c.integral
    # the integral stopped growing while saturated: far below 40 samples' worth of error
    assert abs(i_sat) < 0.5 * 40 * 0.25 * abs(math.atan(5.0 / (c.delta_c * C)))
    # once on the other side, the command leaves saturation at once
    u = c.act(_obs(path, [-1.0, +5.0], t=10.25))
    assert u == pytest.approx(-lim)
    c.reset()
    assert c.integral == 0.0


# --------------------------------------------------------------------------------------------
# MPC against a stub forward model
# --------------------------------------------------------------------------------------------
class StubModel:
    """dx_bar = -1, dy_bar = A * te_next, no rotation, constant speed."""

    dt2 = 0.25
    A = 0.5

    def predict(self, x):
        x = np.atleast_2d(x)
        y = np.zeros((len(x), 6))
        y[:, 0] = -1.0
        y[:, 1] = self.A * x[:, 5]
        y[:, 3] = 1.0
        return y


def test_mpc_picks_the_command_its_model_says_is_best():
    # path 0.05 m to the vehicle's +y_b side (body y is +y at theta = 0); the model moves the
    # vehicle by A u V dt2 along y_b per step, so u1 = d / (A V dt2) puts the first point on
    # the path and u2 = 0 keeps the rest on it: zero cost without the rate penalty
    d, V = 0.05, 1.0
    path = Path2D([[0.0, d], [-10.0, d]])
    m = ctl.Mpc(StubModel(), w_heading=0.0, w_rate=0.0, disturbance_gain=0.0, n_grid=25)
    obs = _obs(path, [0.0, 0.0], speed=V)
    u = m.act(obs)
    assert u == pytest.approx(d / (StubModel.A * V * 0.25), abs=0.0045)  # fine-grid step
    # against a brute-force search of the same cost
    g = np.linspace(-math.radians(30), math.radians(30), 241)
    J = m.cost(obs, m._sequences(g, g, 1))
    best = m._sequences(g, g, 1)[int(np.argmin(J)), 0]
    assert abs(u - best) <= 2 * (g[1] - g[0])
    # with a rate penalty the choice moves toward the current angle (0)
    m2 = ctl.Mpc(StubModel(), w_heading=0.0, w_rate=0.05, disturbance_gain=0.0)
    assert 0 < m2.act(obs) < u


def test_mpc_rate_penalty_at_any_sampling_interval():
    """(u_1 - theta_TE)^2 + (u_2 - u_1)^2 whatever the number of model steps u_1 spans."""
    path = Path2D([[0.0, 0.0], [-10.0, 0.0]])
    obs = _obs(path, [0.0, 0.0], te=0.1)
    m0 = ctl.Mpc(StubModel(), w_heading=0.0, w_rate=0.0, disturbance_gain=0.0)
    m1 = ctl.Mpc(StubModel(), w_heading=0.0, w_rate=1.0, disturbance_gain=0.0)
    u1, u2 = np.array([0.2]), np.array([-0.2])
    for per in (1, 2, 3):
        cmds = m1._sequences(u1, u2, per)
        extra = m1.cost(obs, cmds) - m0.cost(obs, cmds)
        want = ((0.2 - 0.1) ** 2 + (-0.2 - 0.2) ** 2) / m1.max_te**2
        assert extra[0] == pytest.approx(want, rel=1e-12), per
    held = m1._sequences(u1, u2, m1.horizon)      # u_1 over the whole horizon: no u_2
    assert (m1.cost(obs, held) - m0.cost(obs, held))[0] == pytest.approx(
        (0.2 - 0.1) ** 2 / m1.max_te**2, rel=1e-12)


def test_mpc_disturbance_estimate():
    # the stub model predicts no lateral motion at u = 0, the "plant" drifts: the bias learns
    path = Path2D([[0.0, 0.0], [-10.0, 0.0]])
    m = ctl.Mpc(StubModel(), disturbance_gain=1.0)
    m.act(_obs(path, [0.0, 0.0]))
    u0 = m._last[3][5]
    drift = 0.01   # m of extra +y in one step
    m.act(_obs(path, [-0.25, 0.25 * StubModel.A * u0 + drift], t=0.25))
    assert m.bias[1] == pytest.approx(drift / 0.25, rel=1e-6)


def test_chain_composes_steps():
    class Turn(StubModel):
        def predict(self, x):
            y = super().predict(x)
            y[:, 1] = 0.0
            y[:, 2] = 0.1   # rad per step
            return y

    x0 = np.array([[0.4, 0.0, 0.0, 0.0, 0.0, 0.0]])
    out = forward.chain(Turn(), x0, np.zeros((1, 3)))[0]
    # three unit steps along -x_b, each rotated by a further 0.1 rad
    ang = np.array([0.0, 0.1, 0.2])
    exp = np.cumsum(np.column_stack([-np.cos(ang), -np.sin(ang)]), axis=0)
    assert np.allclose(out[:, :2], exp) and np.allclose(out[:, 2], [0.1, 0.2, 0.3])


# --------------------------------------------------------------------------------------------
# forward model files and table
# --------------------------------------------------------------------------------------------
def test_forward_model_file_errors(tmp_path):
    from biofoil.control.network import ModelError

    with pytest.raises(ModelError, match="not found"):
        forward.load(tmp_path / "none.json")
    p = tmp_path / "paper.json"
    p.write_text((ROOT / "src/biofoil/data/paper_nn.json").read_text())
    with pytest.raises(ModelError, match="not a biofoil forward-model"):
        forward.load(p)
    d = json.loads(forward.shipped_model_path().read_text())
    d["weights"] = d["weights"][:1]
    p.write_text(json.dumps(d))
    with pytest.raises(ModelError, match="corrupt"):
        forward.load(p)
    with pytest.raises(ConfigError, match="not found"):
        ctl.make_controller("mpc", ctl.ControllerContext(model=str(tmp_path / "none.json")))


def test_shipped_forward_model_matches_its_table():
    m = forward.load_shipped()
    X, Y, rows, digest = forward.read_table(forward.shipped_table_path())
    assert m.meta["training_data_sha256"] == digest
    # mirror-complete and the fit explains the data
    assert len(Y) >= len(rows)
    rep = forward.metrics(m, X, Y)
    for t in ("dy_bar", "dtheta", "omega_bar_next"):
        assert rep[t]["unexplained"] < 0.01, (t, rep[t])
    # the mirror symmetry of the physics: mirrored inputs give mirrored outputs, to within the
    # fit's own error (a wrong sign in the mirror augmentation would give O(1) asymmetry)
    si = np.where(forward.LATERAL_IN, -1.0, 1.0)
    so = np.where(forward.LATERAL_OUT, -1.0, 1.0)
    asym = np.sqrt(np.mean((m.predict(X * si) - m.predict(X) * so) ** 2, axis=0))
    fit = np.sqrt(np.mean((m.predict(X) - Y) ** 2, axis=0))
    assert np.all(asym < 1.5 * fit) and np.all(asym < 0.05 * Y.std(axis=0)), (asym, fit)


# --------------------------------------------------------------------------------------------
# tiny navigation runs with each controller
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["paper-nn", "los-pid", "mpc"])
def test_tiny_navigation_run(name):
    pts = [[0.0, 0.0], [-1.5 * C, 0.05 * C], [-3.0 * C, 0.2 * C]]
    case = parse_case({"waypoints": {"points": pts}, "navigation": {"controller": name},
                       "output": {"n_snapshots": 0}})
    ctrl = ctl.make_controller(name, ctl.ControllerContext.from_case(case))
    res = navigate(case, Path2D(pts), ctrl, 0.25, 1.0, 0.6)
    assert len(res.commands_deg) == 3               # t = 0, 0.25, 0.5 s
    assert all(np.isfinite(res.commands_deg))
    assert max(abs(c) for c in res.commands_deg) <= 30.0
    assert res.summary(C)["max_error_c"] < 0.1


@pytest.mark.parametrize("name", ["paper-nn", "los-pid", "mpc"])
def test_closed_loop_turns_the_right_way_on_mirrored_arcs(name, user_module):
    """On an R/c = 4 arc turning toward +y (and its mirror) each controller's first commands
    take the sign that turns that way, and it ends nearer the path than holding the tail
    straight; a sign error in any controller fails this."""

    pts = arc_points(4.0 * C, 3.0 * C, 0.5 * C)
    errs = {}
    for side in (1.0, -1.0):
        p = pts * np.array([1.0, side])
        case = parse_case({"waypoints": {"points": p.tolist()},
                           "navigation": {"controller": name}, "output": {"n_snapshots": 0}})
        for who in (name, "hold"):
            ctrl = (ctl.make_controller(name, ctl.ControllerContext.from_case(case))
                    if who == name else
                    ctl.make_controller(f"{user_module}:Hold", options={"angle": 0.0}))
            res = navigate(case, Path2D(p), ctrl, 0.25, 1.0, 1.0)
            errs[side, who] = res.summary(C)["max_error_c"]
            if who == name:
                assert side * np.mean(res.commands_deg[:3]) > 0.5, (side, res.commands_deg)
    for side in (1.0, -1.0):
        assert errs[side, name] < 0.5 * errs[side, "hold"], errs


def test_non_finite_command_is_refused(user_module):
    pts = [[0.0, 0.0], [-3.0 * C, 0.0]]
    case = parse_case({"waypoints": {"points": pts}, "output": {"n_snapshots": 0}})
    ctrl = ctl.make_controller(f"{user_module}:Bad")
    with pytest.raises(ControllerError, match="returned nan"):
        navigate(case, Path2D(pts), ctrl, 0.25, 1.0, 0.1)


def test_user_controller_in_a_run(user_module):
    pts = [[0.0, 0.0], [-3.0 * C, 0.0]]
    case = parse_case({"waypoints": {"points": pts}, "output": {"n_snapshots": 0}})
    ctrl = ctl.make_controller(f"{user_module}:Hold", options={"angle": 1.0})  # clipped
    res = navigate(case, Path2D(pts), ctrl, 0.25, 1.0, 0.3)
    assert ctrl.calls == 2 and res.commands_deg == pytest.approx([30.0, 30.0], abs=1e-9)


# --------------------------------------------------------------------------------------------
# comparison table and CLI
# --------------------------------------------------------------------------------------------
def test_comparison_table_and_checks(tmp_path):
    rows = []
    for c, scale in (("paper-nn", 1.0), ("los-pid", 0.2), ("mpc", 0.5)):
        for r in (2, 4, 8):
            rows.append({"controller": c, "radius_c": r, "speed_c": 1.2,
                         "rms_error_c": scale * 0.08 / r, "max_error_c": scale * 0.2 / r,
                         "completed": True, "status": "ok"})
        rows.append({"controller": c, "case": "case2_square", "rms_error_c": scale * 0.04,
                     "max_error_c": scale * 0.1, "completed": True, "status": "ok"})
    rows[-1]["rms_error_c"] = 0.05   # mpc worse than paper-nn on the square
    files = write_comparison(rows, tmp_path)
    comp = json.loads((tmp_path / "comparison.json").read_text())
    assert comp["controllers"] == ["paper-nn", "los-pid", "mpc"]
    e4 = next(e for e in comp["entries"] if e["test"] == "arc R/c=4 V/c=1.2")
    assert e4["best"] == "los-pid" and e4["los-pid"]["rms_error_c"] == pytest.approx(0.004)
    assert comp["checks"]["target_rms"]["met"]       # 0.004 and 0.002 <= 0.01
    assert comp["checks"]["better_than_paper-nn"]["los-pid"]["better_everywhere"]
    assert comp["checks"]["better_than_paper-nn"]["mpc"]["not_better"] == ["case2_square"]
    md = (tmp_path / "comparison.md").read_text()
    assert "| arc R/c=4 V/c=1.2 | 0.0200 / 0.0500 | **0.0040 / 0.0100** |" in md
    assert "mpc better than paper-nn everywhere: no (not on: case2_square)" in md
    assert (tmp_path / "comparison.png").stat().st_size > 5000 and len(files) == 4
    head = (tmp_path / "comparison.csv").read_text().splitlines()[0]
    assert head.startswith("test,kind,radius_c,speed_c,case,paper-nn_rms_error_c")


def test_paper_cases_match_the_examples():
    for name, pc in em.PAPER_CASES.items():
        d = tomllib.loads((ROOT / "examples" / f"{name}.toml").read_text())
        assert d["waypoints"]["points"] == pc["points"], name
        assert d["navigation"]["max_time_s"] == pc["max_time_s"]
        assert d["initial"]["speed"] == 1.0 and d["navigation"]["sampling_s"] == 0.25


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "biofoil", *map(str, args)],
                          capture_output=True, text=True, timeout=300)


def test_cli_controller_names(tmp_path):
    p = _cli("errormap", "--controllers", "paper-nn,bogus", "-o", tmp_path / "m")
    assert p.returncode == 2 and "unknown controller 'bogus'" in p.stderr
    assert "Traceback" not in p.stderr and not (tmp_path / "m").exists()
    p = _cli("errormap", "--controllers", "mpc", "--forward-model", tmp_path / "none.json",
             "-o", tmp_path / "m")
    assert p.returncode == 2 and "not found" in p.stderr and "Traceback" not in p.stderr
    case = tmp_path / "nav.toml"
    case.write_text("[waypoints]\npoints = [[0.0, 0.0], [-2.0, 0.0]]\n"
                    "[navigation]\ncontroller = \"bogus\"\n")
    p = _cli("navigate", case, "-o", tmp_path / "n")
    assert p.returncode == 2 and "navigation.controller: unknown controller" in p.stderr
    case.write_text("[waypoints]\npoints = [[0.0, 0.0], [-2.0, 0.0]]\n")
    p = _cli("navigate", case, "-o", tmp_path / "n", "--controller", "nosuchmod:X")
    assert p.returncode == 2 and "--controller: cannot import module" in p.stderr
    assert "Traceback" not in p.stderr


def test_cli_tune_and_train_forward_bad_input(tmp_path):
    p = _cli("tune", "paper-nn", "-o", tmp_path / "g.json")
    assert p.returncode == 2 and "can tune los-pid, mpc" in p.stderr
    (tmp_path / "bad.json").write_text("{}")
    p = _cli("tune", "los-pid", "--start", tmp_path / "bad.json", "-o", tmp_path / "g.json")
    assert p.returncode == 2 and "not a gains file" in p.stderr and "Traceback" not in p.stderr
    p = _cli("train-forward", tmp_path / "nosweep", "-o", tmp_path / "m.json")
    assert p.returncode == 2 and "not a sweep directory" in p.stderr
    (tmp_path / "t.csv").write_text("source,case_id\n" + "x,y\n" * 20)
    p = _cli("train-forward", tmp_path / "t.csv", "-o", tmp_path / "m.json")
    assert p.returncode == 2 and "t.csv" in p.stderr and "Traceback" not in p.stderr
    assert not (tmp_path / "m.json").exists() and not (tmp_path / "g.json").exists()


def test_cli_errormap_compares_controllers_and_resumes(tmp_path):
    out = tmp_path / "cmp"
    args = ("errormap", "--controllers", "paper-nn,los-pid", "--no-paper-cases", "--radii", "8",
            "--speeds", "2.2", "--length-c", "1", "--workers", "0", "-o", out, "-q")
    p = _cli(*args)
    assert p.returncode == 0, p.stderr
    comp = json.loads((out / "comparison.json").read_text())
    assert comp["controllers"] == ["paper-nn", "los-pid"] and len(comp["entries"]) == 1
    e = comp["entries"][0]
    assert e["test"] == "arc R/c=8 V/c=2.2" and e["los-pid"]["status"] == "ok"
    rows = json.loads((out / "errormap.json").read_text())
    assert [r["controller"] for r in rows] == ["paper-nn", "los-pid"]
    assert not (out / "paper_cases.csv").exists()
    for f in ("comparison.csv", "comparison.md", "comparison.png", "errormap.png"):
        assert (out / f).stat().st_size > 100, f
    run = out / "runs" / "los-pid_R8_V2.2.json"
    before = run.stat().st_mtime_ns
    p = _cli(*args)                                   # resumes: nothing is flown again
    assert p.returncode == 0 and run.stat().st_mtime_ns == before
    # another paper-nn network file: its run is flown again, the los-pid one is kept
    from biofoil.control.network import shipped_model_path

    d = json.loads(shipped_model_path().read_text())
    d["meta"] = {**d.get("meta", {}), "note": "a retrained copy"}
    other = tmp_path / "other_nn.json"
    other.write_text(json.dumps(d))
    nn_run = out / "runs" / "paper-nn_R8_V2.2.json"
    nn_before = nn_run.stat().st_mtime_ns
    p = _cli(*args, "--model", other)
    assert p.returncode == 0, p.stderr
    assert run.stat().st_mtime_ns == before and nn_run.stat().st_mtime_ns != nn_before


def test_errormap_reuse_keyed_on_code_and_policy_file(tmp_path, monkeypatch):
    """A run file is reused only if made by the same code (batch.code_fingerprint) and, for
    the learned policy, the same policy file (control.rl.SHIPPED here): a changed law or
    policy flies the run again; the same inputs reuse it."""
    import dataclasses
    import hashlib

    from biofoil.control import rl
    from biofoil.studies import batch

    policy = tmp_path / "policy.json"
    policy.write_text('{"a": 1}')
    monkeypatch.setattr(rl, "SHIPPED", policy)
    run = em.ArcRun(8.0, 2.2, "rl", length_c=1.0)
    monkeypatch.setattr(em, "run_arc", lambda r, **kw: {
        "format": em.FORMAT, "run_id": r.run_id, "run": dataclasses.asdict(r), "status": "ok"})
    path = tmp_path / "runs" / f"{run.run_id}.json"
    path.parent.mkdir()
    batch.write_record(path, em.run_record(run))
    rec = batch.read_record(path)
    assert rec["code_sha256"] == batch.code_fingerprint()
    assert em.finished_test([run], tmp_path)(path) and em.reusable([run], tmp_path) == 1
    # the paper network's --model is not the policy's file
    assert em.finished_test([run], tmp_path, model=str(tmp_path / "nn.json"))(path)

    assert em.controller_fingerprint("rl") != hashlib.sha256(b"rl").hexdigest()
    assert em.controller_fingerprint("rl", model=str(policy)) == em.controller_fingerprint("rl")
    other = tmp_path / "other.json"
    other.write_text('{"a": 2}')
    assert em.controller_fingerprint("rl", model=str(other)) != em.controller_fingerprint("rl")

    policy.write_text('{"a": 2}')                       # a retrained policy
    assert not em.finished_test([run], tmp_path)(path) and em.reusable([run], tmp_path) == 0
    policy.write_text('{"a": 1}')
    assert em.finished_test([run], tmp_path)(path)
    monkeypatch.setattr(batch, "code_fingerprint", lambda: "0" * 64)   # a changed law
    assert not em.finished_test([run], tmp_path)(path)
    assert em.write_rows([run], tmp_path, em.current_test([run], tmp_path))[0]["status"] \
        == "missing"
