"""Interchangeable navigation controllers (issue 8).

A controller is any object with ``reset()`` and ``act(observation) -> theta_TE command
[rad]`` (:class:`Controller`). :func:`biofoil.control.navigation.navigate` calls ``reset()`` once,
then ``act`` at every sampling instant with the observation dict built by
:func:`biofoil.control.navigation.observation` (its docstring lists every key, with units and
frames). The command is clipped to +-``max_te`` and reached by a linear ramp over
Delta_T2 = 0.25 s (longer if the rate limit requires).

Built in, by name (:func:`make_controller`, case key ``navigation.controller``):

* ``"paper-nn"``: the paper's inverse network (:class:`biofoil.control.navigation.PaperController`).
* ``"los-pid"``: line-of-sight guidance with a PID course loop (:class:`LosPid`, Fossen 2011).
* ``"mpc"``: model-predictive control on a learned forward model (:class:`Mpc`,
  :mod:`biofoil.control.forward`).
* ``"module:Class"``: a user class, imported and built with ``Class.from_context(context,
  **options)`` if it has that classmethod, else ``Class(**options)``.

Equations, references and the tuning procedure: docs/controllers.md.
"""

from __future__ import annotations

import importlib
import inspect
import json
import math
import re
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ..config import ConfigError
from ..defaults import DATA_DIR

BUILTIN = ("paper-nn", "los-pid", "mpc")
_USER = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_][\w.]*$")


@runtime_checkable
class Controller(Protocol):
    """What :func:`biofoil.control.navigation.navigate` needs from a controller."""

    def reset(self) -> None:
        """Forget any memory (called once before a run)."""

    def act(self, observation: dict) -> float:
        """The trailing-edge command theta_TE,i+1 [rad] (positive turns the tail toward +y_b
        and the vehicle clockwise) for the observation at a sampling instant."""


@dataclass
class ControllerContext:
    """What a controller factory may use: the vehicle and navigation settings of the run."""

    chord: float = 0.612            # [m]
    lookahead_s: float = 1.0        # Delta_T1 of the look-ahead point [s]
    sampling_s: float = 0.25        # controller sampling interval [s]
    max_te: float = math.radians(30.0)        # [rad]
    max_te_rate: float = math.radians(240.0)  # [rad/s]
    model: str | None = None        # model file of the controller (paper-nn, mpc)

    @classmethod
    def from_case(cls, case, model: str | None = None) -> ControllerContext:
        """The context of a navigation case (a :class:`biofoil.config.NavCase`)."""
        nav, v = case.navigation, case.vehicle
        return cls(case.body.chord, nav.lookahead_s, nav.sampling_s,
                   math.radians(v.max_te_deg), math.radians(v.max_te_rate_deg_s),
                   model if model is not None else nav.model)


def check_name(name: str, key: str = "navigation.controller") -> str:
    """Raise ConfigError (one line naming ``key``) unless ``name`` is a built-in controller
    or of the form 'module:Class'; returns the name."""
    if name in BUILTIN or _USER.match(name or ""):
        return name
    raise ConfigError(f"{key}: unknown controller {name!r} (available: "
                      f"{', '.join(BUILTIN)}, or 'module:Class')")


def make_controller(name: str, context: ControllerContext | None = None,
                    options: dict[str, Any] | None = None,
                    key: str = "navigation.controller") -> Controller:
    """Build a controller by name. Bad names, options, model files or user classes raise
    ConfigError (one line naming ``key``)."""
    check_name(name, key)
    ctx = context or ControllerContext()
    opts = dict(options or {})
    if name == "paper-nn":
        from .network import ModelError, load, load_shipped
        from .paper import PaperController

        if opts:
            raise ConfigError(f"{key}: paper-nn takes no options (got {sorted(opts)})")
        try:
            net = load(ctx.model) if ctx.model else load_shipped()
        except ModelError as exc:
            raise ConfigError(str(exc)) from None
        return PaperController(net, ctx.lookahead_s, ctx.chord)
    if name == "los-pid":
        return LosPid.from_context(ctx, key=key, **opts)
    if name == "mpc":
        return Mpc.from_context(ctx, key=key, **opts)
    mod_name, cls_name = name.split(":", 1)
    try:
        obj: Any = importlib.import_module(mod_name)
        for part in cls_name.split("."):
            obj = getattr(obj, part)
    except ImportError as exc:
        raise ConfigError(f"{key}: cannot import module {mod_name!r} for {name!r} "
                          f"({exc.__class__.__name__}: {exc})") from None
    except AttributeError:
        raise ConfigError(f"{key}: module {mod_name!r} has no {cls_name!r}") from None
    try:
        if hasattr(obj, "from_context"):
            ctrl = obj.from_context(ctx, **opts)
        else:
            ctrl = obj(**opts)
    except TypeError as exc:
        raise ConfigError(f"{key}: cannot build {name!r}: {exc}") from None
    if not isinstance(ctrl, Controller) or not callable(getattr(ctrl, "act", None)):
        raise ConfigError(f"{key}: {name!r} is not a controller (needs reset() and "
                          "act(observation))")
    return ctrl


def _wrap(a: float) -> float:
    """Angle wrapped to (-pi, pi]."""
    return float(math.remainder(a, 2.0 * math.pi))


def _check_options(cls, opts: dict, key: str) -> None:
    allowed = set(inspect.signature(cls.__init__).parameters) - {"self"}
    bad = sorted(set(opts) - allowed)
    if bad:
        raise ConfigError(f"{key}: {cls.name} has no option {bad[0]!r} (options: "
                          f"{', '.join(sorted(allowed))})")
    for k, v in opts.items():
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ConfigError(f"{key}: {cls.name} option {k!r} must be a finite number "
                              f"(got {v!r})")


# --------------------------------------------------------------------------------------------
# LOS guidance + PID course loop
# --------------------------------------------------------------------------------------------
@dataclass
class LosPid:
    """Lookahead-based line-of-sight guidance with a PID course loop (Fossen 2011, Handbook
    of Marine Craft Hydrodynamics and Motion Control, Ch. 10 LOS steering, Ch. 12 PID).

    Guidance: chi_d = chi_p + atan(-e / Delta), with chi_p the path tangent angle, e the
    cross-track error (positive to the left of the path) and Delta = ``delta_c`` chords.
    Course loop (chi the direction of the velocity; gains scaled by V/c so that they are
    dimensionless), a turn-rate demand [rad/s]

        r_cmd = r_ff + kp (V/c) chi~ + ki (V/c)^2 int chi~ dt + kd (r_d - omega),
        chi~ = wrap(chi_d - chi),  r_ff = V kappa(s + ``preview_c`` c),
        r_d = r_ff - Delta V sin(chi - chi_p) / (Delta^2 + e^2)   (the rate of chi_d),

    turned into the trailing-edge command by the vehicle's measured steady-turn gain
    (a held deflection theta_TE turns at omega c / V = -theta_TE / ``k_te``):
    theta_TE = -k_te c r_cmd / V, clipped to +-max_te. Anti-windup: the integral stops
    growing while the command is saturated in the direction the error pushes it
    (conditional integration), and its contribution is bounded by max_te.
    """

    delta_c: float = 2.0
    kp: float = 1.0
    ki: float = 0.2
    kd: float = 0.0
    k_te: float = 0.71
    preview_c: float = 0.2
    max_te: float = math.radians(30.0)
    name: str = field(default="los-pid", init=False)

    def __post_init__(self):
        self.reset()

    @classmethod
    def from_context(cls, ctx: ControllerContext, key: str = "navigation.controller",
                     **options) -> LosPid:
        """The shipped (tuned) gains of data/los_pid.json, updated by ``options``."""
        _check_options(cls, options, key)
        gains = _merged_gains("los-pid", ctx, options)
        for k in ("delta_c", "k_te", "max_te"):
            if not gains[k] > 0:
                raise ConfigError(f"{key}: los-pid option {k!r} must be > 0 (got {gains[k]!r})")
        return cls(**gains)

    def reset(self) -> None:
        """Zero the integral (chi~ integrated over time [rad s]) and the clock."""
        self.integral = 0.0     # int chi~ dt [rad s]
        self._t_prev: float | None = None

    def act(self, obs: dict) -> float:
        """theta_TE command [rad] for an observation (the keys of
        :func:`biofoil.control.navigation.observation`; uses chord, speed, cross_track, path_angle,
        course, omega, s, t, sampling_s and path or curvature)."""
        c = obs["chord"]
        V = max(obs["speed"], 1e-6)
        e, chi_p = obs["cross_track"], obs["path_angle"]
        Delta = self.delta_c * c
        chi = obs["course"]
        chi_err = _wrap(chi_p + math.atan(-e / Delta) - chi)
        path = obs.get("path")
        if path is not None:
            kappa = float(path.signed_curvature(min(path.length, obs["s"]
                                                    + self.preview_c * c)))
        else:
            kappa = obs["curvature"]
        r_ff = V * kappa
        r_d = r_ff - Delta * V * math.sin(chi - chi_p) / (Delta**2 + e**2)
        dt = obs["sampling_s"] if self._t_prev is None else max(obs["t"] - self._t_prev, 0.0)
        self._t_prev = obs["t"]
        w = V / c
        gain = -self.k_te * c / V            # rad of trailing edge per rad/s of turn rate
        i_new = self.integral + chi_err * dt
        lim = self.max_te / max(abs(gain) * self.ki * w * w, 1e-12)
        i_new = float(np.clip(i_new, -lim, lim)) if self.ki > 0 else 0.0

        def command(i):
            r = r_ff + self.kp * w * chi_err + self.ki * w * w * i + self.kd * (r_d - obs["omega"])
            return gain * r

        u = command(i_new)
        if abs(u) > self.max_te and np.sign(u) == np.sign(gain * self.ki * chi_err):
            i_new = self.integral            # conditional integration (anti-windup)
            u = command(i_new)
        self.integral = i_new
        return float(np.clip(u, -self.max_te, self.max_te))


GAIN_KEYS = {"los-pid": ("delta_c", "kp", "ki", "kd", "k_te", "preview_c"),
             "mpc": ("horizon", "n_grid", "w_heading", "w_rate", "disturbance_gain")}


def gains_path(controller: str) -> Path:
    """The shipped gains file of a tunable controller (biofoil/data/los_pid.json, mpc.json)."""
    return DATA_DIR / f"{controller.replace('-', '_')}.json"


def load_gains(controller: str, path: str | Path | None = None,
               defaults_only: bool = False) -> dict:
    """The gains of ``controller`` ('los-pid' or 'mpc') from a gains file written by
    ``biofoil tune`` (default: the shipped one); the class defaults with ``defaults_only`` or
    if the shipped file is absent."""
    if defaults_only or (path is None and not gains_path(controller).is_file()):
        if controller == "los-pid":
            d = asdict(LosPid())
        else:
            d = {f.name: f.default for f in Mpc.__dataclass_fields__.values()}
        return {k: d[k] for k in GAIN_KEYS[controller]}
    p = Path(path) if path is not None else gains_path(controller)
    try:
        g = dict(json.loads(p.read_text())["gains"])
    except FileNotFoundError:
        raise ConfigError(f"{p}: gains file not found") from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ConfigError(f"{p}: not a gains file ({exc.__class__.__name__})") from None
    return {k: g[k] for k in GAIN_KEYS[controller] if k in g}


def _merged_gains(controller: str, ctx: ControllerContext, options: dict) -> dict:
    """The shipped gains updated by ``options``; ``max_te`` at most the vehicle's, the limit
    navigate() clips to (and so the anti-windup limit)."""
    gains = {**load_gains(controller), **options}
    gains["max_te"] = min(gains.get("max_te", ctx.max_te), ctx.max_te)
    return gains


def load_los_pid_gains(path: str | Path | None = None) -> dict:
    """The LOS-PID gains (see :func:`load_gains`)."""
    return load_gains("los-pid", path)


# --------------------------------------------------------------------------------------------
# MPC on the learned forward model
# --------------------------------------------------------------------------------------------
@dataclass
class Mpc:
    """Model-predictive control on the learned forward model (:mod:`biofoil.control.forward`).

    At each sampling instant it chains the model over ``horizon`` steps of Delta_T2 for
    candidate sequences (u_1 for the first sampling interval, u_2 held after it), from a
    coarse grid of ``n_grid`` x ``n_grid`` commands over +-max_te and then two finer grids
    around the best (each +-one step of the previous grid in 11 points), and returns the u_1
    of the sequence minimising

        J = sum_k (e_k / c)^2 + w_heading (chi~_H)^2
            + w_rate ((u_1 - theta_TE)^2 + (u_2 - u_1)^2) / max_te^2,

    e_k the signed distance of the predicted centre of mass from the path after step k and
    chi~_H the deviation of the predicted course over the last step (the direction of its
    displacement) from the path tangent there. Offset-free
    correction (a constant-disturbance model, Pannocchia & Rawlings 2003): the difference
    between the measured and the model's motion over the last interval (lateral
    displacement and pitch change per step) is low-pass filtered (exponential average with
    weight ``disturbance_gain`` on the newest) and added to every predicted step.
    """

    model: Any
    horizon: int = 4
    n_grid: int = 25
    w_heading: float = 0.02
    w_rate: float = 0.02
    disturbance_gain: float = 1.0
    max_te: float = math.radians(30.0)
    name: str = field(default="mpc", init=False)

    def __post_init__(self):
        self.reset()

    @classmethod
    def from_context(cls, ctx: ControllerContext, key: str = "navigation.controller",
                     **options) -> Mpc:
        """The shipped forward model (or ``ctx.model``) with ``options``."""
        from . import forward
        from .network import ModelError

        _check_options(cls, {k: v for k, v in options.items() if k != "model"}, key)
        if "model" in options:
            raise ConfigError(f"{key}: mpc: give the forward-model file as navigation.model")
        for k in ("horizon", "n_grid"):
            if k in options and (options[k] != int(options[k]) or options[k] < 2):
                raise ConfigError(f"{key}: mpc option {k!r} must be an integer >= 2 "
                                  f"(got {options[k]!r})")
            if k in options:
                options[k] = int(options[k])
        try:
            m = forward.load(ctx.model) if ctx.model else forward.load_shipped()
        except ModelError as exc:
            raise ConfigError(str(exc)) from None
        gains = _merged_gains("mpc", ctx, options)
        for k in ("w_heading", "w_rate"):
            if gains.get(k, 0.0) < 0:
                raise ConfigError(f"{key}: mpc option {k!r} must be >= 0 (got {gains[k]!r})")
        if not 0.0 <= gains.get("disturbance_gain", 0.0) <= 1.0:
            raise ConfigError(f"{key}: mpc option 'disturbance_gain' must be in [0, 1] "
                              f"(got {gains['disturbance_gain']!r})")
        return cls(m, **gains)

    def reset(self) -> None:
        """Zero the disturbance estimate and forget the last prediction."""
        self.bias = np.zeros(6)
        self._last: tuple | None = None   # (x, theta, V, prediction of the first step)

    # the model's outputs for every candidate, bias added
    def _chain(self, x0: np.ndarray, cmds: np.ndarray) -> np.ndarray:
        from .forward import chain

        return chain(self.model, np.repeat(x0[None, :], len(cmds), axis=0), cmds, self.bias)

    def cost(self, obs: dict, cmds: np.ndarray) -> np.ndarray:
        """J of each command sequence (n, horizon) [rad] from the observation."""
        path = obs["path"]
        c, V = obs["chord"], max(obs["speed"], 1e-6)
        dt2 = self.model.dt2
        th0 = obs["theta"]
        x0 = np.array([V * dt2 / c, obs["v_body"] / V, obs["omega"] * c / V,
                       obs["theta_te_prev"], obs["theta_te"], 0.0])
        pred = self._chain(x0, cmds)
        xb = np.array([math.cos(th0), math.sin(th0)])
        yb = np.array([-math.sin(th0), math.cos(th0)])
        pts = obs["x"] + V * dt2 * (pred[..., :1] * xb + pred[..., 1:2] * yb)  # (n, H, 2)
        e, ang = _path_errors(path, pts.reshape(-1, 2), obs["s"],
                              V * dt2 * self.horizon + 2.0 * c)
        e = e.reshape(pts.shape[:2])
        last = pts[:, -1] - (pts[:, -2] if self.horizon > 1 else obs["x"])
        chi = np.arctan2(last[:, 1], last[:, 0])     # predicted course over the last step
        dpsi = np.remainder(chi - ang.reshape(pts.shape[:2])[:, -1] + np.pi, 2 * np.pi) - np.pi
        # (u_1 - theta_TE)^2 + (u_2 - u_1)^2: u_1 the first command, u_2 the one held after
        # the first sampling interval (the last; equal to u_1 when that interval spans the
        # whole horizon)
        rate = (cmds[:, 0] - obs["theta_te"]) ** 2 + (cmds[:, -1] - cmds[:, 0]) ** 2
        return (np.sum((e / c) ** 2, axis=1) + self.w_heading * dpsi**2
                + self.w_rate * rate / self.max_te**2)

    def _sequences(self, u1: np.ndarray, u2: np.ndarray, per: int) -> np.ndarray:
        a, b = np.meshgrid(u1, u2, indexing="ij")
        a, b = a.ravel(), b.ravel()
        cmds = np.repeat(b[:, None], self.horizon, axis=1)
        cmds[:, :per] = a[:, None]
        return cmds

    def act(self, obs: dict) -> float:
        """theta_TE command [rad]: u_1 of the best sequence (see the class docstring) for an
        observation of :func:`biofoil.control.navigation.observation` (it needs ``path``)."""
        c, V = obs["chord"], max(obs["speed"], 1e-6)
        dt2 = self.model.dt2
        per = max(1, int(round(obs["sampling_s"] / dt2)))
        self._update_bias(obs, per)
        lim = self.max_te
        g = np.linspace(-lim, lim, self.n_grid)
        cmds = self._sequences(g, g, per)
        J = self.cost(obs, cmds)
        i = int(np.argmin(J))
        best, best_J = cmds[i], J[i]
        h = g[1] - g[0]
        for _ in range(2):      # two refinements, each 5x finer: +-h in 11 points
            f1 = np.clip(best[0] + np.linspace(-h, h, 11), -lim, lim)
            f2 = np.clip(best[-1] + np.linspace(-h, h, 11), -lim, lim)
            cmds2 = self._sequences(f1, f2, per)
            J2 = self.cost(obs, cmds2)
            j = int(np.argmin(J2))
            if J2[j] <= best_J:
                best, best_J = cmds2[j], J2[j]
            h /= 5.0
        u = float(best[0])
        # remember the first-interval prediction (without the bias) for the next update
        x0 = np.array([V * dt2 / c, obs["v_body"] / V, obs["omega"] * c / V,
                       obs["theta_te_prev"], obs["theta_te"], u])
        self._last = (np.asarray(obs["x"], float).copy(), obs["theta"], V, x0, per)
        return u

    def _update_bias(self, obs: dict, per: int) -> None:
        if self._last is None or self.disturbance_gain <= 0:
            return
        X0, th0, V0, x0, per0 = self._last
        m = self.model
        saved, self.bias = self.bias, np.zeros(6)
        pred = self._chain(x0, np.full((1, per0), x0[5]))[0, -1]
        self.bias = saved
        d = np.asarray(obs["x"], float) - X0
        c0, s0 = math.cos(th0), math.sin(th0)
        scale = V0 * m.dt2
        meas = np.array([(c0 * d[0] + s0 * d[1]) / scale, (-s0 * d[0] + c0 * d[1]) / scale,
                         obs["theta"] - th0])
        r = (meas - pred) / per0               # per step, against the unbiased model
        a = self.disturbance_gain
        self.bias[1] = (1.0 - a) * self.bias[1] + a * r[1]
        self.bias[2] = (1.0 - a) * self.bias[2] + a * r[2]


def _path_errors(path, pts: np.ndarray, s0: float, reach: float) -> tuple[np.ndarray,
                                                                           np.ndarray]:
    """(signed cross-track error [m], path tangent angle [rad]) of points (n, 2) [m] against
    the path near arc length s0 (searched in [s0 - 1 c, s0 + reach]): the error is measured
    along the normal of the closest point of the path's dense table (positive to the left);
    beyond the path's ends, from the tangent line there."""
    s_tab, xy = path._s, path._xy
    m = (s_tab >= s0 - 0.2 * reach) & (s_tab <= s0 + reach)
    if m.sum() < 2:
        m = np.ones_like(s_tab, dtype=bool)
    sx, pxy = s_tab[m], xy[m]
    d2 = ((pts[:, None, :] - pxy[None, :, :]) ** 2).sum(axis=2)
    j = np.argmin(d2, axis=1)
    t = path.tangent(sx[j])
    rel = pts - pxy[j]
    e = rel[:, 0] * -t[:, 1] + rel[:, 1] * t[:, 0]   # beyond the ends: the tangent line's
    return e, np.arctan2(t[:, 1], t[:, 0])
