"""Line-of-sight guidance with a PID course loop, the ``"los-pid"`` controller (Fossen 2011;
docs/controllers.md)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..config import ConfigError
from ..defaults import PAPER, wrap_angle
from .protocol import ControllerContext, check_options, merged_gains

# The gains under a gait (navigation under thrust, docs/navigation.md), which
# control.navigation.case_controller gives a case with a [gait] (options given win; nothing
# changes for the coasting vehicle, which keeps the shipped gains of data/los_pid.json).
# Chosen on single 90 deg turns of 3 c and 4 c radius between straight legs (not the square
# or the survey) with a 1.5 Hz, 15 deg tail-beat, ITTC-57 drag and the speed loop at 0.8 m/s:
# the class defaults' longer look-ahead and no derivative (the shipped kd and ki answered
# the beat's residual motion and limit-cycled between the limits), kp 1.5 and ki 0.4 (held
# the 3 c turn 5 % better in rms than kp 1, ki 0.2, and the speed 2.9 % against 4.8 %).
# k_te = 0.72 is the swimming vehicle's measured steady-turn gain: a held bias of 5, 10 and
# 15 deg turns it at omega c / V = 0.121, 0.242, 0.364 (k_te 0.72 at each; means over
# whole beats from 3 s to 7 s, 1.5 Hz, 15 deg), the coasting vehicle's 0.71 within 2 %.
# The tightest steady turn at the 15 deg the beat leaves is R = k_te c / 0.262 = 2.75 c.
GAIT_GAINS = {"delta_c": 2.0, "kp": 1.5, "ki": 0.4, "kd": 0.0, "k_te": 0.72,
              "preview_c": 0.2}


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

    In a current (the observation's ``current`` C non-zero; issue [flow] part 6,
    control.water_nav) the still-water law above already regulates the course over the
    ground, so on a straight leg it holds the path with neither a crab-angle term nor an
    integral (the heading finds the crab angle by itself); that is ``current_ff`` = 0, the law
    on the inertial observation (ground course and speed). ``current_ff`` = 1 (the default)
    changes three things: (i) the course fed back is the course through the water chi_w (the
    direction of ``u_water``, ``v_water``), toward chi_d + beta_c(chi_d), beta_c the crab
    angle that makes the course over the ground chi_d (the velocity triangle,
    control.water_nav.crab_angle; Fossen 2011, sec. 10.3), so that the yaw turns the
    controlled course one to one and the loop gain is the still-water one (on the ground
    course it is V cos beta / U_t times that); (ii) V in the gain scaling and the turn gain
    k_te is the speed through the water (they are hydrodynamic); (iii) the curvature
    feed-forward is the water course's rate r_ff = kappa U_t^2 / (V cos beta_c) - (dC/dt . n)
    / (V cos beta_c) (control.water_nav.water_turn_rate; ``current_accel`` dC/dt, zero in a
    steady current), (U_t / V)^2 / cos beta_c times the still-water kappa V, dropped where the
    path's course cannot be held. r_d is the rate of chi_d + beta_c(chi_d): (1 + beta_c'(chi_d))
    (kappa U_t + the LOS rate d atan(-e / Delta) / dt, with de/dt = U sin(chi - chi_p), U
    and chi over the ground) + d beta_c / dt at chi_d (control.water_nav.crab_rates).
    """

    delta_c: float = 2.0
    kp: float = 1.0
    ki: float = 0.2
    kd: float = 0.0
    k_te: float = 0.71
    preview_c: float = 0.2
    current_ff: float = 1.0
    max_te: float = math.radians(PAPER.max_te_deg)
    name: str = field(default="los-pid", init=False)

    def __post_init__(self):
        self.reset()

    @classmethod
    def from_context(cls, ctx: ControllerContext, key: str = "navigation.controller",
                     **options) -> LosPid:
        """The shipped (tuned) gains of data/los_pid.json, updated by ``options``."""
        check_options(cls, options, key)
        gains = merged_gains("los-pid", ctx, options)
        for k in ("delta_c", "k_te", "max_te"):
            if not gains[k] > 0:
                raise ConfigError(f"{key}: los-pid option {k!r} must be > 0 (got {gains[k]!r})")
        if gains.get("current_ff", 1.0) not in (0, 1):
            raise ConfigError(f"{key}: los-pid option 'current_ff' must be 0 or 1 (got "
                              f"{gains['current_ff']!r})")
        return cls(**gains)

    def reset(self) -> None:
        """Zero the integral (chi~ integrated over time [rad s]) and the clock."""
        self.integral = 0.0     # int chi~ dt [rad s]
        self._t_prev: float | None = None

    def act(self, obs: dict) -> float:
        """theta_TE command [rad] for an observation (the keys of
        :func:`biofoil.control.navigation.observation`; uses chord, speed, cross_track, path_angle,
        course, omega, s, t, sampling_s and path or curvature; in a current also current,
        current_accel (zero if absent), speed_water, u_water, v_water)."""
        c = obs["chord"]
        V = max(obs["speed"], 1e-6)
        e, chi_p = obs["cross_track"], obs["path_angle"]
        Delta = self.delta_c * c
        chi = obs["course"]
        chi_err = wrap_angle(chi_p + math.atan(-e / Delta) - chi)
        path = obs.get("path")
        if path is not None:
            kappa = float(path.signed_curvature(min(path.length, obs["s"]
                                                    + self.preview_c * c)))
        else:
            kappa = obs["curvature"]
        r_ff = V * kappa
        r_d = r_ff - Delta * V * math.sin(chi - chi_p) / (Delta**2 + e**2)
        cur = obs.get("current")
        if self.current_ff and cur is not None and np.any(cur):   # class docstring
            from .water_nav import crab_angle, crab_rates, water_turn_rate

            U = V
            V = max(obs["speed_water"], 1e-6)
            acc = obs.get("current_accel")
            chi_d = chi_p + math.atan(-e / Delta)
            chi_err = wrap_angle(chi_d + crab_angle(chi_d, V, cur)
                                 - math.atan2(obs["v_water"], obs["u_water"]))
            r_ff = water_turn_rate(chi_p, kappa, V, cur, acc)[0]
            u_p, _, _, ok_p = crab_rates(chi_p, V, cur)
            _, fac_d, rate_d, ok_d = crab_rates(chi_d, V, cur, acc)
            r_chi = (kappa * u_p if ok_p else 0.0) - (Delta * U * math.sin(chi - chi_p)
                                                      / (Delta**2 + e**2))
            r_d = fac_d * r_chi + rate_d if ok_d else r_chi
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
