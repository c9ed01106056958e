"""Typed defaults and TOML case files (pydantic over stdlib tomllib).

Unknown keys, wrong types and out-of-range values fail at load time with a one-line message
naming the key (:class:`ConfigError`). Degrees appear only at this boundary (``*_deg`` keys);
everything downstream is SI with radians.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from .defaults import PAPER, SMOOTH_PEAK


class ConfigError(ValueError):
    """Bad user input: the message is one line naming the offending key, file or value."""


class _Strict(BaseModel):
    # strict: no string for a number ("0.05"), no number or string for a boolean (1, "yes");
    # an integer for a float key is still fine; no NaN or infinity anywhere
    model_config = ConfigDict(extra="forbid", strict=True, validate_default=True,
                              allow_inf_nan=False)

    @model_validator(mode="before")
    @classmethod
    def _no_bool_numbers(cls, data):
        # lax mode would read `dt = true` as 1.0: a boolean is only valid for boolean keys;
        # elsewhere it is swapped for a marker that fails the key's own type check
        if isinstance(data, dict):
            data = {k: _plain(v) for k, v in data.items()}
            for k, v in data.items():
                f = cls.model_fields.get(k)
                if isinstance(v, bool) and f is not None and f.annotation not in (bool,
                                                                                  bool | None):
                    data = {**data, k: _TomlBool(v)}
        return data


def _plain(v):
    """Python-API values as TOML gives them (strict mode would refuse the others): tuples and
    arrays as lists, NumPy scalars as Python numbers, paths as strings."""
    import pathlib

    if isinstance(v, tuple | list) or type(v).__name__ == "ndarray":
        return [_plain(x) for x in v]
    if hasattr(v, "item") and type(v).__module__ == "numpy":
        return v.item()
    if isinstance(v, pathlib.PurePath):
        return str(v)
    return v


class _TomlBool:
    """A TOML boolean given for a non-boolean key (fails validation, shown as true/false)."""

    def __init__(self, v: bool):
        self.v = v

    def __repr__(self) -> str:
        return "true" if self.v else "false"


PosFloat = Annotated[float, Field(gt=0)]
NonNegFloat = Annotated[float, Field(ge=0)]


class _Panelled(_Strict):
    n_panels: Annotated[int, Field(ge=8)] = PAPER.n_panels

    @field_validator("n_panels")
    @classmethod
    def _even(cls, v: int) -> int:
        if v % 2:
            raise ValueError(f"must be even (got {v})")
        return v


class Body(_Panelled):
    shape: str = "naca0012"
    chord: PosFloat = 1.0
    ref_c: float | None = None      # reference point x / c; default 0.25 (cylinder 0.5)
    lifting: bool | None = None     # default: False for a cylinder, True otherwise

    @field_validator("shape")
    @classmethod
    def _shape(cls, v: str) -> str:
        s = v.strip()
        if s.lower() == "cylinder" or re.fullmatch(r"(?i)naca\s*\d{4}", s):
            return s
        if s.lower().endswith(".dat"):
            return s
        raise ValueError(f"expected 'nacaXXXX', 'cylinder' or a path to a .dat file, got {v!r}")

    @property
    def is_cylinder(self) -> bool:
        return self.shape.strip().lower() == "cylinder"

    @property
    def ref(self) -> float:
        return self.ref_c if self.ref_c is not None else (0.5 if self.is_cylinder else 0.25)

    @property
    def is_lifting(self) -> bool:
        return self.lifting if self.lifting is not None else not self.is_cylinder


class Surge(_Strict):
    kind: Literal["surge"]
    speed: PosFloat = 1.0
    amplitude: NonNegFloat = 0.0
    frequency_hz: NonNegFloat = 0.0

    @model_validator(mode="after")
    def _no_reversal(self):
        if self.amplitude >= 1.0:
            raise ValueError("amplitude must be < 1 (the speed would reverse)")
        return self


class Plunge(_Strict):
    kind: Literal["plunge"]
    speed: PosFloat = 1.0
    amplitude_c: NonNegFloat = 0.1
    reduced_frequency: NonNegFloat = 1.5


class Pitch(_Strict):
    kind: Literal["pitch"]
    speed: PosFloat = 1.0
    mean_deg: Annotated[float, Field(ge=-30, le=30)] = 0.0
    amplitude_deg: Annotated[float, Field(ge=0, le=30)] = 2.0
    reduced_frequency: NonNegFloat = 0.5
    pivot_c: Annotated[float, Field(ge=-1, le=2)] = 0.25


class Impulsive(_Strict):
    kind: Literal["impulsive"]
    speed: PosFloat = 1.0
    alpha_deg: Annotated[float, Field(ge=-30, le=30)] = 5.0


Motion = Annotated[Surge | Plunge | Pitch | Impulsive, Field(discriminator="kind")]


class Solver(_Strict):
    dt: PosFloat = 0.01
    t_end: PosFloat = 1.0
    core_c: Annotated[float, Field(gt=0, le=1)] = PAPER.core_c   # Krasny blob radius / c
    rho: PosFloat = PAPER.rho                             # water [kg/m^3]
    u_ref: PosFloat | None = None                         # default: the motion's speed
    tol: Annotated[float, Field(gt=0, lt=1e-2)] = 1e-10
    max_iter: Annotated[int, Field(ge=1, le=10000)] = 200
    max_steps: Annotated[int, Field(ge=1)] = 2_000_000
    # wake panel when the Basu-Hancock iteration finds no fixed point: stop (exit 3), or lay it
    # along the trailing edge's kinematic path and go on (counted in the outputs)
    wake_fallback: Literal["fail", "kinematic"] = "fail"
    # far-wake amalgamation (wake.amalgamate): off unless amalgamate_far_c > 0
    amalgamate_far_c: NonNegFloat = 0.0     # merge only beyond this distance / chord
    amalgamate_frac: Annotated[float, Field(gt=0, le=1)] = 0.1
    # unsteady Kutta condition: the paper's Eq. 2a ("circulation") or Eq. 5's own equal
    # trailing-edge pressures ("pressure"; sim.model.UnsteadyFlow, docs/method.md)
    kutta: Literal["circulation", "pressure"] = "circulation"
    # loads: integrated Eq. 5 pressures ("pressure") or the rate of change of the fluid's
    # impulse and angular impulse, wake included ("impulse"); sim.model.UnsteadyFlow
    loads: Literal["pressure", "impulse"] = "impulse"

    @model_validator(mode="after")
    def _steps(self):
        return _check_steps(self)


def _check_steps(solver):
    if solver.dt > solver.t_end:
        raise ValueError(f"dt = {solver.dt:g} s is longer than t_end = {solver.t_end:g} s")
    n = solver.t_end / solver.dt
    if n > solver.max_steps:
        raise ValueError(f"t_end / dt = {n:.0f} steps exceeds max_steps = {solver.max_steps}")
    return solver


class Output(_Strict):
    every: Annotated[int, Field(ge=1)] = 1               # record every n-th step


class Case(_Strict):
    body: Body = Body()
    motion: Motion = Field(default_factory=lambda: Impulsive(kind="impulsive"))
    solver: Solver = Solver()
    output: Output = Output()

    @property
    def u_ref(self) -> float:
        return self.solver.u_ref if self.solver.u_ref is not None else self.motion.speed


# --------------------------------------------------------------------------------------------
# Free-swimming vehicle (the paper's defaults)
# --------------------------------------------------------------------------------------------
class VehicleBody(_Panelled):
    shape: str = "naca0012"           # symmetric NACA 4-digit thickness: "naca00XX"
    chord: PosFloat = PAPER.chord
    lifting: bool = True

    @field_validator("shape")
    @classmethod
    def _shape(cls, v: str) -> str:
        m = re.fullmatch(r"(?i)naca\s*00(\d{2})", v.strip())
        if not m or int(m.group(1)) == 0:
            raise ValueError("the vehicle takes a symmetric NACA thickness 'naca00XX'")
        return v

    @property
    def thickness(self) -> float:
        return int(self.shape.strip()[-2:]) / 100.0


class Vehicle(_Strict):
    mass: PosFloat = PAPER.mass                           # [kg]
    cg_c: Annotated[float, Field(ge=0, le=1)] = PAPER.cg_c  # centre of mass, x / c
    inertia: PosFloat = PAPER.inertia                     # about the centre of mass [kg m^2]
    span: PosFloat | None = None                          # default: neutrally buoyant
    x1_c: Annotated[float, Field(ge=0, lt=1)] = PAPER.x1_c  # camber ramp start
    x2_c: Annotated[float, Field(gt=0, le=1)] = PAPER.x2_c  # camber ramp end
    n_vertebrae: Annotated[int, Field(ge=2, le=1000)] = PAPER.n_vertebrae
    max_te_deg: Annotated[float, Field(gt=0, le=60)] = PAPER.max_te_deg
    max_te_rate_deg_s: PosFloat = PAPER.max_te_rate_deg_s
    coupling: Literal["added-mass", "explicit"] = "added-mass"

    @model_validator(mode="after")
    def _ramp(self):
        if self.x2_c <= self.x1_c:
            raise ValueError(f"x2_c ({self.x2_c}) must be greater than x1_c ({self.x1_c})")
        return self


class Initial(_Strict):
    speed: NonNegFloat = PAPER.initial_speed              # [m/s]
    heading_deg: float = 180.0                            # 180: toward -x
    x: float = 0.0                                        # centre of mass [m]
    y: float = 0.0


class TESchedule(_Strict):
    times: list[float] = Field(default_factory=lambda: [0.0])
    theta_te_deg: list[float] = Field(default_factory=lambda: [0.0])
    # "linear" (the paper's Fig. 7) or "smooth" (C2 quintic ramps, at rest at each knot;
    # body.schedule): peak rate 15/8 of the linear ramp's, within max_te_rate_deg_s
    ramp: Literal["linear", "smooth"] = "linear"

    @model_validator(mode="after")
    def _shape(self):
        if len(self.times) != len(self.theta_te_deg) or not self.times:
            raise ValueError("times and theta_te_deg must have the same non-zero length")
        if any(b <= a for a, b in zip(self.times, self.times[1:], strict=False)):
            raise ValueError("times must be strictly increasing")
        return self


class FreeSolver(Solver):
    dt: PosFloat = PAPER.dt
    t_end: PosFloat = 1.75
    max_speed_factor: Annotated[float, Field(gt=1)] = 10.0  # divergence: speed > factor x initial
    wake_fallback: Literal["fail", "kinematic"] = "kinematic"  # violent tail reversals
    amalgamate_far_c: NonNegFloat = 3.0  # on: moves the 5,000-step reference run by 5e-5 c


class FreeOutput(Output):
    snapshot_times: list[float] = Field(default_factory=list)  # outline + wake saved [s]
    n_snapshots: Annotated[int, Field(ge=0, le=1000)] = 8      # used when no times are given


class FreeCase(_Strict):
    body: VehicleBody = VehicleBody()
    vehicle: Vehicle = Vehicle()
    initial: Initial = Initial()
    schedule: TESchedule = TESchedule()
    solver: FreeSolver = FreeSolver()
    output: FreeOutput = FreeOutput()

    @model_validator(mode="after")
    def _checks(self):
        import math

        v = self.vehicle
        a = [math.radians(x) for x in self.schedule.theta_te_deg]
        lim = math.radians(v.max_te_deg)
        for t, ang in zip(self.schedule.times, a, strict=True):
            if abs(ang) > lim + 1e-12:
                raise ValueError(f"schedule.theta_te_deg: {math.degrees(ang):g} deg at t = {t:g}"
                                 f" s exceeds max_te_deg = {v.max_te_deg:g}")
        peak = SMOOTH_PEAK if self.schedule.ramp == "smooth" else 1.0  # body.schedule
        for i in range(len(a) - 1):
            dt = self.schedule.times[i + 1] - self.schedule.times[i]
            rate = peak * abs(self.schedule.theta_te_deg[i + 1]
                              - self.schedule.theta_te_deg[i]) / dt
            if rate > v.max_te_rate_deg_s * (1 + 1e-12):
                what = ("schedule.ramp = 'smooth': peak rate" if peak > 1 else "schedule: rate")
                raise ValueError(f"{what} {rate:g} deg/s between t = "
                                 f"{self.schedule.times[i]:g} and {self.schedule.times[i + 1]:g}"
                                 f" s exceeds max_te_rate_deg_s = {v.max_te_rate_deg_s:g}")
        return self

    @property
    def u_ref(self) -> float:
        if self.solver.u_ref is not None:
            return self.solver.u_ref
        return self.initial.speed if self.initial.speed > 0 else 1.0


class Waypoints(_Strict):
    points: list[list[float]]                              # [[x, y], ...] [m]

    @field_validator("points")
    @classmethod
    def _points(cls, v):
        import math

        if len(v) < 2:
            raise ValueError(f"need at least 2 waypoints, got {len(v)}")
        for i, p in enumerate(v):
            if len(p) != 2:
                raise ValueError(f"waypoint {i}: expected [x, y], got {p}")
            if not all(math.isfinite(c) for c in p):
                raise ValueError(f"waypoint {i}: NaN or infinite coordinate")
        for i in range(len(v) - 1):
            if math.hypot(v[i + 1][0] - v[i][0], v[i + 1][1] - v[i][1]) < 1e-9:
                raise ValueError(f"consecutive duplicate waypoints at index {i} and {i + 1}")
        return v


class Navigation(_Strict):
    sampling_s: PosFloat = PAPER.sampling_s    # Delta_T between network calls
    lookahead_s: PosFloat = PAPER.lookahead_s  # the look-ahead Delta_T (training Delta_T1)
    controller: str = "paper-nn"      # "paper-nn" | "los-pid" | "mpc" | "module:Class"
    controller_options: dict[str, float] = Field(default_factory=dict)  # e.g. {kp = 1.2}
    max_time_s: PosFloat = 60.0
    model: str | None = None          # the controller's model file; default: the shipped one
    # the tail's way to each command: "smooth" (C2, body.schedule.smooth_command) or "linear"
    # (the paper's ramps, as in its training data and error study)
    ramp: Literal["linear", "smooth"] = "smooth"

    @field_validator("controller")
    @classmethod
    def _controller(cls, v: str) -> str:
        if v in ("paper-nn", "los-pid", "mpc") or re.fullmatch(
                r"[A-Za-z_][\w.]*:[A-Za-z_][\w.]*", v):
            return v
        raise ValueError(f"unknown controller {v!r} (available: paper-nn, los-pid, mpc, or "
                         "'module:Class')")


class NavCase(FreeCase):
    waypoints: Waypoints
    navigation: Navigation = Navigation()


# --------------------------------------------------------------------------------------------
def _format(exc: ValidationError, source: str) -> str:
    err = exc.errors()[0]
    loc = [str(p) for p in err["loc"] if not (isinstance(p, str) and p in _KINDS)]
    key = ".".join(loc) if loc else "(top level)"
    msg = err["msg"]
    if err["type"] == "extra_forbidden":
        msg = "unknown key"
    elif err["type"] == "union_tag_invalid":
        msg = (f"kind must be one of {sorted(_KINDS)} (got "
               f"{err.get('ctx', {}).get('tag', '?')!r})")
    elif err["type"] == "union_tag_not_found":
        msg = "missing 'kind'"
    msg = msg.replace("Value error, ", "")
    inp = err.get("input")
    shown = "" if isinstance(inp, dict) or err["type"] == "missing" else f" (got {inp!r})"
    if not loc:
        return f"{source}: {msg}"
    return f"{source}: {key}: {msg}{shown}"


_KINDS = {"surge", "plunge", "pitch", "impulsive"}


FREE_KEYS = {"vehicle", "initial", "schedule"}


def is_free(data: dict[str, Any]) -> bool:
    """A case with any of [vehicle], [initial], [schedule] is a free-swimming case."""
    return bool(FREE_KEYS & set(data))


def parse_case(data: dict[str, Any], source: str = "case") -> Case | FreeCase | NavCase:
    """Validate a case dictionary (as read from TOML): a prescribed-motion :class:`Case`, or a
    free-swimming :class:`FreeCase` when it has [vehicle], [initial] or [schedule]."""
    try:
        if "waypoints" in data or "navigation" in data:
            if "motion" in data:
                raise ConfigError(f"{source}: motion: a navigation case takes no [motion]")
            if "waypoints" not in data:
                raise ConfigError(f"{source}: waypoints: missing [waypoints] points")
            return NavCase.model_validate(data)
        if is_free(data):
            if "motion" in data:
                raise ConfigError(f"{source}: motion: a free-swimming case (with "
                                  "[vehicle]/[initial]/[schedule]) takes no [motion]")
            return FreeCase.model_validate(data)
        return Case.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(_format(exc, source)) from None


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file, raising ConfigError (one line) if missing or malformed."""
    path = Path(path)
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"{path}: file not found") from None
    except IsADirectoryError:
        raise ConfigError(f"{path}: is a directory, expected a TOML case file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: malformed TOML: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read: {exc}") from None


def load_case(path: str | Path) -> Case | FreeCase | NavCase:
    """Load and validate a case file. A relative ``.dat`` shape path is read beside the case
    file (never from the working folder); a missing one is a ConfigError naming body.shape."""
    data = load_toml(path)
    body = data.get("body")
    if isinstance(body, dict) and isinstance(body.get("shape"), str):
        shp = body["shape"].strip()
        if shp.lower().endswith(".dat"):
            dat = Path(shp).expanduser()
            dat = dat if dat.is_absolute() else Path(path).parent / dat
            if not dat.exists():
                raise ConfigError(f"{path}: body.shape: {shp!r} not found (looked for {dat}; "
                                  "a relative path is read beside the case file)")
            body["shape"] = str(dat)
    return parse_case(data, str(path))
