"""biofoil.envs.make_vector_env (issue [rl] item 4): gymnasium's AsyncVectorEnv of
WaypointEnv, one spawned worker process each, reproducible from the seed, bad input one
line, no worker left after close. Tiny settings (16 panels, dt = 0.01 s) keep it fast."""

import os

import numpy as np
import pytest

from biofoil.config import ConfigError
from biofoil.envs import WaypointEnv, make_vector_env

KW = {"case": {"body": {"n_panels": 16}, "solver": {"dt": 0.01}}, "control_interval_s": 0.05}


def _children() -> set[int]:
    """This process's spawned multiprocessing workers (not the resource tracker)."""
    me = str(os.getpid())
    out = set()
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as f:
                    ppid = f.read().rsplit(")", 1)[1].split()[1]
                with open(f"/proc/{d}/cmdline", "rb") as f:
                    spawned = b"spawn_main" in f.read()
            except OSError:
                continue
            if ppid == me and spawned:
                out.add(int(d))
    return out


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="needs /proc to list child processes")
def test_async_vector_env_matches_the_single_envs_and_leaves_no_worker():
    before = _children()
    env = make_vector_env(2, **KW)
    try:
        assert len(_children() - before) == 2
        obs, _ = env.reset(seed=11)
        actions = np.array([[0.4], [-0.7]], dtype=np.float32)
        o2, r2, term, trunc, _ = env.step(actions)
    finally:
        env.close()
    for i in range(2):                      # sub-env i is seeded seed + i (gymnasium's rule)
        single = WaypointEnv(**KW)
        o, _ = single.reset(seed=11 + i)
        np.testing.assert_array_equal(obs[i], o)
        o, r, *_ = single.step(actions[i])
        np.testing.assert_allclose(o2[i], o, rtol=0, atol=1e-6)
        assert r2[i] == pytest.approx(r, abs=1e-9)
    assert not obs[0].tolist() == obs[1].tolist()   # two seeds, two paths
    assert _children() - before == set()


def test_sync_vector_env_and_bad_input():
    env = make_vector_env(1, asynchronous=False, **KW)
    obs, _ = env.reset(seed=2)
    assert obs.shape == (1, 8)
    env.close()
    with pytest.raises(ConfigError, match="n_envs"):
        make_vector_env(0, **KW)
    with pytest.raises(ConfigError, match="ramp"):       # bad kwargs fail here, not in a worker
        make_vector_env(2, ramp="sideways", **KW)
