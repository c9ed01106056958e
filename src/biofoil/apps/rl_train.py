"""Training the learned policy (issue [rl] item 5; docs/envs.md "A learned policy"):
``biofoil rl-train -o DIR`` runs PPO (Schulman et al. 2017, stable-baselines3) on
:class:`biofoil.apps.gym_env.WaypointEnv` for each seed, one worker process per core
(:func:`biofoil.apps.gym_vector.make_sb3_vec_env`), and writes for each seed its learning
curve and its best policy as a NumPy-readable JSON file (:class:`biofoil.control.rl.Policy`).

Settings (:data:`ENV`, :data:`PPO`; docs/envs.md gives the reasons): the solver coarser than
the navigation defaults (20 panels, dt = 0.01 s, 25 solver steps per 0.25 s action) to keep
training affordable on two cores, random arcs and waypoint paths 8-20 chords long at 1.2-2.2
chords per second, episodes ended as lost beyond 5 c of the path. Every ``eval_every``
environment steps the policy is exported and flown on :data:`EVAL_ARCS` (arcs of the error
map, unseen in training since the training arcs are drawn at random radii, at the training
settings, errors sampled once per action): the curve's ``eval_rms_c`` is their mean rms path
error [c]; ``mean_reward`` is the mean return of the episodes finished since the last row.
The best policy of a seed is the one with the lowest ``eval_rms_c``.

A seed whose ``done.json`` exists is not run again (resume); Ctrl-C stops the run, keeping
the finished seeds and the rows written so far. Needs the ``[rl]`` extra
(stable-baselines3 and PyTorch): an ImportError naming it otherwise.
"""

from __future__ import annotations

import csv
import json
import time
from pathlib import Path

import numpy as np

from ..control.path import arc_points
from ..control.rl import Policy
from ..defaults import PAPER

C = PAPER.chord
ENV = {"case": {"body": {"n_panels": 20}, "solver": {"dt": 0.01}}, "max_error_c": 5.0,
       "speed_c": (1.2, 2.2)}
PPO = {"n_steps": 512, "batch_size": 128, "n_epochs": 10, "gamma": 0.98,
       "gae_lambda": 0.95, "learning_rate": 3e-4, "clip_range": 0.2, "ent_coef": 0.0,
       "policy_kwargs": {"net_arch": [64, 64], "log_std_init": -1.0}}
EVAL_ARCS = tuple((R, V) for R in (4.0, 8.0, 16.0, 32.0) for V in (1.2, 2.2))
CURVE_COLUMNS = ("seed", "steps", "wall_s", "episodes", "mean_reward", "eval_rms_c",
                 "eval_max_c")


def policy_from_sb3(model, meta: dict) -> Policy:
    """The deterministic actor of an SB3 PPO model (MlpPolicy: the policy network's Linear
    layers with their activation, then the action net; the action is the Gaussian's mean,
    clipped) as a :class:`Policy`."""
    import torch

    pol = model.policy
    act = {torch.nn.Tanh: "tanh", torch.nn.ReLU: "relu"}
    layers, mods = [], list(pol.mlp_extractor.policy_net)
    for i, m in enumerate(mods):
        if isinstance(m, torch.nn.Linear):
            nxt = mods[i + 1] if i + 1 < len(mods) else None
            name = act.get(type(nxt), "identity")
            layers.append((m.weight.detach().cpu().numpy().astype(float),
                           m.bias.detach().cpu().numpy().astype(float), name))
    an = pol.action_net
    layers.append((an.weight.detach().cpu().numpy().astype(float),
                   an.bias.detach().cpu().numpy().astype(float), "identity"))
    return Policy(layers, "clip", meta)


def evaluate(policy: Policy, env_kwargs: dict | None = None) -> dict:
    """Fly ``policy`` on :data:`EVAL_ARCS` (20 chords) in the environment: the mean over
    arcs of the rms and of the max path error [c] (errors sampled after each action)."""
    from .gym_env import WaypointEnv

    env = WaypointEnv(**{**ENV, **(env_kwargs or {})})
    rms, mx = [], []
    for R, V in EVAL_ARCS:
        obs, info = env.reset(seed=0, options={"path": arc_points(R * C, 20 * C, 0.5 * C),
                                               "speed_c": V})
        err, done = [], False
        while not done:
            obs, _, term, trunc, info = env.step(policy.act(obs).reshape(1))
            err.append(info["error_c"])
            done = term or trunc
        e = np.asarray(err)
        rms.append(float(np.sqrt(np.mean(e**2))))
        mx.append(float(e.max()))
    env.close()
    return {"eval_rms_c": float(np.mean(rms)), "eval_max_c": float(np.mean(mx))}


def _meta(seed: int, steps: int) -> dict:
    from .. import __version__

    return {"algorithm": "PPO (stable-baselines3)", "seed": seed, "steps": steps,
            "lookahead_s": PAPER.lookahead_s, "control_interval_s": PAPER.sampling_s,
            "env": {k: v for k, v in ENV.items()}, "ppo": PPO, "biofoil": __version__}


def train_seed(out: Path, seed: int, steps: int, eval_every: int, n_envs: int | None = None,
               progress=None) -> dict:
    """Train one seed (module docstring) into ``out / f"seed_{seed}"``; its summary."""
    import torch
    from stable_baselines3 import PPO as Ppo
    from stable_baselines3.common.callbacks import BaseCallback

    from .gym_vector import make_sb3_vec_env

    d = out / f"seed_{seed}"
    done_file = d / "done.json"
    if done_file.is_file():
        return json.loads(done_file.read_text())
    d.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)
    env = make_sb3_vec_env(n_envs, **ENV)
    curve = d / "curve.csv"
    with curve.open("w", newline="") as f:
        csv.writer(f).writerow(CURVE_COLUMNS)
    state = {"best": np.inf, "returns": [], "episodes": 0, "t0": time.perf_counter(),
             "next": eval_every}

    class Curve(BaseCallback):
        def _on_step(self) -> bool:
            for info in self.locals.get("infos", ()):
                if "episode" in info:
                    state["returns"].append(float(info["episode"]["r"]))
                    state["episodes"] += 1
            if self.num_timesteps >= state["next"]:    # one row per eval_every steps
                state["next"] += eval_every
                row(self.num_timesteps)
                state["last_row"] = self.num_timesteps
            return True

    def row(n: int) -> None:
        pol = policy_from_sb3(model, _meta(seed, n))
        ev = evaluate(pol)
        r = state["returns"]
        vals = (seed, n, round(time.perf_counter() - state["t0"], 1), state["episodes"],
                float(np.mean(r)) if r else float("nan"), ev["eval_rms_c"], ev["eval_max_c"])
        state["returns"] = []
        with curve.open("a", newline="") as f:
            csv.writer(f).writerow(vals)
        if ev["eval_rms_c"] < state["best"]:
            state["best"] = ev["eval_rms_c"]
            pol.save(d / "policy.json")
        if progress:
            progress(seed, n, ev["eval_rms_c"])

    from stable_baselines3.common.vec_env import VecMonitor

    venv = VecMonitor(env)
    model = Ppo("MlpPolicy", venv, seed=seed, verbose=0, device="cpu", **PPO)
    try:
        model.learn(total_timesteps=steps, callback=Curve())
        if state.get("last_row", 0) < steps:      # steps not a multiple of eval_every
            row(model.num_timesteps)
    finally:
        venv.close()
    policy_from_sb3(model, _meta(seed, steps)).save(d / "final.json")
    summary = {"seed": seed, "steps": steps, "best_eval_rms_c": float(state["best"]),
               "wall_s": round(time.perf_counter() - state["t0"], 1)}
    tmp = done_file.with_suffix(".tmp")
    tmp.write_text(json.dumps(summary, indent=1))
    tmp.replace(done_file)
    return summary


def train(out, seeds=(0, 1, 2), steps: int = 100_000, eval_every: int = 10_000,
          n_envs: int | None = None, progress=None) -> dict:
    """Train every seed (resumable), then copy the best seed's best policy to
    ``out / "policy.json"`` and write ``summary.json``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = [train_seed(out, s, steps, eval_every, n_envs, progress) for s in seeds]
    best = min(rows, key=lambda r: r["best_eval_rms_c"])
    src = out / f"seed_{best['seed']}" / "policy.json"
    (out / "policy.json").write_text(src.read_text())
    summary = {"seeds": rows, "best_seed": best["seed"], "eval_arcs": EVAL_ARCS,
               "env": ENV, "ppo": PPO}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    return summary
