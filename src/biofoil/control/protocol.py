"""The controller protocol and the controller factory (see :mod:`biofoil.control.controllers`
for the built-in controllers and docs/controllers.md): :class:`Controller`,
:class:`ControllerContext`, :func:`make_controller`, :func:`check_name`, and the shipped gains
of the tunable controllers (:func:`load_gains`).
"""

from __future__ import annotations

import importlib
import inspect
import json
import math
import re
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

from ..config import ConfigError
from ..defaults import DATA_DIR, PAPER

BUILTIN = ("paper-nn", "los-pid", "mpc", "naive", "rl")
_USER = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_][\w.]*$")


@runtime_checkable
class Controller(Protocol):
    """What :func:`biofoil.control.navigation.navigate` needs from a controller."""

    def reset(self) -> None:
        """Forget any memory (called once before a run)."""

    def act(self, observation: dict) -> float:
        """The trailing-edge command theta_TE,i+1 [rad] (positive turns the tail toward +y_b
        and the vehicle clockwise) for the observation at a sampling instant: the dict of
        :func:`biofoil.control.navigation.observation` (docs/controllers.md). A controller
        reads the keys it needs and ignores the others: keys are added over time, e.g. with
        a [sensors] section the lateral line, ``sensor_p`` (n,) [Pa] = p - p_inf at the taps
        at the latest solved instant ``sensor_t`` [s] (the NetCDF ``sensor_p`` row of that
        step; zeros and NaN before the first step), with ``sensor_x_c`` (n,),
        ``sensor_side`` (n,) ("upper" stations first, then "lower", the record's order) and
        ``sensor_q_ref`` [Pa] = rho u_ref^2 / 2 (biofoil.sim.sensors.SensorReader)."""


@dataclass
class ControllerContext:
    """What a controller factory may use: the vehicle and navigation settings of the run."""

    chord: float = PAPER.chord                # [m]
    lookahead_s: float = PAPER.lookahead_s    # Delta_T1 of the look-ahead point [s]
    sampling_s: float = PAPER.sampling_s      # controller sampling interval [s]
    max_te: float = math.radians(PAPER.max_te_deg)             # [rad]
    max_te_rate: float = math.radians(PAPER.max_te_rate_deg_s)  # [rad/s]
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
        from .los_pid import LosPid

        return LosPid.from_context(ctx, key=key, **opts)
    if name == "mpc":
        from .mpc import Mpc

        return Mpc.from_context(ctx, key=key, **opts)
    if name == "rl":  # the learned policy (control.rl; its file: ctx.model, else shipped)
        from .rl import RlController

        return RlController.from_context(ctx, key=key, **opts)
    if name == "naive":  # points at the target (studies.street's baseline)
        from .naive import Naive

        return Naive.from_context(ctx, key=key, **opts)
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



def check_options(cls, opts: dict, key: str) -> None:
    """Raise ConfigError (one line naming ``key``) unless every option is a finite number
    and a constructor argument of ``cls``."""
    allowed = set(inspect.signature(cls.__init__).parameters) - {"self"}
    bad = sorted(set(opts) - allowed)
    if bad:
        raise ConfigError(f"{key}: {cls.name} has no option {bad[0]!r} (options: "
                          f"{', '.join(sorted(allowed))})")
    for k, v in opts.items():
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            raise ConfigError(f"{key}: {cls.name} option {k!r} must be a finite number "
                              f"(got {v!r})")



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
            from .los_pid import LosPid

            d = asdict(LosPid())
        else:
            from .mpc import Mpc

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


def merged_gains(controller: str, ctx: ControllerContext, options: dict) -> dict:
    """The shipped gains updated by ``options``; ``max_te`` at most the vehicle's, the limit
    navigate() clips to (and so the anti-windup limit)."""
    gains = {**load_gains(controller), **options}
    gains["max_te"] = min(gains.get("max_te", ctx.max_te), ctx.max_te)
    return gains


def load_los_pid_gains(path: str | Path | None = None) -> dict:
    """The LOS-PID gains (see :func:`load_gains`)."""
    return load_gains("los-pid", path)
