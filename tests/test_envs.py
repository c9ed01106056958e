"""biofoil.envs.WaypointEnv: the Gymnasium API, seeding, signs, reward, termination, render.
Tiny settings (16 panels, dt = 0.01 s, 5 solver steps per action) keep it fast."""

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from biofoil.config import ConfigError
from biofoil.envs import ENV_ID, WaypointEnv

C = 0.612
TINY = {"body": {"n_panels": 16}, "solver": {"dt": 0.01}}
KW = {"case": TINY, "control_interval_s": 0.05}
STRAIGHT = [[0.0, 0.0], [-10 * C, 0.0]]


def test_check_env_unwrapped_and_wrapped():
    env = gym.make(ENV_ID, render_mode="rgb_array", **KW)
    with warnings.catch_warnings():
        warnings.simplefilter("error")           # any checker warning fails the test
        check_env(env.unwrapped)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=".*different from the unwrapped version")
        check_env(env)
    env.close()


def test_seeded_reset_reproduces_observation_and_path():
    env = WaypointEnv(**KW)
    o1, _ = env.reset(seed=7)
    w1, s1 = env.path.waypoints.copy(), env.swimmer.state
    o2, _ = env.reset(seed=7)
    assert np.array_equal(o1, o2)
    assert np.array_equal(w1, env.path.waypoints) and s1 == env.swimmer.state
    r1 = [env.step([0.3])[0] for _ in range(2)]
    env.reset(seed=7)
    r2 = [env.step([0.3])[0] for _ in range(2)]
    assert np.array_equal(r1, r2)
    others = []
    for seed in range(8, 12):
        env.reset(seed=seed)
        others.append(env.path.waypoints)
    assert not all(w.shape == w1.shape and np.allclose(w, w1) for w in others)
    # each path starts at the vehicle, along its heading (toward -x)
    for w in others:
        assert np.allclose(w[0], 0.0)
        assert w[1][0] < 0 and abs(w[1][1]) < 0.2 * abs(w[1][0])


def test_observations_within_space():
    env = WaypointEnv(**KW)
    obs, _ = env.reset(seed=3)
    env.action_space.seed(3)
    assert obs.dtype == np.float32 and env.observation_space.contains(obs)
    for _ in range(6):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs), obs
        assert np.isfinite(r) and r <= 0.0
        if term or trunc:
            break


@pytest.mark.parametrize("a", [1.0, -1.0])
def test_steering_turns_the_expected_way(a):
    """theta_TE > 0 (tail to starboard) turns the vehicle clockwise, to starboard; heading
    toward -x the vehicle then drifts to +y, right of the path: the path errors turn negative
    (they ask for the opposite action) and the yaw rate clockwise-positive is positive."""
    env = WaypointEnv(TINY, path=STRAIGHT, control_interval_s=0.05, speed_c=1.5)
    env.reset(seed=0)
    for _ in range(6):
        obs = env.step([a])[0]
    st = env.swimmer.state
    assert np.sign(st.theta) == -a and abs(st.theta) > math.radians(5)
    assert np.sign(st.y) == a
    assert np.sign(obs[0]) == -a and np.sign(obs[2]) == -a and np.sign(obs[4]) == -a
    assert np.sign(obs[7]) == a
    assert obs[5] == pytest.approx(a)


def test_render_rgb_frame():
    env = WaypointEnv(render_mode="rgb_array", render_size=(320, 240), **KW)
    env.reset(seed=1)
    env.step([0.5])
    f = env.render()
    assert f.shape == (240, 320, 3) and f.dtype == np.uint8
    assert len(np.unique(f.reshape(-1, 3), axis=0)) > 10     # something was drawn
    with pytest.warns(UserWarning, match="render_mode"):
        assert WaypointEnv(**KW).render() is None             # no render mode: nothing


def test_terminates_at_the_path_end():
    env = WaypointEnv(TINY, path=[[0.0, 0.0], [-3.0 * C, 0.0]], control_interval_s=0.05,
                      speed_c=2.0)
    env.reset(seed=0)
    n, term, trunc = 0, False, False
    while not (term or trunc) and n < 60:
        obs, r, term, trunc, info = env.step([0.0])
        n += 1
    assert term and not trunc and info["completed"] and not info["diverged"]
    # the end test (within half a chord of the end point) fires after about 2.5 of the 3
    # chords at about 2 chords/s: 1.25 s, the 25th action of 0.05 s
    assert 1.2 <= info["t"] <= 1.4 and 22 <= n <= 28
    assert info["progress"] > 1 - 0.5 / 3
    assert math.hypot(env.swimmer.state.x + 3.0 * C, env.swimmer.state.y) < 0.5 * C
    with pytest.raises(RuntimeError, match="reset"):
        env.step([0.0])


def test_truncates_at_max_time():
    env = WaypointEnv(TINY, path=STRAIGHT, control_interval_s=0.05, max_time_s=0.1)
    env.reset(seed=0)
    out = [env.step([0.0])[2:4] for _ in range(2)]
    assert out == [(False, False), (False, True)]


def test_reward_is_the_documented_formula():
    env = WaypointEnv(TINY, path=STRAIGHT, control_interval_s=0.05, speed_c=1.5,
                      rate_weight=0.3, ramp="interval")
    env.reset(seed=0)
    sw = env.swimmer
    env.step([0.2])
    th0, t0 = sw.theta_te(), sw.t
    _, r, *_ = env.step([-0.1])
    th1, t1 = sw.theta_te(), sw.t
    assert th1 == pytest.approx(-0.1 * math.radians(30.0), abs=1e-12)  # 0.05 s ramp at 72 deg/s
    # the cross-track distance from the state, independently of the environment
    st = sw.state
    e = abs(st.y) / C                     # the path is the x axis
    rate = abs(th1 - th0) / (math.radians(240.0) * (t1 - t0))
    assert r == pytest.approx(-e - 0.3 * min(rate, 1.0), rel=1e-9, abs=1e-12)
    assert rate > 0.2 and e > 0


def test_max_rate_ramp_reaches_the_command_at_the_rate_limit():
    env = WaypointEnv(TINY, path=STRAIGHT, control_interval_s=0.2, ramp="max-rate")
    env.reset(seed=0)
    sw = env.swimmer
    t0 = sw.t
    env.step([1.0])                        # 30 deg at 240 deg/s: 0.125 s, then held
    assert sw.schedule.angle(t0 + 0.125) == pytest.approx(math.radians(30.0))
    assert sw.schedule.angle(t0 + 0.0625) == pytest.approx(math.radians(15.0))


def test_divergence_terminates_with_a_penalty():
    case = {"body": {"n_panels": 16}, "solver": {"dt": 0.01, "max_speed_factor": 1.01}}
    env = WaypointEnv(case, path=STRAIGHT, control_interval_s=0.05, speed_c=1.5,
                      diverge_penalty=7.0)
    obs, _ = env.reset(seed=0)
    for k in range(40):                    # flap hard until the speed exceeds 1.01 x V0
        obs, r, term, trunc, info = env.step([1.0 if (k // 3) % 2 else -1.0])
        if term or trunc:
            break
    assert term and not trunc and info["diverged"] and r == -7.0
    assert "exceeds" in info["cause"] and env.observation_space.contains(obs)


@pytest.mark.parametrize("kw, key", [({"speed_c": -1.0}, "speed_c"),
                                     ({"path_family": "zigzag"}, "path_family"),
                                     ({"control_interval_s": 0.0}, "control_interval_s"),
                                     ({"ramp": "instant"}, "ramp"),
                                     ({"path": [[0.0, 0.0]]}, "path"),
                                     ({"case": {"solver": {"dt": -1}}}, "solver.dt")])
def test_bad_input_names_the_parameter(kw, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        WaypointEnv(**kw)


def test_lazy_export():
    """`import biofoil` does not import gymnasium; biofoil.WaypointEnv is the class."""
    import subprocess
    import sys

    code = ("import sys, biofoil; a = 'gymnasium' in sys.modules; "
            "from biofoil.envs import WaypointEnv; "
            "print(a, biofoil.WaypointEnv is WaypointEnv)")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=60)
    assert p.stdout.split() == ["False", "True"], p.stderr


def test_lost_vehicle_terminates_with_the_penalty():
    env = WaypointEnv(TINY, path=STRAIGHT, control_interval_s=0.05, speed_c=1.5,
                      max_error_c=1e-3, diverge_penalty=7.0)
    env.reset(seed=0)
    total_steps = 0
    while True:
        _, r, term, trunc, info = env.step(np.array([1.0]))   # full deflection: leaves the line
        total_steps += 1
        if term or trunc:
            break
    assert term and not trunc and info["lost"] and not info["completed"]
    assert info["error_c"] > 1e-3 and r < -7.0
    with pytest.raises(ConfigError, match="max_error_c"):
        WaypointEnv(TINY, path=STRAIGHT, max_error_c=-1.0)
