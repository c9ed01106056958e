"""Navigation under thrust (issue [swim] 6): the speed loop that runs beside the steering
controller of a self-propelled vehicle, the room the gait leaves for steering, and the
speed figures of a run.

* :func:`steering_room` -- what the vehicle's limits leave for the steering bias beside the
  gait's bound over its present blend and after it (``Swimmer.steering_limits``, body.gait's
  ``bound``), so that bias plus beat stay within max_te_deg and max_te_rate_deg_s.
* :class:`SpeedLoop` -- a PI loop on the cycle-mean speed acting on the gait frequency
  through ``Oscillator.retune`` (a smooth blend over the sampling interval, phase and rate
  continuous):

      f = f_ref [1 + kp e + ki int e dt],   e = (U* - U_cyc) / U*,

  U* the target speed, U_cyc the mean speed of the centre of mass (through the water: the
  swimmer's state, relative to the water in a [flow] current) over the last gait period
  (a moving average over one period: it removes the beat's oscillation, at twice the beat
  frequency for a symmetric tail-beat, and its harmonics), f_ref the case's gait frequency.
  The gains are dimensionless because the cruise speed is nearly proportional to the
  frequency at a fixed amplitude (a constant Strouhal number; Triantafyllou et al.,
  J. Fluids Struct. 7, 1993; measured here: 0.53 m/s per Hz at 1.5 Hz, 15 deg, ITTC-57 drag,
  pressure loads, where U / f = 0.52 m), so the plant is (dU / U) / (df / f) ~ 1 / (tau s + 1)
  with the measured speed time constant tau ~ 4 s. The defaults are the SIMC rules for a first-order
  plant (Skogestad, J. Process Control 13, 2003): kp = tau / (K (lambda + theta)) = 2 with
  lambda ~ 1.5 s the closed-loop time constant and theta ~ 0.6 s the delay of the
  half-period average, the sampling and the blend; Ti = tau, ki = kp / Ti = 0.5 /s.
  The frequency is clamped to [f_min, f_max]: f_max leaves ``reserve`` of the vehicle's rate
  limit to steering (2 pi f A <= (1 - reserve) max_rate for the tail-beat), f_min =
  ``min_ratio`` f_ref; and at each update to what the steering ramp under way leaves.
  Anti-windup by conditional integration (the integral stops while the frequency is clamped
  in the direction the error pushes it; Astrom & Hagglund, *PID Controllers*, 2nd ed., 1995,
  section 3.5). The loop holds the frequency until the gait's start (its amplitude growing
  from rest over start_cycles) is over.
* :func:`filter_lead` and :func:`turn_lead` -- the cycle-mean state (control.cycle_filter)
  carried forward along a constant-rate turn (its mean velocity turned by omega T/2, the
  arc centroid's sag added back), what the controllers observe under a gait.
* ``GAIT_OPTIONS`` -- the controller options a case with a gait gets by default
  (control.navigation.case_controller; LOS-PID's control.los_pid.GAIT_GAINS).
* :func:`speed_figures` -- the cycle-mean speed error after a start transient, from
  sim.swimming's ``cycle_means`` (per gait cycle the mean speed and actuator power).

Control level: numpy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..sim.swimming import cycle_means  # noqa: F401 (re-exported: the per-cycle figures)
from .los_pid import GAIT_GAINS as LOS_PID_GAIT_GAINS

SPEED_BAND = 0.05       # |U_cyc - U*| / U* a held speed keeps within
TRANSIENT_S = 5.0       # [s] excluded from the speed figures: the gait's start and the loop's
#                         settling (about 3 closed-loop time constants)
# The controller options a case with a [gait] gets unless its controller_options set them
# (control.navigation.case_controller; docs/navigation.md "Navigation under thrust"):
# LOS-PID's measured steady-turn gain and gentler gains (control.los_pid.GAIT_GAINS); for
# the MPC, whose forward model is the coasting vehicle's, a longer horizon weighing rate and
# heading more and no disturbance estimate (its correction chased the beat's residual motion).
GAIT_OPTIONS = {"los-pid": LOS_PID_GAIT_GAINS,
                "mpc": {"horizon": 4, "w_rate": 0.1, "w_heading": 0.05,
                        "disturbance_gain": 0.0}}


def rate_per_hz(gait) -> float:
    """The gait's peak rate per unit frequency at full amplitude [rad/s / Hz]."""
    f, amp = gait.osc.target()
    if gait.kind == "tail-beat":
        return 2.0 * math.pi * amp
    return gait.bound(np.zeros(gait.n_vertebrae))[1] / f


def steering_room(sw, t: float | None = None) -> tuple[float, float]:
    """(max |steering bias| [rad], max |its rate| [rad/s]) left beside the gait of the
    Swimmer ``sw``: ``sw.steering_limits()``, the vehicle's limits less the gait's bound over
    its present blend and after it (body.gait ``bound``; ``t`` is accepted for the callers'
    convenience: the bound already covers the blend from now on)."""
    return sw.steering_limits()


def remaining_rate(schedule, t: float, samples: int = 65) -> float:
    """The largest |rate| [rad/s] of the steering ``schedule`` from ``t`` on: 0 past its last
    knot, else the peak over the ramp under way sampled at ``samples`` instants and raised by
    2 % (the sampled maximum of a quintic's rate is within 0.1 % of the true one at 65
    samples), at most Schedule.peak_rate()."""
    times = schedule.times
    if t >= times[-1] - 1e-9 * max(1.0, abs(t)):
        return 0.0
    ts = np.linspace(t, times[-1], samples)
    return min(1.02 * max(abs(schedule.rate(x)) for x in ts), schedule.peak_rate())


def case_steering_limit(case) -> float:
    """The largest steering bias [rad] a swimming case's gait leaves (max_te minus the gait's
    peak angle at its configured amplitude): the ``max_te`` its controller is built with."""
    from ..sim.freeswim import make_gait

    return max(math.radians(case.vehicle.max_te_deg) - make_gait(case).bound()[0], 0.0)


@dataclass
class SpeedLoop:
    """The PI speed loop of the module docstring on a Swimmer's gait (``target`` [m/s],
    ``f_ref`` [Hz], the frequency range [Hz], ``blend_s`` [s] the retune duration, ``dt`` [s]
    the solver step the speed samples come at)."""

    target: float
    f_ref: float
    f_min: float
    f_max: float
    rate_per_hz: float
    max_rate: float
    blend_s: float
    dt: float
    kp: float = 2.0
    ki: float = 0.5
    transient_s: float = TRANSIENT_S
    integral: float = 0.0
    log: dict = field(default_factory=lambda: {"t": [], "speed": [], "frequency": []})

    @classmethod
    def for_swimmer(cls, sw, target: float, blend_s: float, kp: float = 2.0,
                    ki: float = 0.5, reserve: float = 0.25, min_ratio: float = 0.25,
                    transient_s: float = TRANSIENT_S) -> SpeedLoop:
        """The loop for Swimmer ``sw`` (its gait and the vehicle's rate limit)."""
        for k, x in (("kp", kp), ("ki", ki), ("transient_s", transient_s)):
            if not (math.isfinite(x) and x >= 0):
                raise ValueError(f"navigation.speed_options: {k} must be >= 0 (got {x!r})")
        if not 0.0 <= reserve < 1.0:
            raise ValueError(f"navigation.speed_options: reserve must be in [0, 1) (got "
                             f"{reserve!r})")
        if not 0.0 < min_ratio <= 1.0:
            raise ValueError(f"navigation.speed_options: min_ratio must be in (0, 1] (got "
                             f"{min_ratio!r})")
        max_rate = math.radians(sw.case.vehicle.max_te_rate_deg_s)
        rph = rate_per_hz(sw.gait)
        f_ref = sw.gait.osc.target()[0]
        f_max = (1.0 - reserve) * max_rate / rph
        return cls(target, f_ref, min(min_ratio * f_ref, f_max), f_max, rph, max_rate,
                   blend_s, sw.dt, kp, ki, transient_s)

    def cycle_speed(self, speeds, frequency: float) -> float:
        """Mean of the last gait period of the per-step ``speeds`` [m/s] (all of them when
        fewer)."""
        n = max(1, int(round(1.0 / (frequency * self.dt))))
        return float(np.mean(speeds[-n:]))

    def update(self, sw, speeds) -> float:
        """At a sampling instant: the cycle-mean speed of ``speeds`` (the speed of each step so
        far), the PI command, retune ``sw``'s gait toward it; the commanded frequency [Hz]."""
        t, osc = sw.t, sw.gait.osc
        f_now = osc.target()[0]
        u = self.cycle_speed(speeds, osc.frequency(t))
        if osc.amplitude(t) < osc.target()[1] * (1.0 - 1e-9):   # the gait is starting
            self._log(t, u, f_now)
            return f_now
        dt = self.blend_s if not self.log["t"] else t - self.log["t"][-1]
        e = (self.target - u) / self.target
        # the steering ramp under way keeps its rate: the beat may take only what is left
        cap = (self.max_rate - remaining_rate(sw.schedule, t)) / self.rate_per_hz
        hi, lo = min(self.f_max, cap), self.f_min

        def command(i):
            return self.f_ref * (1.0 + self.kp * e + i)

        i_new = self.integral + self.ki * e * dt
        # conditional integration (anti-windup): the integral grows only until the command
        # reaches the clamp it is pushed toward
        i_hi, i_lo = hi / self.f_ref - 1.0 - self.kp * e, lo / self.f_ref - 1.0 - self.kp * e
        if e > 0 and command(i_new) > hi:
            i_new = min(i_new, max(self.integral, i_hi))
        elif e < 0 and command(i_new) < lo:
            i_new = max(i_new, min(self.integral, i_lo))
        f = command(i_new)
        self.integral = i_new
        f = float(min(max(f, lo), max(hi, lo)))
        osc.retune(t, f, duration=self.blend_s)
        self._log(t, u, f)
        return f

    def _log(self, t, u, f):
        self.log["t"].append(float(t))
        self.log["speed"].append(float(u))
        self.log["frequency"].append(float(f))


def filter_lead(frequency: float, dt: float) -> float:
    """The time [s] by which control.cycle_filter carries its period mean forward: half
    the window of round(1 / (frequency dt)) steps less one step."""
    return 0.5 * (max(1, int(round(1.0 / (frequency * dt)))) - 1) * dt


def turn_lead(st, lead: float):
    """A cycle-mean state (control.cycle_filter) carried forward along a turn: the mean
    velocity is the velocity of the window's middle, ``lead`` [s] ago, so its direction lags
    the present course by omega lead (7 deg at 0.3 rad/s and a 1.2 Hz beat: a steady course
    error of LOS-PID in turns); it is rotated by omega lead. The mean position of a
    constant-rate turn is its arc's centroid, R (1 - sinc(omega lead)) inside the window's
    middle point (R = V / omega); that is added back, and the middle point is carried along
    the arc (the chord of angle omega lead, at half that angle). Unchanged when omega = 0."""
    from ..sim.dynamics import RigidState

    w = float(st.omega)
    if w == 0.0 or lead <= 0.0:
        return st
    a = w * lead
    sag = (1.0 - float(np.sinc(a / np.pi))) / w    # R (1 - sinc) per unit speed [s]
    x0 = st.x - lead * st.u + sag * st.v            # the window middle: the mean position,
    y0 = st.y - lead * st.v - sag * st.u            # less its lead, moved out by the sag
    chord = 2.0 * math.sin(0.5 * a) / w             # arc chord per unit speed [s]
    ch, sh = math.cos(0.5 * a), math.sin(0.5 * a)
    ca, sa = math.cos(a), math.sin(a)
    return RigidState(x0 + chord * (ch * st.u - sh * st.v), y0 + chord * (sh * st.u + ch * st.v),
                      st.theta, ca * st.u - sa * st.v, sa * st.u + ca * st.v, st.omega)


def speed_figures(a: dict, target: float | None, transient_s: float = TRANSIENT_S,
                  band: float = SPEED_BAND) -> dict:
    """The speed history's figures of a navigation record (FreeRecord.arrays() ``a``; in a
    current made water-relative first, control.water_nav.water_arrays, as NavResult.summary
    does):
    ``speed_target`` [m/s]; over the gait cycles that start after ``transient_s`` [s], the
    cycle-mean speed error (U_cyc - U*) / U* as ``speed_error_max_pct`` (largest magnitude),
    ``speed_error_rms_pct`` and ``speed_error_mean_pct`` [%]; ``speed_settled_s`` [s], the
    start of the first cycle after which every cycle-mean is within ``band`` (null if the
    last one is not); ``mean_power`` [W] and ``mean_frequency_hz`` over the same cycles;
    ``speed_cycles`` the number of them. Without a target only the power and frequency."""
    cyc = cycle_means(a)
    after = cyc["t0"] >= transient_s
    out = {"speed_target": target, "speed_transient_s": transient_s,
           "speed_cycles": int(after.sum())}
    t = a["time"]
    if after.any():
        t0, t1 = float(cyc["t0"][after][0]), float(cyc["t1"][after][-1])
        w = np.isfinite(cyc["power"]) & after
        dur = cyc["t1"] - cyc["t0"]
        out["mean_power"] = (float(np.sum(cyc["power"][w] * dur[w]) / np.sum(dur[w]))
                             if w.any() else None)
        out["mean_frequency_hz"] = float(after.sum() / (t1 - t0))
    else:
        out["mean_power"] = out["mean_frequency_hz"] = None
    if target is None:
        return out
    err = (cyc["speed"] - target) / target
    ea = err[after]
    out.update({"speed_error_max_pct": float(100 * np.abs(ea).max()) if ea.size else None,
                "speed_error_rms_pct": float(100 * np.sqrt(np.mean(ea**2))) if ea.size
                else None,
                "speed_error_mean_pct": float(100 * ea.mean()) if ea.size else None})
    outside = np.nonzero(np.abs(err) > band)[0]
    if err.size == 0 or (outside.size and outside[-1] == err.size - 1):
        out["speed_settled_s"] = None
    else:
        out["speed_settled_s"] = float(cyc["t0"][outside[-1] + 1]) if outside.size else float(
            t[0])
    return out


def check_speed(case, speed) -> None:
    """A ConfigError (one line naming navigation.speed) unless ``speed`` is None or a
    positive speed on a case with a [gait] and a [drag] model."""
    if speed is None:
        return
    from ..config import ConfigError
    from ..config.free import thrust_requirements

    why = ""
    if not (isinstance(speed, int | float) and np.isfinite(speed) and speed > 0):
        why = f"expected a speed > 0 [m/s], got {speed!r}"
    elif thrust_requirements(case):
        why = f"a speed loop {thrust_requirements(case)}"
    if why:
        raise ConfigError(f"navigation.speed: {why}")
