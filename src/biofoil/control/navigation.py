"""Autonomous waypoint navigation, the paper's procedure (steps 1-7):

1. at the sampling instant t_i, the look-ahead distance Delta_x = V Delta_T;
2. the path point ahead whose forward coordinate (along the nose) is Delta_x;
3. its lateral coordinate in body axes is Delta_y;
4. dy_bar = Delta_y / (V Delta_T), K and dtheta from the history (over Delta_T2);
5. the network gives theta_TE,i+1, clipped to the angle limit and reached by a linear ramp
   over Delta_T2 (clipped to the rate limit);
6. the panel method simulates to the next sampling instant;
7. repeat to the end of the path.

Under thrust (a case with a [gait], issue [swim] 6; docs/navigation.md): the controller steers
the BIAS the tail beats about (``Swimmer.schedule``): its observation's theta_TE and the
ramp's present angle, rate and acceleration are the bias's, its command is clipped to what
the gait leaves (``control.speed.steering_room``); with ``navigation.speed`` a PI speed loop
(:class:`biofoil.control.speed.SpeedLoop`) retunes the gait frequency at each sampling instant
before the steering command; the motion observed is the last beat's mean carried along the
turn (control.cycle_filter, control.speed.turn_lead), and the controllers get the gait
defaults control.speed.GAIT_OPTIONS (case_controller). Without a gait nothing of this runs.

Navigation error: perpendicular distance from the body reference point (centre of mass) to
the path, in chords.

In a [flow] current (issue [flow] part 6, control.water_nav) the path, its error, the start
check and the completion test, and the positions and velocities the controller observes are
inertial (sim.water.inertial_state: the water-frame state shifted by X_c(t), C(t)); the
speed loop holds the speed through the water. Still water runs the code it ran before.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from ..defaults import PAPER
from .paper import PaperController  # noqa: F401 (apps/demo.py imports it from here)
from .path import (  # noqa: F401 (moved to control.path; imported from here elsewhere)
    MAX_START_OFFSET_C,
    Path2D,
    PathError,
    arc_points,
    check_start,
    lookahead_point,
)
from .water_nav import observation  # noqa: F401 (moved to control.water_nav; public here)

DT2 = PAPER.dt2  # Delta_T2 of the training data [s]


class ControllerError(ValueError):
    """A controller that returned something other than a finite command."""


@dataclass
class NavResult:
    record: object                 # FreeRecord of the run
    path: Path2D
    t_sample: list = field(default_factory=list)
    commands_deg: list = field(default_factory=list)
    error_c: np.ndarray | None = None  # per recorded step, chords
    completed: bool = False
    final_distance_c: float = np.nan
    swimming: bool = False             # the case has a gait (the bias was steered)
    speed_target: float | None = None  # [m/s], navigation.speed
    speed_log: dict | None = None      # the speed loop's t [s], speed, frequency per update
    speed_transient_s: float = 5.0     # [s] left out of the speed figures
    current: object = None             # sim.water.Current of the run (None: still water)

    def summary(self, chord: float) -> dict:
        """The run's figures; with a gait also control.speed.speed_figures (the speed
        target, the cycle-mean speed error after the transient, mean power). In a current
        the speed figures are of the speed through the water (the record is inertial:
        control.water_nav.water_arrays) and ``mean_speed_water`` is added."""
        from .water_nav import water_arrays

        a = self.record.arrays()
        e = self.error_c
        out = {"rms_error_c": float(np.sqrt(np.mean(e**2))), "max_error_c": float(e.max()),
               "final_distance_c": float(self.final_distance_c),
               "mean_speed": float(np.mean(np.hypot(a["u"], a["v"]))),
               "duration_s": float(a["time"][-1]), "completed": bool(self.completed),
               "n_commands": len(self.commands_deg),
               "wake_fallback_steps": int(a["wake_fallback"].sum()),
               "backend": self.record.backend}
        aw = water_arrays(a, self.current)
        if self.current is not None:
            out["mean_speed_water"] = float(np.mean(np.hypot(aw["u"], aw["v"])))
        if self.swimming:
            from .speed import speed_figures

            out.update(speed_figures(aw, self.speed_target, self.speed_transient_s))
        return out


def navigate(case, path: Path2D, controller, sampling_s: float, lookahead_s: float,
             max_time_s: float, progress=None, ramp: str | None = None,
             speed: float | None = None, speed_options: dict | None = None,
             gait_filter: str | None = None) -> NavResult:
    """Run the procedure on a free-swimming case (its [schedule] is ignored) with any
    controller of the :class:`biofoil.control.controllers.Controller` protocol: ``reset()`` once,
    then ``act(observation(...))`` -> theta_TE command [rad] every ``sampling_s`` [s]. A
    non-finite command raises :class:`ControllerError`; a ``max_time_s`` of more than the
    case's ``solver.max_steps`` steps a ConfigError, before anything is allocated.

    ``ramp`` (None: the case's navigation.ramp, "smooth" by default): how the tail goes to
    each command, "linear" over max(Delta_T2, |change| / max rate) (the paper's, as its
    training data) or "smooth" (body.schedule.smooth_command: C2 from the present angle, rate
    and acceleration, over the shortest duration >= Delta_T2 within the rate limit).

    ``speed`` [m/s] (None: the case's navigation.speed, if any) and ``speed_options`` (None:
    its navigation.speed_options) run the speed loop of :mod:`biofoil.control.speed`; it
    needs a [gait] and a [drag] model (a ConfigError naming navigation.speed otherwise).
    ``gait_filter`` (None: the case's navigation.gait_filter, "cycle-mean" by default): with
    a gait, what the controller observes of the motion, its mean over the last gait period
    (:mod:`biofoil.control.cycle_filter`) or "none", the instantaneous state."""
    from ..body.schedule import Schedule, smooth_command
    from ..sim.clock import Simulation
    from ..sim.freeswim import Swimmer
    from ..sim.record import frame_at, inertial_points, wake_array
    from ..sim.water import inertial_state

    dt = case.solver.dt
    n_max = int(round(max_time_s / dt))
    if n_max > case.solver.max_steps:  # before anything is allocated
        from ..config import ConfigError

        raise ConfigError(f"navigation.max_time_s: {max_time_s:g} s is {n_max} steps of "
                          f"{dt:g} s, more than solver.max_steps = {case.solver.max_steps}")
    nav_cfg = getattr(case, "navigation", None)
    if speed is None:
        speed = getattr(nav_cfg, "speed", None)
    if speed_options is None:
        speed_options = dict(getattr(nav_cfg, "speed_options", None) or {})
    from .speed import check_speed

    check_speed(case, speed)
    sw = Swimmer(case)
    c = case.body.chord
    v = case.vehicle
    max_te, max_rate = np.radians(v.max_te_deg), np.radians(v.max_te_rate_deg_s)
    per = max(1, int(round(sampling_s / dt)))
    lag = max(1, int(round(DT2 / dt)))
    if ramp is None:
        ramp = getattr(getattr(case, "navigation", None), "ramp", "smooth")
    controller.reset()

    def xy() -> np.ndarray:
        """The centre of mass, inertial (sw.state itself in still water)."""
        st = inertial_state(sw)
        return np.array([st.x, st.y])

    check_start(path, xy(), c)
    recorders = sw.recorders(every=1)
    res = NavResult(recorders[0].result(), path, current=sw.current)
    swim = sw.gait is not None
    loop = None
    if swim:
        from .speed import TRANSIENT_S, SpeedLoop, steering_room

        res.swimming, res.speed_target = True, speed
        res.speed_transient_s = float(speed_options.get("transient_s", TRANSIENT_S))
        if speed is not None:
            try:
                loop = SpeedLoop.for_swimmer(sw, float(speed), sampling_s, **speed_options)
            except (TypeError, ValueError) as exc:
                from ..config import ConfigError

                raise ConfigError(str(exc)) from None
            res.speed_log = loop.log
    speeds = [float(np.hypot(sw.state.u, sw.state.v))]    # through the water
    if gait_filter is None:
        gait_filter = getattr(nav_cfg, "gait_filter", "cycle-mean")
    filt = None
    if swim and gait_filter == "cycle-mean":
        from .cycle_filter import CycleFilter
        from .speed import filter_lead, turn_lead

        # fed the water-frame state: the turn lead rotates the velocity through the water,
        # and the known current is added to the estimate at the present instant (observation)
        filt = CycleFilter(dt)
        filt.push(sw.state)
    hist_theta, hist_te = [sw.state.theta], [bias_angle(sw)]
    tight = path.tight_segments(2.0 * c)
    if tight:
        warnings.warn(f"path segments {tight} turn tighter than 2 chords; the vehicle may "
                      "not follow them", stacklevel=2)
    if sw.current is not None and sw.current.steady:   # control.water_nav.holdable
        from .water_nav import unholdable_segments

        V_nav = float(speed if speed is not None else case.initial.speed)
        bad = unholdable_segments(path, V_nav, sw.current.velocity(0.0))
        if bad:
            warnings.warn(f"path segments {bad} cannot be held at {V_nav:g} m/s through the "
                          f"water in the current {sw.current.velocity(0.0).tolist()} m/s (the "
                          "cross current as fast, or no headway); no feed-forward there",
                          stacklevel=2)
    errors = []
    nav = {"s_hint": path.project(xy())[0], "s_now": 0.0}

    def where(sim) -> None:
        """Before each step: the closest path point; stop at the path's end."""
        X = xy()
        s_now, _ = path.project(X, nav["s_hint"], 4.0 * c)
        nav["s_hint"] = nav["s_now"] = s_now
        if s_now >= path.length - 0.05 * c or (path.length - s_now < 0.5 * c and
                                                np.hypot(*(X - path.point(path.length)))
                                                < 0.5 * c):
            res.completed = True
            sim.stop("completed")

    def steer(sim) -> None:
        """Every sampling interval: observe, ask the controller, ramp to its command."""
        i_prev = max(0, len(hist_theta) - 1 - lag)
        if loop is not None:       # the speed loop first: the steering gets what it leaves
            loop.update(sw, speeds)
        st, th_prev = None, hist_theta[i_prev]
        if filt is not None:
            f_now = sw.gait.osc.frequency(sw.t)
            st, th_prev = filt.estimate(f_now), filt.estimate(f_now, i_prev + 1).theta
            st = turn_lead(st, filter_lead(f_now, dt))    # control.speed
        obs = observation(sw, path, nav["s_now"], lookahead_s, th_prev, hist_te[i_prev],
                          sampling_s, st, sim.last)
        if swim:
            obs["speed_target"] = speed
        raw = controller.act(obs)
        try:
            cmd = float(raw)
        except (TypeError, ValueError):
            cmd = float("nan")
        if not np.isfinite(cmd):
            raise ControllerError(f"controller {getattr(controller, 'name', controller)!r}"
                                  f" returned {raw!r} at t = {sw.t:g} s, expected a "
                                  "finite trailing-edge command [rad]")
        if swim:
            steer_bias(sw, cmd, ramp, steering_room(sw))
            res.t_sample.append(sw.t)
            res.commands_deg.append(float(np.degrees(sw.schedule.angles[-1])))
            return
        cmd = float(np.clip(cmd, -max_te, max_te))
        now, t0 = sw.theta_te(), sw.t
        if ramp == "smooth":
            sw.command(smooth_command(t0, now, sw.schedule.rate(t0), sw.schedule.accel(t0), cmd,
                                      DT2, max_rate, max_te))
        else:
            sw.command(Schedule((t0, t0 + max(DT2, abs(cmd - now) / max_rate)), (now, cmd)))
        res.t_sample.append(t0)
        res.commands_deg.append(float(np.degrees(cmd)))

    def track(sim) -> None:
        """After each step: the histories the controller and the error need."""
        hist_theta.append(sw.state.theta)
        hist_te.append(bias_angle(sw))
        speeds.append(float(np.hypot(sw.state.u, sw.state.v)))
        if filt is not None:
            filt.push(sw.state)
        errors.append(path.project(xy(), nav["s_hint"], 4.0 * c)[1] / c)
        if progress:
            progress(min(nav["s_now"] / path.length, 1.0))

    Simulation(sw, n_max, recorders=recorders, state_checks=sw.state_checks(), before=[where],
               after=[track], controller=steer, sampling_steps=per).run()
    res.record = recorders[0].finish()
    fr = frame_at(sw.current, sw.t)         # in a current the snapshot is made inertial
    res.record.snapshots.append((sw.t, inertial_points(sw.outline(), fr),
                                 inertial_points(wake_array(sw.flow.wake), fr)))
    res.error_c = np.asarray(errors) if errors else np.zeros(1)
    res.final_distance_c = float(np.hypot(*(xy() - path.point(path.length))) / c)
    return res


def bias_angle(sw) -> float:
    """The angle a controller steers [rad]: the trailing-edge angle without a gait, the bias
    the tail beats about (the steering schedule) with one."""
    return sw.theta_te() if sw.gait is None else float(sw.schedule.angle(sw.t))


def steer_bias(sw, cmd: float, ramp: str, room: tuple[float, float],
               interval: float = DT2) -> None:
    """Ramp the steering bias of the swimming ``sw`` to ``cmd`` [rad] clipped to
    ``room`` = (max angle, max rate) (control.speed.steering_room): from the bias's present
    angle, rate and acceleration, as the coasting vehicle's trailing edge (body.schedule):
    "smooth" (C2, at least ``interval``), "linear" (over max(interval, |change| / max rate))
    or "max-rate" (at the rate limit); held where the gait leaves no rate. The navigation's
    and the Gym env's (apps.gym_propulsion) one implementation."""
    from ..body.schedule import Schedule, smooth_command

    lim_a, lim_r = room
    t0, sch = sw.t, sw.schedule
    now = float(sch.angle(t0))
    cmd = float(np.clip(cmd, -lim_a, lim_a))
    if lim_r <= 0.0:
        sw.command(Schedule((t0,), (now,)))
        return
    if ramp == "smooth":
        sw.command(smooth_command(t0, now, sch.rate(t0), sch.accel(t0), cmd, interval, lim_r,
                                  lim_a))
        return
    h = abs(cmd - now) / lim_r
    if ramp != "max-rate":
        h = max(interval, h)
    sw.command(Schedule((t0, t0 + h), (now, cmd)) if h > 0 else Schedule((t0,), (now,)))


@dataclass
class NavSetup:
    """A navigation case file made ready to fly (:func:`prepare_case`): the case, its path,
    the controller built once (so that bad names and model files fail before anything is
    written), the model file it read (None: shipped) and that model's metadata."""

    case: object                   # a biofoil.config.NavCase
    path: Path2D
    controller: object
    model_path: object = None      # pathlib.Path | None
    meta: dict = field(default_factory=dict)

    def run(self, progress=None) -> NavResult:
        """:func:`navigate` with the case's [navigation] settings, its snapshots the start and
        the end; ``progress(k, 1000)`` with k the path fraction in thousandths."""
        nav = self.case.navigation
        self.case.output.snapshot_times = [0.0]  # the start; navigate() adds the end
        return navigate(self.case, self.path, self.controller, nav.sampling_s,
                        nav.lookahead_s, nav.max_time_s,
                        (lambda f: progress(int(1000 * f), 1000)) if progress else None,
                        nav.ramp, nav.speed, nav.speed_options, nav.gait_filter)

    def summary(self, res: NavResult) -> dict:
        """``res.summary`` in chords with the controller and its timing (summary.json)."""
        nav = self.case.navigation
        out = {**res.summary(self.case.body.chord), "controller": nav.controller,
               "sampling_s": nav.sampling_s, "lookahead_s": nav.lookahead_s,
               "ramp": nav.ramp}
        if res.swimming:
            out["speed_options"] = dict(nav.speed_options)
        return out


def prepare_case(case_file, controller: str | None = None, model=None) -> NavSetup:
    """Load a navigation case file and build its controller: ``controller`` (a name) and
    ``model`` (a model file) override the case's navigation.controller and navigation.model
    (a relative navigation.model is read beside the case file). Bad input raises ConfigError
    (or ModelError) naming the key: '--controller' when given, else the case's."""
    from pathlib import Path

    from ..config import ConfigError, NavCase, load_case
    from .protocol import check_name

    case_file = Path(case_file)
    case = load_case(case_file)
    if not isinstance(case, NavCase):
        raise ConfigError(f"{case_file}: waypoints: a navigation case needs [waypoints]")
    nav = case.navigation
    if controller is not None:
        nav.controller = check_name(controller, "--controller")
    path = Path2D(case.waypoints.points)
    mpath = Path(model) if model is not None else Path(nav.model) if nav.model else None
    if mpath is not None and not mpath.is_absolute() and model is None:
        mpath = case_file.parent / mpath
    ctrl = case_controller(case, str(mpath) if mpath else None,
                           "--controller" if controller is not None
                           else f"{case_file}: navigation.controller")
    meta = getattr(getattr(ctrl, "net", None), "meta", None) or getattr(
        getattr(ctrl, "model", None), "meta", None) or {}
    return NavSetup(case, path, ctrl, mpath, meta)


def case_controller(case, model: str | None = None, key: str = "navigation.controller"):
    """The controller of a NavCase (navigation.controller with its controller_options and
    ``model``); with a gait its ``max_te`` is the bias the gait leaves
    (control.speed.case_steering_limit), since it steers the bias."""
    from .protocol import ControllerContext, make_controller

    ctx = ControllerContext.from_case(case, model)
    if case.gait is not None:
        from dataclasses import replace

        from .speed import case_steering_limit

        ctx = replace(ctx, max_te=case_steering_limit(case))
    nav = case.navigation
    opts = nav.controller_options
    if case.gait is not None:
        from .speed import GAIT_OPTIONS

        opts = {**GAIT_OPTIONS.get(nav.controller, {}), **(opts or {})}
    return make_controller(nav.controller, ctx, opts, key)
