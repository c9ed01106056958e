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

A seed whose ``done.json`` exists is not run again (resume); a seed that was interrupted
restarts, its rows kept aside as ``curve.interrupted-N.csv`` (PPO's state is not saved
mid-run). Ctrl-C stops the run, keeping the finished seeds and the rows written so far; every
file is written atomically. ``DIR/options.json`` holds the options: another ``--steps`` or
``--eval-every`` (or another version's settings) in the same DIR is a one-line error. Needs
the ``[rl]`` extra (stable-baselines3 and PyTorch): an ImportError naming it otherwise.
"""

from __future__ import annotations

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

    from ..io import write_text_atomic
    from .gym_vector import make_sb3_vec_env

    d = out / f"seed_{seed}"
    done_file = d / "done.json"
    if done_file.is_file():
        return json.loads(done_file.read_text())
    d.mkdir(parents=True, exist_ok=True)
    curve = d / "curve.csv"
    restarts = sorted(d.glob("curve.interrupted-*.csv"))
    if curve.is_file():       # an interrupted attempt: its rows are kept aside, it restarts
        curve.replace(d / f"curve.interrupted-{len(restarts) + 1}.csv")
    torch.set_num_threads(1)
    env = make_sb3_vec_env(n_envs, **ENV)
    lines = [",".join(CURVE_COLUMNS)]
    write_text_atomic(curve, lines[0] + "\n")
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
        lines.append(",".join(str(v) for v in vals))
        write_text_atomic(curve, "\n".join(lines) + "\n")     # every row kept, whole file
        if np.isfinite(ev["eval_rms_c"]) and ev["eval_rms_c"] < state["best"]:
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
    best = float(state["best"]) if np.isfinite(state["best"]) else None
    summary = {"seed": seed, "steps": steps, "best_eval_rms_c": best,
               "wall_s": round(time.perf_counter() - state["t0"], 1),
               "restarts": len(list(d.glob("curve.interrupted-*.csv")))}
    write_text_atomic(done_file, json.dumps(summary, indent=1))
    return summary


def train(out, seeds=(0, 1, 2), steps: int = 100_000, eval_every: int = 10_000,
          n_envs: int | None = None, progress=None) -> dict:
    """Train every seed (resumable), then copy the best seed's best policy to
    ``out / "policy.json"``, draw ``learning_curves.png`` (:func:`plot_curves`) and write
    ``summary.json`` (with the curves' mean and spread, :func:`curves`)."""
    from ..io import write_text_atomic

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    check_options(out, steps, eval_every)
    rows = [train_seed(out, s, steps, eval_every, n_envs, progress) for s in seeds]
    ok = [r for r in rows if r["best_eval_rms_c"] is not None]
    summary = {"seeds": rows, "best_seed": None, "eval_arcs": EVAL_ARCS, "env": ENV,
               "ppo": PPO}
    if ok:
        best = min(ok, key=lambda r: r["best_eval_rms_c"])
        summary["best_seed"] = best["seed"]
        src = out / f"seed_{best['seed']}" / "policy.json"
        write_text_atomic(out / "policy.json", src.read_text())
    summary["curves"] = curves(out)
    plot_curves(out, out / "learning_curves.png")
    write_text_atomic(out / "summary.json", json.dumps(summary, indent=1))
    return summary


def options_record(steps: int, eval_every: int) -> dict:
    """What decides a seed's result: the budget, the environment, PPO's settings and the
    evaluation arcs (DIR/options.json)."""
    return json.loads(json.dumps({"steps": steps, "eval_every": eval_every, "env": ENV,
                                  "ppo": PPO, "eval_arcs": EVAL_ARCS}))


def check_options(out: Path, steps: int, eval_every: int) -> None:
    """Write DIR/options.json, or check it: a directory trained with other options is a
    ConfigError naming the first that differs (its finished seeds would not compare)."""
    from ..config import ConfigError
    from ..io import write_text_atomic

    rec, f = options_record(steps, eval_every), out / "options.json"
    if not f.is_file():
        write_text_atomic(f, json.dumps(rec, indent=1))
        return
    try:
        old = json.loads(f.read_text())
    except (OSError, ValueError):
        raise ConfigError(f"{f}: not an options file of biofoil rl-train") from None
    flags = {"steps": "--steps", "eval_every": "--eval-every"}
    for k, v in rec.items():
        if old.get(k) != v:
            raise ConfigError(f"{flags.get(k, k)}: {out} was trained with {k} = {old.get(k)!r},"
                              f" not {v!r}; use another directory")


def curves(out) -> dict:
    """The seeds' learning curves of DIR (seed_S/curve.csv) on their common steps: for each
    step the mean, min and max over seeds of ``eval_rms_c`` and ``mean_reward``."""
    import csv

    rows = {}
    for f in sorted(Path(out).glob("seed_*/curve.csv")):
        with f.open() as fh:
            for r in csv.DictReader(fh):
                rows.setdefault(int(r["steps"]), {})[int(r["seed"])] = (
                    float(r["eval_rms_c"]), float(r["mean_reward"]))
    n = max((len(v) for v in rows.values()), default=0)
    steps = sorted(k for k, v in rows.items() if len(v) == n)
    out_d = {"steps": steps, "seeds": n}
    for i, name in enumerate(("eval_rms_c", "mean_reward")):
        vals = np.array([[v[i] for v in rows[k].values()] for k in steps]).reshape(len(steps), n)
        out_d[name] = {"mean": np.nanmean(vals, 1).tolist(), "min": np.nanmin(vals, 1).tolist(),
                       "max": np.nanmax(vals, 1).tolist()}
    return out_d


def plot_curves(out, png) -> Path:
    """learning_curves.png: the evaluation rms [c] (log scale) and the mean episode return
    against environment steps, the mean over seeds with their spread (min to max)."""
    from .plotting import pyplot, save_figure

    c = curves(out)
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for ax, key, label in ((axes[0], "eval_rms_c", "evaluation arcs: mean rms error [c]"),
                           (axes[1], "mean_reward", "mean episode return")):
        d = c[key]
        ax.fill_between(c["steps"], d["min"], d["max"], alpha=0.3, label="min-max over seeds")
        ax.plot(c["steps"], d["mean"], "o-", label=f"mean of {c['seeds']} seeds")
        ax.set(xlabel="environment steps (0.25 s actions)", ylabel=label)
        ax.grid(alpha=0.3)
        ax.legend()
    axes[0].set_yscale("log")
    return save_figure(fig, Path(png), dpi=110)
