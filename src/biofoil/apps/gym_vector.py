"""Vectorised environments on every core (issue [rl] item 4): ``biofoil.envs.make_vector_env``
(gymnasium's vector API, ``gymnasium.vector.AsyncVectorEnv``) and ``make_sb3_vec_env``
(stable-baselines3's ``SubprocVecEnv``, which SB3's algorithms take directly; SB3 2.x does
not take a gymnasium VectorEnv). docs/envs.md.

Each sub-environment runs :class:`biofoil.apps.gym_env.WaypointEnv` in its own process,
started by "spawn" (no fork of a parent that holds numba's thread pool or a BLAS pool), set up
like a batch worker (:func:`biofoil.studies.batch.init_worker`): single-threaded compiled
kernels and BLAS (one process per core beats threads in every process; docs/performance.md),
Ctrl-C left to the parent, and a watch on the parent's process id so that a worker exits
within half a second of its parent dying, even by SIGKILL: no worker outlives its parent.

Sub-environment i is seeded ``seed + i`` at the first reset when ``seed`` is given (gymnasium's
own convention for a list of seeds), so a vectorised run is reproducible.
"""

from __future__ import annotations

import os


class _EnvFactory:
    """A picklable ``() -> WaypointEnv`` that sets the worker process up first (module
    docstring); ``parent`` is the process id of the process that built the vector env."""

    def __init__(self, kwargs: dict, parent: int, worker_setup: bool = True):
        self.kwargs, self.parent, self.worker_setup = dict(kwargs), parent, worker_setup

    def __call__(self):
        if self.worker_setup and os.getpid() != self.parent:
            from ..studies.batch import init_worker

            init_worker(ignore_sigint=True, parent=self.parent)
        from .gym_env import WaypointEnv

        return WaypointEnv(**self.kwargs)


def _check_n(n_envs, caller: str) -> int:
    from ..config import ConfigError

    if isinstance(n_envs, bool) or not isinstance(n_envs, int) or n_envs < 1:
        raise ConfigError(f"{caller}: n_envs: expected an integer >= 1, got {n_envs!r}")
    return n_envs


def default_n_envs() -> int:
    """The cores this process may use (os.sched_getaffinity where it exists)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover (macOS, Windows)
        return max(1, os.cpu_count() or 1)


def make_vector_env(n_envs: int | None = None, asynchronous: bool = True, **env_kwargs):
    """A ``gymnasium.vector.VectorEnv`` of ``n_envs`` (default: one per core)
    :class:`WaypointEnv` (keyword arguments ``env_kwargs``, e.g. ``case=``,
    ``control_interval_s=``): ``AsyncVectorEnv`` (one "spawn" process each, module docstring)
    or, with ``asynchronous=False``, ``SyncVectorEnv`` in this process (for debugging).
    Autoreset is gymnasium's default (next-step). Close it with ``close()`` (or a ``with``
    block); its workers also end with this process."""
    import gymnasium as gym

    n = _check_n(default_n_envs() if n_envs is None else n_envs, "make_vector_env")
    _EnvFactory(env_kwargs, os.getpid(), worker_setup=False)().close()  # bad kwargs: here
    fns = [_EnvFactory(env_kwargs, os.getpid(), worker_setup=asynchronous) for _ in range(n)]
    if not asynchronous:
        return gym.vector.SyncVectorEnv(fns)
    return gym.vector.AsyncVectorEnv(fns, context="spawn", daemon=True)


def make_sb3_vec_env(n_envs: int | None = None, **env_kwargs):
    """stable-baselines3's ``SubprocVecEnv`` of ``n_envs`` (default: one per core)
    :class:`WaypointEnv`, the same workers as :func:`make_vector_env` (needs the ``[rl]``
    extra's stable-baselines3: an ImportError naming it otherwise)."""
    try:
        from stable_baselines3.common.vec_env import SubprocVecEnv
    except ImportError:
        raise ImportError("make_sb3_vec_env needs stable-baselines3, which is in the 'rl' "
                          "extra: pip install 'biofoil[rl]'") from None
    n = _check_n(default_n_envs() if n_envs is None else n_envs, "make_sb3_vec_env")
    _EnvFactory(env_kwargs, os.getpid(), worker_setup=False)().close()
    return SubprocVecEnv([_EnvFactory(env_kwargs, os.getpid()) for _ in range(n)],
                         start_method="spawn")
