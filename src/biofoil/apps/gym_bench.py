"""Environment throughput for `biofoil bench` (issue [rl] item 4): actions per second of
:class:`biofoil.apps.gym_env.WaypointEnv` at its defaults (the paper's vehicle, 40 panels,
dt = 0.0025 s, 0.25 s actions: 100 solver steps each), in one process quiet and with another
core busy, and of the vectorised env (biofoil.envs.make_vector_env, one worker per core).

Each figure runs whole episodes from a fixed seed with a proportional steering law (the
action e / c clipped, the observation's first component: the vehicle follows its path as a
learning policy would, and the wake grows as it does in training), counting actions over wall
time after one warm-up action
per environment (compilation and the first reset excluded). The busy core is a child process
spinning in a loop for the duration, ended in a ``finally`` (no process outlives the
figure; studies.bench_load.busy_core).
"""

from __future__ import annotations

import os
import time

import numpy as np

ENV_SEED = 3


def _policy(obs: np.ndarray) -> np.ndarray:
    """Steer toward the path: obs[..., 0] is the signed cross-track distance in chords
    (positive asks for a positive action, apps.gym_env)."""
    return np.clip(np.asarray(obs)[..., :1], -1.0, 1.0).astype(np.float32)


def single_env_rate(n_actions: int, **env_kwargs) -> dict:
    """Actions per second of one WaypointEnv in this process (module docstring)."""
    from .gym_env import WaypointEnv

    env = WaypointEnv(**env_kwargs)
    obs, _ = env.reset(seed=ENV_SEED)
    obs, *_ = env.step(_policy(obs))                       # warm-up
    done, k, episodes = False, 0, 1
    t0 = time.perf_counter()
    while k < n_actions:
        if done:
            obs, _ = env.reset()
            episodes += 1
        obs, _, term, trunc, _ = env.step(_policy(obs))
        done = term or trunc
        k += 1
    wall = time.perf_counter() - t0
    env.close()
    return {"actions": k, "wall_s": wall, "actions_per_s": k / wall, "episodes": episodes}


def vector_env_rate(n_actions: int, n_envs: int | None = None, **env_kwargs) -> dict:
    """Actions per second (all sub-environments together) of make_vector_env's
    AsyncVectorEnv, ``n_actions`` steps of every sub-environment."""
    from .gym_vector import make_vector_env

    env = make_vector_env(n_envs, **env_kwargs)
    try:
        obs, _ = env.reset(seed=ENV_SEED)
        obs, *_ = env.step(_policy(obs))                   # warm-up (compilation in workers)
        t0 = time.perf_counter()
        for _ in range(n_actions):
            obs, *_ = env.step(_policy(obs))
        wall = time.perf_counter() - t0
        n = env.num_envs
    finally:
        env.close()
    return {"n_envs": n, "actions": n * n_actions, "wall_s": wall,
            "actions_per_s": n * n_actions / wall}


def env_throughput(n_actions: int = 40) -> dict:
    """The figures of the module docstring: ``single`` quiet and ``single_busy`` with one
    core busy (their ratio ``busy_ratio``, target >= 0.8), ``vector`` (one worker per core),
    against the issue's target of 100 actions/s at the defaults; ``loadavg`` before."""
    from ..studies.bench_load import busy_core

    load = list(os.getloadavg())
    quiet = single_env_rate(n_actions)
    with busy_core():
        busy = single_env_rate(n_actions)
    vec = vector_env_rate(max(4, n_actions // 2))
    return {"single": quiet, "single_busy": busy,
            "busy_ratio": busy["actions_per_s"] / quiet["actions_per_s"],
            "vector": vec, "target_actions_per_s": 100.0, "loadavg": load}
