"""`biofoil rl-train -o DIR`: train the learned policy with PPO, one seed after another,
resumable by seed (apps.rl_train; docs/envs.md "A learned policy"). Needs the ``[rl]`` extra
(stable-baselines3, PyTorch): without it, one line naming the extra, exit 2."""

from __future__ import annotations

from pathlib import Path

import typer

from ..io import json_text
from .cli_output import Out, check_writable, command, fail


def _seeds(text: str) -> tuple[int, ...]:
    from ..config import ConfigError

    try:
        vals = tuple(int(s) for s in text.split(","))
    except ValueError:
        raise ConfigError(f"--seeds: expected comma-separated integers, got {text!r}") from None
    if len(set(vals)) != len(vals) or any(v < 0 for v in vals):
        raise ConfigError(f"--seeds: each seed once and >= 0 (got {text!r})")
    return vals


@command
def rl_train(out: Out, output: Path = typer.Option(..., "-o", "--output",
                                                   help="Output directory"),
             steps: int = typer.Option(100_000, "--steps", help="Environment steps (actions) "
                                       "per seed"),
             seeds: str = typer.Option("0,1,2", "--seeds", help="Comma-separated seeds"),
             eval_every: int = typer.Option(10_000, "--eval-every", help="Steps between "
                                            "learning-curve rows (the policy flown on the "
                                            "evaluation arcs)"),
             envs: int | None = typer.Option(None, "--envs", help="Worker processes "
                                             "(default: one per core)"),
             json_out: bool = typer.Option(False, "--json", help="Print summary.json")):
    """Train the 'rl' controller's policy (PPO on biofoil/Waypoint-v0), resumable.

    Writes DIR/seed_S/curve.csv (steps, mean reward, evaluation rms), DIR/seed_S/policy.json
    (the seed's best), DIR/policy.json (the best seed's best) and DIR/summary.json. Fly it
    with `biofoil navigate CASE --controller rl --model DIR/policy.json`."""
    from ..config import ConfigError

    seed_list = _seeds(seeds)
    for name, v, lo in (("--steps", steps, 1), ("--eval-every", eval_every, 1),
                        ("--envs", envs if envs is not None else 1, 1)):
        if v < lo:
            raise ConfigError(f"{name}: must be >= {lo} (got {v})")
    from .rl_train import check_options

    if (output / "options.json").is_file():
        check_options(output, steps, eval_every)     # other options: exit 2, nothing written
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        fail("rl-train needs stable-baselines3 and PyTorch, which are in the 'rl' extra: "
             "pip install 'biofoil[rl]'", 2)
    check_writable(output, directory=True)
    from ..io import directory_lock
    from .cli_output import interrupted
    from .rl_train import train

    say = out.detail if json_out else out.info
    try:
        with directory_lock(output, "biofoil rl-train"):
            summary = train(output, seed_list, steps, eval_every, envs,
                            lambda s, n, r: say(f"seed {s}: {n} of {steps} steps "
                                                f"({100 * n / steps:.0f} %), evaluation rms "
                                                f"{r:.4f} c"))
    except KeyboardInterrupt as exc:
        interrupted(exc, f"finished seeds and the curve rows so far are kept in {output}; "
                    "re-run the same command to resume (an unfinished seed restarts)")
    out.wrote(output)
    if json_out:
        print(json_text(summary))
    else:
        for r in summary["seeds"]:
            b = r["best_eval_rms_c"]
            out.info(f"seed {r['seed']}: best evaluation rms "
                     f"{'none finite' if b is None else f'{b:.4f} c'} ({r['steps']} steps, "
                     f"{r['wall_s']:.0f} s)")
