"""Train a small SAC policy on biofoil/Waypoint-v0, then report its path error on the error
map's arcs (errormap.arc_points, R/c in RADII, V/c in SPEEDS, 20 chords long).

OPTIONAL, NOT RUN BY THE TESTS OR CI: needs the [rl] extra (pip install -e '.[rl]', which
brings stable-baselines3 and PyTorch).   python examples/train_sb3.py [TIMESTEPS] [MODEL.zip]
Training uses random waypoint paths only (no arcs), so the arcs are unseen. The flow solver
runs coarser than the defaults (20 panels, dt = 0.01 s) to keep training affordable on a
laptop CPU; the evaluation uses the same settings. Errors are sampled once per action.
"""

import sys

import numpy as np
from stable_baselines3 import SAC

from biofoil.envs import WaypointEnv
from biofoil.studies.errormap import RADII, SPEEDS, arc_points

C = 0.612                                              # the vehicle's chord [m]
CASE = {"body": {"n_panels": 20}, "solver": {"dt": 0.01}}
steps = int(sys.argv[1]) if len(sys.argv) > 1 else 20_000
out = sys.argv[2] if len(sys.argv) > 2 else "waypoint_sac.zip"

env = WaypointEnv(CASE, path_family="waypoints", ramp="max-rate")
model = SAC("MlpPolicy", env, learning_starts=500, batch_size=128, seed=0, verbose=0,
            policy_kwargs={"net_arch": [64, 64]})
model.learn(total_timesteps=steps, progress_bar=False)
model.save(out)

print(f"{'R/c':>5} {'V/c':>5} {'rms/c':>8} {'max/c':>8}  completed")
rms_all = []
for R in RADII:
    for V in SPEEDS:
        obs, info = env.reset(options={"path": arc_points(R * C, 20 * C, 0.5 * C),
                                       "speed_c": V})
        err, done = [], False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, term, trunc, info = env.step(action)
            err.append(info["error_c"])
            done = term or trunc
        e = np.asarray(err)
        rms_all.append(np.sqrt(np.mean(e**2)))
        print(f"{R:5g} {V:5g} {rms_all[-1]:8.4f} {e.max():8.4f}  {info['completed']}"
              f"{'  diverged' if info['diverged'] else ''}")
print(f"mean rms over the map: {np.mean(rms_all):.4f} c  ({steps} training steps)")
