"""The Gymnasium environment ``biofoil/Waypoint-v0`` (the ``[rl]`` extra).

``import biofoil.envs`` checks that gymnasium is installed (an ImportError naming
``pip install 'biofoil[rl]'`` otherwise) and registers the environment; the implementation is
:mod:`biofoil.apps.gym_env` (docs/envs.md); its vectorised forms, one process per core, are
:func:`make_vector_env` (gymnasium's vector API) and :func:`make_sb3_vec_env`
(stable-baselines3's SubprocVecEnv), in :mod:`biofoil.apps.gym_vector`.
"""

from __future__ import annotations

try:
    import gymnasium as _gym
except ImportError:  # pragma: no cover - exercised by tests/test_extras.py in a subprocess
    raise ImportError("biofoil.envs needs gymnasium, which is in the 'rl' extra: "
                      "pip install 'biofoil[rl]'") from None

from .apps.gym_env import ENV_ID, OBS_NAMES, PATH_FAMILIES, RAMPS, WaypointEnv, random_path
from .apps.gym_vector import make_sb3_vec_env, make_vector_env

__all__ = ["ENV_ID", "OBS_NAMES", "PATH_FAMILIES", "RAMPS", "WaypointEnv", "make_sb3_vec_env",
           "make_vector_env", "random_path"]

if ENV_ID not in _gym.registry:
    _gym.register(id=ENV_ID, entry_point="biofoil.envs:WaypointEnv")
