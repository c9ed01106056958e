"""Free-swimming and navigation cases: [body] (the vehicle's), [vehicle], [initial],
[schedule], [solver], [output], [waypoints], [navigation]."""

from __future__ import annotations

import re
from typing import Annotated, Literal

from pydantic import Field, field_validator, model_validator

from ..defaults import PAPER, SMOOTH_PEAK
from .base import NonNegFloat, Panelled, PosFloat, Strict
from .flow import Flow, Sensors
from .prescribed import Output, Solver


# --------------------------------------------------------------------------------------------
# Free-swimming vehicle (the paper's defaults)
# --------------------------------------------------------------------------------------------
class VehicleBody(Panelled):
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


class Vehicle(Strict):
    mass: PosFloat = PAPER.mass                           # [kg]
    cg_c: Annotated[float, Field(ge=0, le=1)] = PAPER.cg_c  # centre of mass, x / c
    inertia: PosFloat = PAPER.inertia                     # about the centre of mass [kg m^2]
    span: PosFloat | None = None                          # default: neutrally buoyant
    x1_c: Annotated[float, Field(ge=0, lt=1)] = PAPER.x1_c  # camber ramp start
    x2_c: Annotated[float, Field(gt=0, le=1)] = PAPER.x2_c  # camber ramp end
    n_vertebrae: Annotated[int, Field(ge=2, le=1000)] = PAPER.n_vertebrae
    max_te_deg: Annotated[float, Field(gt=0, le=60)] = PAPER.max_te_deg
    max_te_rate_deg_s: PosFloat = PAPER.max_te_rate_deg_s
    # body-flow coupling (sim.dynamics); default: "added-mass", "added-mass-ab2" with a gait
    coupling: Literal["added-mass", "added-mass-ab2", "explicit"] | None = None

    @model_validator(mode="after")
    def _ramp(self):
        if self.x2_c <= self.x1_c:
            raise ValueError(f"x2_c ({self.x2_c}) must be greater than x1_c ({self.x1_c})")
        return self


class Initial(Strict):
    speed: NonNegFloat = PAPER.initial_speed              # [m/s]
    heading_deg: float = 180.0                            # 180: toward -x
    x: float = 0.0                                        # centre of mass [m]
    y: float = 0.0


class TESchedule(Strict):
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


class TailBeatGait(Strict):
    """theta_TE = bias + amplitude sin(2 pi f t) (body.gait.TailBeat)."""

    kind: Literal["tail-beat"]
    frequency_hz: PosFloat = 1.0
    amplitude_deg: Annotated[float, Field(gt=0, le=60)] = 10.0
    bias_deg: Annotated[float, Field(ge=-60, le=60)] = 0.0
    start_cycles: Annotated[float, Field(ge=0, le=100)] = 1.0  # amplitude grows in [cycles]


class UndulationGait(Strict):
    """A travelling wave along the vertebrae (body.gait.Undulation)."""

    kind: Literal["undulation"]
    frequency_hz: PosFloat = 1.0
    amplitude_c: Annotated[float, Field(gt=0, le=0.5)] = 0.1    # tail amplitude / chord
    wavelength_c: Annotated[float, Field(gt=0.1, le=100)] = 1.0  # wavelength / chord
    envelope: Literal["carangiform", "anguilliform"] = "carangiform"
    bias_deg: Annotated[float, Field(ge=-60, le=60)] = 0.0     # steering curvature
    start_cycles: Annotated[float, Field(ge=0, le=100)] = 1.0


Gait = Annotated[TailBeatGait | UndulationGait, Field(discriminator="kind")]
GAIT_KINDS = {"tail-beat", "undulation"}


class Drag(Strict):
    """The viscous drag potential flow lacks (sim.drag; docs/swimming.md): none (the
    paper's), ITTC-57 friction of the wetted surface times a form factor, or a quadratic
    drag coefficient on chord x span."""

    model: Literal["none", "ittc57", "quadratic"] = "none"
    form_factor: Annotated[float, Field(ge=1, le=5)] | None = None  # default: Hoerner's
    viscosity: PosFloat = 1.0e-6                                     # [m^2/s], water
    cd: NonNegFloat | None = None                                    # "quadratic"

    @model_validator(mode="after")
    def _cd(self):
        if self.model == "quadratic" and self.cd is None:
            raise ValueError("model 'quadratic' needs drag.cd")
        if self.model != "quadratic" and self.cd is not None:
            raise ValueError(f"drag.cd is for model 'quadratic' only (model is {self.model!r})")
        return self


class FreeSolver(Solver):
    dt: PosFloat = PAPER.dt
    t_end: PosFloat = 1.75
    max_speed_factor: Annotated[float, Field(gt=1)] = 10.0  # divergence: speed > factor x initial
    wake_fallback: Literal["fail", "kinematic"] = "kinematic"  # violent tail reversals
    amalgamate_far_c: NonNegFloat = 3.0  # on: moves the 5,000-step reference run by 5e-5 c


class FreeOutput(Output):
    # snapshot_times (outline + wake saved [s]) and field_grid: Output's
    n_snapshots: Annotated[int, Field(ge=0, le=1000)] = 8      # used when no times are given


class FreeCase(Strict):
    body: VehicleBody = VehicleBody()
    vehicle: Vehicle = Vehicle()
    initial: Initial = Initial()
    schedule: TESchedule = TESchedule()
    gait: Gait | None = None
    drag: Drag = Drag()
    solver: FreeSolver = FreeSolver()
    output: FreeOutput = FreeOutput()
    flow: Flow | None = None          # [flow] ambient vortices, [flow.street] (config.flow)
    sensors: Sensors | None = None    # [sensors] the lateral line

    @model_validator(mode="after")
    def _checks(self):
        import math

        if self.vehicle.coupling is None:  # the default a gait changes (docs/swimming.md)
            self.vehicle.coupling = "added-mass-ab2" if self.gait is not None else "added-mass"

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
    def coupling(self) -> str:
        """The coupling scheme (vehicle.coupling, resolved at load time)."""
        return self.vehicle.coupling

    @property
    def u_ref(self) -> float:
        if self.solver.u_ref is not None:
            return self.solver.u_ref
        return self.initial.speed if self.initial.speed > 0 else 1.0


class Waypoints(Strict):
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


class Navigation(Strict):
    sampling_s: PosFloat = PAPER.sampling_s    # Delta_T between network calls
    lookahead_s: PosFloat = PAPER.lookahead_s  # the look-ahead Delta_T (training Delta_T1)
    controller: str = "paper-nn"  # a name of control.protocol.BUILTIN or "module:Class"
    controller_options: dict[str, float] = Field(default_factory=dict)  # e.g. {kp = 1.2}
    max_time_s: PosFloat = 60.0
    model: str | None = None          # the controller's model file; default: the shipped one
    # the tail's way to each command: "smooth" (C2, body.schedule.smooth_command) or "linear"
    # (the paper's ramps, as in its training data and error study)
    ramp: Literal["linear", "smooth"] = "smooth"
    # navigation under thrust (control.speed): the target speed [m/s] of a PI loop on the
    # cycle-mean speed acting on the gait frequency; needs a [gait] and a [drag] model
    speed: PosFloat | None = None
    # its options: kp, ki (dimensionless, per second), reserve (the fraction of the rate limit
    # kept for steering), min_ratio (lowest frequency / the gait's), transient_s [s]
    speed_options: dict[str, float] = Field(default_factory=dict)
    # with a gait: what the controller observes of the motion, its mean over the last gait
    # period ("cycle-mean", control.cycle_filter) or the instantaneous state ("none")
    gait_filter: Literal["cycle-mean", "none"] = "cycle-mean"

    @field_validator("speed_options")
    @classmethod
    def _speed_options(cls, v: dict) -> dict:
        known = ("kp", "ki", "reserve", "min_ratio", "transient_s")
        bad = sorted(set(v) - set(known))
        if bad:
            raise ValueError(f"unknown option {bad[0]!r} (options: {', '.join(known)})")
        return v

    @field_validator("controller")
    @classmethod
    def _controller(cls, v: str) -> str:
        if v in ("paper-nn", "los-pid", "mpc", "naive", "rl") or re.fullmatch(
                r"[A-Za-z_][\w.]*:[A-Za-z_][\w.]*", v):
            return v
        raise ValueError(f"unknown controller {v!r} (available: paper-nn, los-pid, mpc, "
                         "naive, rl, or 'module:Class')")


class NavCase(FreeCase):
    waypoints: Waypoints
    navigation: Navigation = Navigation()

    @model_validator(mode="after")
    def _speed(self):
        if self.navigation.speed is None:
            if self.navigation.speed_options:
                raise ValueError("navigation.speed_options: set navigation.speed to use the "
                                 "speed loop")
            return self
        why = thrust_requirements(self)
        if why:
            raise ValueError(f"navigation.speed: a speed loop {why}")
        return self


def thrust_requirements(case) -> str:
    """Why a free-swimming ``case`` cannot take a thrust command (a speed loop, the Gym env's
    propulsion action): "" if it can, else "needs a [gait] ..." or "needs a [drag] model ..."
    (the one check of NavCase, control.navigation and apps.gym_propulsion)."""
    if getattr(case, "gait", None) is None:
        return "needs a [gait] to act on (the vehicle coasts without one)"
    if case.drag.model == "none":
        return ("needs a [drag] model other than 'none' (without drag the cruise speed is not "
                "set by the gait)")
    return ""
