"""The learned policy's NumPy side (issue [rl] item 5): control.rl.Policy (JSON round trip,
the forward pass, bad files), the "rl" controller in make_controller and navigate(), and,
where the [rl] extra is installed, the export of an SB3 PPO actor (apps.rl_train)."""

import json
import math

import numpy as np
import pytest

from biofoil.config import ConfigError
from biofoil.control.mlp import ModelError
from biofoil.control.protocol import ControllerContext, make_controller
from biofoil.control.rl import OBS_HIGH, OBS_LOW, Policy, RlController, features, load


def _policy(seed=0, out="clip"):
    rng = np.random.default_rng(seed)
    return Policy([(rng.normal(size=(5, 8)), rng.normal(size=5), "tanh"),
                   (rng.normal(size=(1, 5)), rng.normal(size=1), "identity")], out,
                  {"lookahead_s": 1.0})


def test_forward_pass_and_json_round_trip(tmp_path):
    p = _policy()
    x = np.linspace(-1, 1, 8)
    (W1, b1, _), (W2, b2, _) = p.layers
    want = np.clip(W2 @ np.tanh(W1 @ x + b1) + b2, -1, 1)
    np.testing.assert_allclose(p.act(x), want, rtol=0, atol=1e-15)
    q = load(p.save(tmp_path / "p.json"))
    np.testing.assert_array_equal(q.act(x), p.act(x))
    assert q.meta == {"lookahead_s": 1.0}
    t = _policy(out="tanh")
    np.testing.assert_allclose(t.act(x), np.tanh(W2 @ np.tanh(W1 @ x + b1) + b2))


@pytest.mark.parametrize("text, match", [
    ("{", "not a policy file"),
    ('{"format": 1, "kind": "tree"}', "not a biofoil policy file"),
    ('{"format": 1, "kind": "mlp", "layers": [{"weight": [[1, 2]], "bias": [0, 0], '
     '"activation": "tanh"}]}', "do not match"),
    ('{"format": 1, "kind": "mlp", "layers": [{"weight": [[1]], "bias": [0], '
     '"activation": "sigmoid"}]}', "activation"),
    ("[1, 2]", "JSON object"),
    ('{"format": 1, "kind": "mlp", "layers": []}', "no layers"),
    ('{"format": 1, "kind": "mlp", "layers": [{"weight": [[1], [2]], "bias": [0, 0], '
     '"activation": "identity"}]}', "2 outputs"),
    ('{"format": 1, "kind": "mlp", "layers": [{"weight": [[NaN]], "bias": [0], '
     '"activation": "identity"}]}', "not finite"),
    ('{"format": 1, "kind": "mlp", "meta": {"lookahead_s": "x"}, "layers": [{"weight": '
     '[[1]], "bias": [0], "activation": "identity"}]}', "lookahead_s"),
])
def test_bad_policy_files_are_one_line(tmp_path, text, match):
    f = tmp_path / "bad.json"
    f.write_text(text)
    with pytest.raises(ModelError, match=match):
        load(f)
    with pytest.raises(ConfigError, match="navigation.controller: rl"):
        make_controller("rl", ControllerContext(model=str(f)))


def test_a_policy_trained_at_another_interval_is_refused(tmp_path):
    f = Policy([(np.zeros((1, 8)), np.zeros(1), "identity")], "clip",
               {"control_interval_s": 0.5}).save(tmp_path / "p.json")
    with pytest.raises(ConfigError, match="0.5 s"):
        make_controller("rl", ControllerContext(model=str(f), sampling_s=0.25))
    assert make_controller("rl", ControllerContext(model=str(f), sampling_s=0.5)).name == "rl"


def test_bad_policy_through_navigate_is_one_line(tmp_path):
    from conftest import invoke

    bad = tmp_path / "bad.json"
    bad.write_text("[1, 2]")
    code, _, err = invoke("navigate", "examples/case2_square.toml", "-o", tmp_path / "o",
                          "--controller", "rl", "--model", bad)
    assert code == 2 and "JSON object" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_features_of_a_vehicle_on_a_straight_path():
    """A vehicle 0.5 c left of a path along -x, nose along it: e = +0.5 c, the look-ahead
    point V_w lookahead ahead along the path and 0.5 c to starboard (y_b), no heading error."""
    from biofoil.control.path import Path2D

    c = 0.6
    path = Path2D([[0.0, 0.0], [-20.0, 0.0]])
    X = np.array([-1.0, -0.5 * c])          # path direction -x: its left is -y
    f = features(X, 0.0, 0.2, 1.1, 1.0, path, 1.0, 0.5 * c, 1.5, 0.1, 0.3,
                 (0.5, 4.0), c)
    np.testing.assert_allclose(f, [0.5, 1.5 / c, 0.5, 1.1 / c, 0.0, 0.2, 0.075,
                                   -0.2 / math.pi], atol=1e-12)


def test_rl_controller_flies_in_navigate(tmp_path):
    """A policy file given as the model flies a short straight path; its command is the
    policy's action times max_te, and a constant policy gives a constant command."""
    from biofoil.config import parse_case
    from biofoil.control.navigation import Path2D, case_controller, navigate

    W = np.zeros((1, 8))
    pol = Policy([(W, np.array([0.25]), "identity")], "clip", {"lookahead_s": 1.0})
    f = pol.save(tmp_path / "p.json")
    case = parse_case({"body": {"n_panels": 16}, "solver": {"dt": 0.01},
                       "waypoints": {"points": [[0, 0], [-3, 0]]},
                       "navigation": {"controller": "rl", "model": str(f), "max_time_s": 1.0}})
    ctrl = case_controller(case, str(f))
    assert isinstance(ctrl, RlController)
    res = navigate(case, Path2D(case.waypoints.points), ctrl, 0.25, 1.0, 1.0)
    max_te = math.radians(case.vehicle.max_te_deg)
    assert np.allclose(res.commands_deg, math.degrees(0.25 * max_te))
    v = ctrl.vector({"t": 1.0, "theta_te": 0.0, "x": np.zeros(2), "theta": 0.0, "omega": 0.0,
                     "speed": 1e9, "path": Path2D([[0, 0], [-3, 0]]), "s": 0.0,
                     "cross_track": 1e9, "max_te": 0.5, "max_te_rate": 4.0, "chord": 0.6})
    assert np.all(v <= OBS_HIGH) and np.all(v >= OBS_LOW) and v[0] == 10 and v[3] == 10


def test_sb3_export_matches_the_deterministic_action(tmp_path):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    from biofoil.apps.rl_train import PPO as SETTINGS
    from biofoil.apps.rl_train import policy_from_sb3
    from biofoil.envs import WaypointEnv

    env = WaypointEnv(case={"body": {"n_panels": 16}, "solver": {"dt": 0.01}})
    model = PPO("MlpPolicy", env, seed=1, device="cpu",
                policy_kwargs=SETTINGS["policy_kwargs"], n_steps=64, batch_size=32)
    pol = policy_from_sb3(model, {"lookahead_s": 1.0})
    obs = np.random.default_rng(0).uniform(OBS_LOW, OBS_HIGH, size=(50, 8)).astype(np.float32)
    want, _ = model.predict(obs, deterministic=True)
    np.testing.assert_allclose(pol.act(obs), want, rtol=0, atol=1e-5)
    json.loads((pol.save(tmp_path / "x.json")).read_text())


@pytest.mark.parametrize("current", [None, [0.0, 0.15]])
def test_controller_vector_is_the_envs_observation(current):
    """The "rl" controller sees, from navigate()'s observation, the vector WaypointEnv gives
    the policy in training (one implementation, control.rl.features), in still water and in
    a current."""
    from biofoil.control.water_nav import observation
    from biofoil.envs import WaypointEnv

    case = {"body": {"n_panels": 16}, "solver": {"dt": 0.01}}
    if current:
        case["flow"] = {"current": current}
    env = WaypointEnv(case, control_interval_s=0.05)
    obs, _ = env.reset(seed=4)
    ctrl = RlController(Policy([(np.zeros((1, 8)), np.zeros(1), "identity")]), 1.0)
    sw = env.swimmer
    nav = lambda: observation(sw, env.path, env._s_hint, 1.0, sw.state.theta, 0.0, 0.05)  # noqa: E731
    np.testing.assert_allclose(ctrl.vector(nav()), obs, rtol=0, atol=1e-6)
    for a in (0.6, -0.2, 0.9):
        obs, *_ = env.step([a])
        np.testing.assert_allclose(ctrl.vector(nav()), obs, rtol=0, atol=1e-6)
    assert abs(obs[6]) > 0.01        # the rate component is exercised


def test_the_shipped_policy_loads_and_steers_toward_the_path():
    """biofoil/data/rl_policy.json (docs/envs.md "A learned policy"): trained at the paper's
    0.25 s sampling and 1 s look-ahead; a vehicle left of a straight path (observation
    component 0 > 0) is steered toward it (a positive command turns it clockwise, toward a
    path on its starboard side)."""
    ctrl = make_controller("rl")
    assert ctrl.policy.meta["control_interval_s"] == 0.25 and ctrl.lookahead_s == 1.0
    o = np.zeros(8)
    o[3] = 1.7                                 # V / c
    left, right = o.copy(), o.copy()
    left[0], right[0] = 0.5, -0.5
    assert ctrl.policy.act(left)[0] > 0 > ctrl.policy.act(right)[0]
