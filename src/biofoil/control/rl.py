"""The learned policy, the ``"rl"`` controller (issue [rl] item 5; docs/envs.md "A learned
policy"): a multilayer perceptron trained by reinforcement learning on
:class:`biofoil.apps.gym_env.WaypointEnv` (biofoil.apps.rl_train), flown with NumPy alone.

The policy maps the environment's observation vector (:func:`features`, the one
implementation the environment and this controller share: the signed cross-track distance,
the look-ahead point in body axes, the speed, the heading error, the trailing-edge angle and
rate, the yaw rate; apps.gym_env's docstring gives the table) to the action a in [-1, 1],
the trailing-edge command a * max_te. Its file is JSON (weights as nested lists, portable,
no deep-learning library needed to read it), written by :meth:`Policy.save` and read by
:func:`load`:

    {"format": 1, "kind": "mlp", "layers": [{"weight": [[...]], "bias": [...],
     "activation": "tanh" | "relu" | "identity"}, ...], "output": "clip" | "tanh",
     "meta": {"lookahead_s": ..., "control_interval_s": ..., "algorithm": ..., ...}}

(weight (out, in): y = act(W x + b), torch's nn.Linear layout). "clip" is PPO's
deterministic action (the Gaussian mean, clipped to the action space), "tanh" SAC's.

Control level: numpy only.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..defaults import DATA_DIR, wrap_angle
from .mlp import ModelError

FORMAT = 1
SHIPPED = DATA_DIR / "rl_policy.json"
ACTIVATIONS = {"tanh": np.tanh, "relu": lambda z: np.maximum(z, 0.0), "identity": lambda z: z}
# the observation's bounds (apps.gym_env's table): e, dx, dy [c]; V [c/s]; heading error / pi;
# theta_TE / max; rate / max; yaw rate (clockwise) / pi
OBS_LOW = np.array([-10, -10, -10, 0, -1, -1, -1, -2], dtype=np.float32)
OBS_HIGH = np.array([10, 10, 10, 10, 1, 1, 1, 2], dtype=np.float32)


def features(X, theta: float, omega: float, speed: float, speed_water: float, path,
             s: float, e: float, lookahead_s: float, bias: float, rate: float,
             limits: tuple[float, float], chord: float) -> list[float]:
    """The observation vector's 8 components, unclipped (apps.gym_env's table): ``X`` (2,)
    [m] the centre of mass, ``theta`` [rad] the pitch (the nose points along
    (-cos, -sin)), ``omega`` [rad/s] the yaw rate (CCW), ``speed`` [m/s] over ground,
    ``speed_water`` [m/s] through the water (the look-ahead distance speed_water *
    lookahead_s), ``path`` a Path2D, ``s`` [m] the tracked arc length, ``e`` [m] the
    cross-track distance (positive left of the path), ``bias`` [rad] the trailing-edge angle
    (the steering bias with a gait), ``rate`` [rad/s] its mean rate over the last interval,
    ``limits`` (max angle, max rate)."""
    X = np.asarray(X, dtype=float)
    fwd = np.array([-math.cos(theta), -math.sin(theta)])   # the nose direction
    ey = np.array([-math.sin(theta), math.cos(theta)])     # body y_b (starboard)
    tgt = path.point(min(path.length, s + speed_water * lookahead_s))
    T = path.tangent(s)
    herr = -wrap_angle(math.atan2(T[1], T[0]) - math.atan2(fwd[1], fwd[0]))
    c = chord
    return [e / c, float((tgt - X) @ fwd) / c, float((tgt - X) @ ey) / c, speed / c,
            herr / math.pi, bias / limits[0], rate / limits[1], -omega / math.pi]


class Policy:
    """A NumPy multilayer perceptron (module docstring): ``act(obs)`` -> a in [-1, 1]."""

    def __init__(self, layers: list[tuple[np.ndarray, np.ndarray, str]], output: str = "clip",
                 meta: dict | None = None):
        if output not in ("clip", "tanh"):
            raise ModelError(f"policy output {output!r}: expected 'clip' or 'tanh'")
        if not layers:
            raise ModelError("policy: no layers")
        for W, b, act in layers:
            if act not in ACTIVATIONS:
                raise ModelError(f"policy activation {act!r}: expected one of "
                                 f"{sorted(ACTIVATIONS)}")
            if W.ndim != 2 or b.shape != (W.shape[0],):
                raise ModelError(f"policy layer shapes {W.shape} and {b.shape} do not match")
            if not (np.all(np.isfinite(W)) and np.all(np.isfinite(b))):
                raise ModelError("policy: a weight is not finite")
        for (W0, _, _), (W1, _, _) in zip(layers[:-1], layers[1:], strict=True):
            if W1.shape[1] != W0.shape[0]:
                raise ModelError(f"policy layers {W0.shape} then {W1.shape} do not chain")
        if layers[-1][0].shape[0] != 1:
            raise ModelError(f"policy: {layers[-1][0].shape[0]} outputs, expected 1 (the "
                             "steering action)")
        meta = dict(meta or {})
        for k in ("lookahead_s", "control_interval_s"):
            v = meta.get(k)
            if v is not None and not (isinstance(v, int | float) and not isinstance(v, bool)
                                      and math.isfinite(v) and v > 0):
                raise ModelError(f"policy meta {k}: expected a positive number, got {v!r}")
        self.layers, self.output, self.meta = layers, output, meta

    @property
    def n_inputs(self) -> int:
        return self.layers[0][0].shape[1]

    def act(self, obs) -> np.ndarray:
        """The deterministic action(s) for observation(s) (..., n_inputs)."""
        z = np.asarray(obs, dtype=float)
        for W, b, a in self.layers:
            z = ACTIVATIONS[a](z @ W.T + b)
        return np.tanh(z) if self.output == "tanh" else np.clip(z, -1.0, 1.0)

    def to_dict(self) -> dict:
        return {"format": FORMAT, "kind": "mlp", "output": self.output, "meta": self.meta,
                "layers": [{"weight": W.tolist(), "bias": b.tolist(), "activation": a}
                           for W, b, a in self.layers]}

    def save(self, path) -> Path:
        """Write the JSON file atomically (biofoil.io.write_text_atomic)."""
        from ..io import write_text_atomic

        return write_text_atomic(path, json.dumps(self.to_dict()))


def from_dict(d: dict, where: str = "policy") -> Policy:
    if not isinstance(d, dict):
        raise ModelError(f"{where}: not a biofoil policy file (a JSON object expected)")
    if d.get("format") != FORMAT or d.get("kind") != "mlp":
        raise ModelError(f"{where}: not a biofoil policy file (format {FORMAT}, kind mlp)")
    try:
        layers = [(np.asarray(L["weight"], float), np.asarray(L["bias"], float),
                   str(L["activation"])) for L in d["layers"]]
        return Policy(layers, d.get("output", "clip"), d.get("meta"))
    except ModelError as exc:
        raise ModelError(f"{where}: {exc}") from None
    except (KeyError, TypeError, ValueError) as exc:
        raise ModelError(f"{where}: not a biofoil policy file ({exc.__class__.__name__}: "
                         f"{exc})") from None


def load(path) -> Policy:
    """Read a policy file (ModelError, one line naming the file, if it is not one)."""
    p = Path(path)
    try:
        d = json.loads(p.read_text())
    except FileNotFoundError:
        raise ModelError(f"{p}: policy file not found") from None
    except (OSError, ValueError) as exc:
        raise ModelError(f"{p}: not a policy file ({exc.__class__.__name__})") from None
    return from_dict(d, str(p))


class RlController:
    """The learned policy as a navigation controller (control.protocol): the observation
    vector from the navigation observation (:func:`features`, with the trailing-edge rate
    over the last sampling interval from its own memory), the command a * max_te."""

    name = "rl"

    def __init__(self, policy: Policy, lookahead_s: float):
        self.policy, self.lookahead_s = policy, float(lookahead_s)
        self.reset()

    @classmethod
    def from_context(cls, ctx, key: str = "navigation.controller", **options):
        from ..config import ConfigError

        if options:
            raise ConfigError(f"{key}: rl takes no options (got {sorted(options)})")
        where = ctx.model or SHIPPED
        try:
            pol = load(where)
        except ModelError as exc:
            raise ConfigError(f"{key}: rl: {exc}") from None
        la = float(pol.meta.get("lookahead_s", ctx.lookahead_s))
        if pol.n_inputs != len(OBS_LOW):
            raise ConfigError(f"{key}: rl: {where} takes {pol.n_inputs} inputs, the "
                              f"controller gives {len(OBS_LOW)}")
        ci = pol.meta.get("control_interval_s")
        if ci is not None and abs(ci - ctx.sampling_s) > 1e-9:
            # its rate input and its commands' pace are those of its training interval
            raise ConfigError(f"{key}: rl: {where} was trained with actions every {ci:g} s; "
                              f"navigation.sampling_s is {ctx.sampling_s:g} s")
        return cls(pol, la)

    def reset(self) -> None:
        self._last: tuple[float, float] | None = None     # (t, theta_TE) at the last call

    def vector(self, obs: dict) -> np.ndarray:
        """The clipped observation vector of a navigation observation."""
        t, bias = obs["t"], obs["theta_te"]
        rate = 0.0
        if self._last is not None and t > self._last[0]:
            rate = (bias - self._last[1]) / (t - self._last[0])
        self._last = (t, bias)
        f = features(obs["x"], obs["theta"], obs["omega"], obs["speed"],
                     obs.get("speed_water", obs["speed"]), obs["path"], obs["s"],
                     obs["cross_track"], self.lookahead_s, bias, rate,
                     (max(obs["max_te"], 1e-9), max(obs["max_te_rate"], 1e-9)), obs["chord"])
        f = np.nan_to_num(np.asarray(f), nan=0.0, posinf=1e3, neginf=-1e3)
        return np.clip(f, OBS_LOW, OBS_HIGH)

    def act(self, obs: dict) -> float:
        a = float(np.ravel(self.policy.act(self.vector(obs)))[0])
        return a * obs["max_te"]
