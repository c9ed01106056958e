"""A Gymnasium environment on the free-swimming vehicle: follow a waypoint path with the
trailing-edge command, the panel method with its shed wake as the simulator.

The public module is :mod:`biofoil.envs` (it checks the ``[rl]`` extra and registers the
environment). ``import biofoil.envs`` registers ``biofoil/Waypoint-v0``
(``gymnasium.make("biofoil/Waypoint-v0")``
after the import, or ``gymnasium.make("biofoil.envs:biofoil/Waypoint-v0")`` in one go).
Gymnasium 1.x no longer loads plugin entry points, so registration is on import only.

Frames and signs (docs/conventions.md, docs/envs.md). Inertial frame: x right, y up, angles
counter-clockwise. biofoil's body axes have x_b from the nose to the tail and y_b = x_b turned
by +90 deg, which is the vehicle's starboard side. theta_TE > 0 turns the tail toward +y_b and
the vehicle turns clockwise, to starboard. Every signed observation component below is
positive toward starboard / clockwise, the way a positive action turns the vehicle, so a
positive path-error component (0, 2, 4) asks for a positive action.

Observation (float32, shape (8,); lengths in chords c, clipped to the space's bounds):

====  =========================================================================  ===========
 i    component                                                                  bounds
====  =========================================================================  ===========
 0    e / c: signed cross-track distance from the centre of mass to the path,    [-10, 10]
      positive when the centre of mass is left of the path (seen along the path),
      so that the path lies to starboard of a vehicle heading along it
 1    dx / c: look-ahead point, coordinate along the nose (forward; = -x_b)      [-10, 10]
 2    dy / c: look-ahead point, lateral coordinate y_b (starboard positive)      [-10, 10]
 3    V / c [1/s]: speed of the centre of mass in chords per second              [0, 10]
 4    heading error / pi: path tangent at the closest point minus the nose       [-1, 1]
      direction, wrapped to (-pi, pi], positive clockwise
 5    theta_TE / max_te: trailing-edge angle                                     [-1, 1]
 6    mean trailing-edge rate over the last control interval / max rate          [-1, 1]
 7    yaw rate, clockwise positive [rad/s] / pi  (= -omega / pi)                 [-2, 2]
====  =========================================================================  ===========

The look-ahead point is the path point V * lookahead_s further along the path (in arc length)
than the closest point, or the path end (line-of-sight guidance). The paper's point (the one
whose coordinate along the nose is V * Delta_T) is not used: its forward coordinate is fixed
by construction and would carry no information. In a [flow] current X, V (3), e and the end
test are inertial (sim.water.inertial_state), the look-ahead's V is through the water.

Action: Box([-1], [1]) float32; a * max_te is the trailing-edge command. With ramp="smooth"
(the default, as ``navigation.navigate``) it is reached from the present angle, rate and
acceleration by a C2 ramp (body.schedule.smooth_command) over the shortest duration of at
least control_interval_s within the rate limit; with ramp="interval" by a linear ramp over
max(control_interval_s, |change| / max_rate) (the paper's ramps); with ramp="max-rate" linearly
at the rate limit, then held (cheaper: the body matrices are rebuilt only while the shape
changes). The solver then
steps to the next control instant (round(control_interval_s / dt) steps).

With a [gait] the action steers the bias the tail beats about, a * the angle the gait leaves
(control.speed.steering_room), within the rate it leaves; with ``propulsion=True`` the action
is Box([-1, -1], [1, 1]), (steering, thrust), the thrust setting the gait frequency, and the
observation has a 9th component, the gait frequency in the thrust's units
(:mod:`biofoil.apps.gym_propulsion`; docs/envs.md).

With ``sensors`` (True or a list of stations x / c; docs/envs.md) the observation ends with the
lateral line (sim.sensors): 2 n components, the taps' p - p_inf / (rho u_ref^2 / 2), i.e. Cp
(u_ref the case's), at the latest solved instant (zero at reset), upper side's stations then
lower's, clipped to [-10, 10]; ``env.sensor_stations`` names them. Without it nothing changes.

Reward per control interval [t0, t1], with e and theta_TE taken at its end:
    r = -|e| / c - rate_weight * min(1, |theta_TE(t1) - theta_TE(t0)| / (max_rate (t1 - t0)))
(e unclipped). Terminated at the end of the path (the tracked arc length within 0.05 c of its
length, or within half a chord of it and the centre of mass within half a chord of the end
point; checked every solver step, so the last interval may be shorter) or when the solver
diverges (``SimulationDiverged``: reward -diverge_penalty, info["diverged"] True, info["cause"]
the message, the observation the last finite one), or, with ``max_error_c``, once the path
error exceeds it (reward less diverge_penalty, info["lost"] True). Truncated at max_time_s
(default 1.5 L / V, V the initial speed through the water; in a steady [flow] current 1.5 x
the time at the ground speed V cos beta + C_t of each segment, control.water_nav.ground_time).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..config import ConfigError, FreeCase, NavCase, parse_case
from ..control.navigation import Path2D, PathError
from ..control.rl import OBS_HIGH, OBS_LOW, features
from ..control.speed import steering_room
from ..control.water_nav import ground_time
from ..defaults import PAPER
from ..sim.water import inertial_outline_wake, inertial_state
from . import gym_paths
from .gym_paths import PATH_FAMILIES, random_path, value_range
from .gym_propulsion import Propulsion, bias_now, check_propulsion, command_bias

ENV_ID = "biofoil/Waypoint-v0"
__all__ = ["ENV_ID", "OBS_NAMES", "PATH_FAMILIES", "RAMPS", "WaypointEnv", "random_path"]
RAMPS = ("smooth", "interval", "max-rate")

OBS_NAMES = ("cross_track_c", "ahead_x_c", "ahead_y_c", "speed_c", "heading_error_pi",
             "theta_te", "theta_te_rate", "yaw_rate_pi")
_OBS_LOW, _OBS_HIGH = OBS_LOW, OBS_HIGH     # control.rl: the table above, one definition


class WaypointEnv(gym.Env):
    """Waypoint following with the trailing-edge command (spaces, reward and termination in
    the module docstring and docs/envs.md).

    case: a FreeCase / NavCase or its dictionary (the vehicle, solver and initial pose; its
    [schedule] gives only the initial trailing-edge angle); default: the paper's vehicle.
    path: fixed waypoints (N, 2) [m] or a Path2D, inertial frame; default: a NavCase's
    waypoints, else a path drawn at each reset from ``path_family`` (laid from the initial
    position along the initial heading).
    control_interval_s [s]: time between actions (0.25: the paper's sampling, 100 steps of the
    default dt); lookahead_s [s]: look-ahead distance over the speed (default 1.0, or the
    NavCase's navigation values). speed_c [chords/s]: initial speed, a number or a (low, high)
    range drawn uniformly at each reset; default: the case's initial speed when a case is
    given, else (1.2, 2.2), the error map's range. path_length_c, radius_c: ranges of the
    random families, in chords. rate_weight: weight of the rate penalty; diverge_penalty: the
    reward on divergence; max_time_s [s]: truncation time (default 1.5 L / V). max_error_c
    [chords]: terminate as lost (the reward less diverge_penalty, info["lost"] True) once the
    path error exceeds it (None: never). sensors: None (none), True (the case's [sensors]
    stations, else sim.sensors.DEFAULT_STATIONS) or stations x / c in [0, 1]: the lateral
    line's Cp appended to the observation (module docstring).
    render_mode "rgb_array": ``render()`` returns an (H, W, 3) uint8 frame, H, W = render_size.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, case=None, path=None, *, control_interval_s: float | None = None,
                 lookahead_s: float | None = None, speed_c=None,
                 path_family: str | Sequence[str] = PATH_FAMILIES,
                 path_length_c=(8.0, 20.0), radius_c=(3.0, 32.0), rate_weight: float = 0.1,
                 diverge_penalty: float = 50.0, max_time_s: float | None = None,
                 ramp: str = "smooth", max_error_c: float | None = None,
                 render_mode: str | None = None, render_size: tuple[int, int] = (480, 480),
                 propulsion: bool = False, sensors=None):
        given = case is not None
        if case is None:
            case = FreeCase()
        elif isinstance(case, dict):
            data = dict(case)
            if not ({"vehicle", "initial", "schedule", "waypoints", "navigation",
                     "motion"} & set(data)):
                data["vehicle"] = {}      # parse as a free-swimming case
            case = parse_case(data, "WaypointEnv case")
        if not isinstance(case, FreeCase):
            raise ConfigError("WaypointEnv: case: expected a free-swimming case (FreeCase, "
                              f"NavCase or its dictionary), got {type(case).__name__}")
        why = check_propulsion(case, bool(propulsion))
        if why:
            raise ConfigError(why)
        self.use_propulsion, self.propulsion = bool(propulsion), None
        nav = case.navigation if isinstance(case, NavCase) else None
        if path is None and nav is not None:
            path = case.waypoints.points
        self.case = case.model_copy(update={"output": case.output.model_copy(
            update={"n_snapshots": 0, "snapshot_times": []})})
        self.chord = c = case.body.chord
        try:
            self.fixed_path = (path if isinstance(path, Path2D) or path is None
                               else Path2D(path))
        except PathError as exc:
            raise ConfigError(f"WaypointEnv: path: {exc}") from None
        ci = control_interval_s if control_interval_s is not None else (
            nav.sampling_s if nav else PAPER.sampling_s)
        la = lookahead_s if lookahead_s is not None else (nav.lookahead_s if nav else
                                                          PAPER.lookahead_s)
        for name, v in (("control_interval_s", ci), ("lookahead_s", la)):
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ConfigError(f"WaypointEnv: {name}: expected a positive number, got {v!r}")
        dt = case.solver.dt
        self.n_sub = max(1, int(round(ci / dt)))
        self.control_interval_s = self.n_sub * dt
        self.lookahead_s = float(la)
        if speed_c is None:
            speed_c = case.initial.speed / c if given else (1.2, 2.2)
        self.speed_c = value_range("speed_c", speed_c)
        fam = (path_family,) if isinstance(path_family, str) else tuple(path_family)
        bad = [f for f in fam if f not in PATH_FAMILIES]
        if bad or not fam:
            raise ConfigError(f"WaypointEnv: path_family: {bad[0] if bad else fam!r} is not one "
                              f"of {PATH_FAMILIES}")
        self.path_family = fam
        self.path_length_c = value_range("path_length_c", path_length_c)
        self.radius_c = value_range("radius_c", radius_c)
        gym_paths.check_numbers(rate_weight, diverge_penalty, max_time_s, max_error_c)
        self.sensor_stations = gym_paths.sensor_stations(case, sensors)
        if max_time_s is None and nav is not None:
            max_time_s = nav.max_time_s
        self.rate_weight, self.diverge_penalty = float(rate_weight), float(diverge_penalty)
        self.max_error_c = None if max_error_c is None else float(max_error_c)
        if ramp not in RAMPS:
            raise ConfigError(f"WaypointEnv: ramp: expected one of {RAMPS}, got {ramp!r}")
        self.ramp = ramp
        self.max_time_s = max_time_s
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"WaypointEnv: render_mode: expected one of "
                              f"{self.metadata['render_modes']} or None, got {render_mode!r}")
        self.render_mode = render_mode
        self.render_size = (int(render_size[0]), int(render_size[1]))
        v = case.vehicle
        self.max_te, self.max_rate = math.radians(v.max_te_deg), math.radians(v.max_te_rate_deg_s)
        n = 2 if self.use_propulsion else 1
        self.action_space = spaces.Box(-1.0, 1.0, shape=(n,), dtype=np.float32)
        lo, hi = ((np.append(_OBS_LOW, -1), np.append(_OBS_HIGH, 1)) if self.use_propulsion
                  else (_OBS_LOW, _OBS_HIGH))
        lo, hi = gym_paths.sensor_bounds(lo, hi, self.sensor_stations)
        self.observation_space = spaces.Box(lo.astype(np.float32), hi.astype(np.float32),
                                            dtype=np.float32)
        self.swimmer = self._reader = None
        self.path: Path2D | None = None

    # ----------------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode: the vehicle at the case's initial pose, at speed V (speed_c
        drawn or fixed), on the fixed path or one drawn from the seeded family.
        ``options`` may hold "path" (waypoints [m], inertial) and "speed_c" [chords/s] for
        this episode only. Returns (observation, info)."""
        from ..sim.clock import Simulation
        from ..sim.freeswim import Swimmer
        from ..sim.sensors import SensorReader

        super().reset(seed=seed)
        opts = dict(options or {})
        unknown = set(opts) - {"path", "speed_c"}
        if unknown:
            raise ConfigError(f"WaypointEnv.reset: options: unknown key {sorted(unknown)[0]!r}")
        rng, c, ini = self.np_random, self.chord, self.case.initial
        lo, hi = value_range("speed_c", opts["speed_c"]) if "speed_c" in opts else self.speed_c
        V = c * (lo if lo == hi else float(rng.uniform(lo, hi)))
        if "path" in opts:
            try:
                path = opts["path"] if isinstance(opts["path"], Path2D) else Path2D(opts["path"])
            except PathError as exc:
                raise ConfigError(f"WaypointEnv.reset: options: path: {exc}") from None
        elif self.fixed_path is not None:
            path = self.fixed_path
        else:
            fam = self.path_family[int(rng.integers(len(self.path_family)))]
            local = random_path(rng, c, fam, self.path_length_c, self.radius_c)
            h = math.radians(ini.heading_deg) - math.pi     # local frame heads toward -x
            R = np.array([[math.cos(h), -math.sin(h)], [math.sin(h), math.cos(h)]])
            path = Path2D(local @ R.T + np.array([ini.x, ini.y]))
        self.path = path
        case = self.case.model_copy(update={"initial": ini.model_copy(update={"speed": V})})
        self.swimmer = sw = Swimmer(case)
        if self.sensor_stations is not None:
            self._reader = SensorReader(sw, self.sensor_stations)
        self._sim = Simulation(sw, 2**62, state_checks=sw.state_checks(), after=[self._track])
        self._t_max = (self.max_time_s if self.max_time_s is not None else 1.5 * (
            path.length / max(V, 1e-6) if sw.current is None or not sw.current.steady
            else ground_time(path, V, sw.current.velocity(0.0))))   # control.water_nav
        self._s_hint = path.project(self._xy())[0]
        self._rate = 0.0
        self._done = False
        self._diverged, self._cause, self._completed, self._lost = False, "", False, False
        self._traj = [self._xy()]
        self._target = self._xy()
        sw.command(type(sw.schedule)((sw.t,), (bias_now(sw),)))
        if self.use_propulsion:
            self.propulsion = Propulsion(sw, self.control_interval_s)
        self._obs = self._observe()
        return self._obs.copy(), self._info()

    def step(self, action):
        """One control interval: ramp the trailing edge toward action * max_te, step the
        solver to the next control instant (or the path end, or a divergence). Returns
        (observation, reward, terminated, truncated, info)."""
        from ..body.schedule import Schedule, smooth_command
        from ..sim.simulation import SimulationDiverged

        if self.swimmer is None:
            raise RuntimeError("WaypointEnv.step: call reset() first")
        if self._done:
            raise RuntimeError("WaypointEnv.step: the episode has ended; call reset()")
        act = np.asarray(action, dtype=float).reshape(-1)
        a = float(np.clip(act[0], -1.0, 1.0))
        if not np.all(np.isfinite(act)):
            raise ValueError(f"WaypointEnv.step: action: not finite ({action!r})")
        sw, c = self.swimmer, self.chord
        cmd, now, t0 = a * self.max_te, sw.theta_te(), sw.t
        ramp = abs(cmd - now) / self.max_rate
        if sw.gait is not None:
            if self.propulsion is not None:
                self.propulsion.apply(sw, float(act[1]) if act.size > 1 else 0.0)
            now, self._room = command_bias(sw, a, self.ramp, self.control_interval_s)
        elif self.ramp == "smooth":
            sw.command(smooth_command(t0, now, sw.schedule.rate(t0), sw.schedule.accel(t0),
                                      cmd, self.control_interval_s, self.max_rate,
                                      self.max_te))
        else:
            if self.ramp == "interval":
                ramp = max(self.control_interval_s, ramp)
            sw.command(Schedule((t0, t0 + ramp), (now, cmd)) if ramp > 0
                       else Schedule((t0,), (now,)))
        try:
            self._sim.run(self.n_sub)
        except SimulationDiverged as exc:
            self._diverged, self._cause, self._done = True, str(exc), True
            return self._obs.copy(), -self.diverge_penalty, True, False, self._info()
        elapsed = sw.t - t0
        self._rate = (bias_now(sw) - now) / elapsed
        self._obs = obs = self._observe()
        reward = (-abs(self._e) / c
                  - self.rate_weight * min(abs(self._rate) / self._limits()[1], 1.0))
        self._lost = (self.max_error_c is not None and not self._completed
                      and abs(self._e) / c > self.max_error_c)
        if self._lost:
            reward -= self.diverge_penalty
        terminated = self._completed or self._lost
        truncated = (not terminated) and sw.t >= self._t_max - 1e-9
        self._done = terminated or truncated
        return obs.copy(), float(reward), terminated, truncated, self._info()

    def _track(self, sim) -> None:
        """After each solver step (a clock hook): the trajectory, the tracked arc length (the
        body moves a small fraction of a chord per step), the stop at the path's end."""
        X = self._xy()
        self._traj.append(X)
        self._s_hint = self.path.project(X, self._s_hint, self.chord)[0]
        if self._at_end(X):
            self._completed = True
            sim.stop("completed")

    # ----------------------------------------------------------------------------------------
    def _xy(self) -> np.ndarray:
        st = inertial_state(self.swimmer)   # in a [flow] current: + X_c(t) (sim.water)
        return np.array([st.x, st.y], dtype=float)

    def _at_end(self, X) -> bool:
        p, c, s = self.path, self.chord, self._s_hint
        return bool(s >= p.length - 0.05 * c or (p.length - s < 0.5 * c and np.hypot(
            *(X - p.point(p.length))) < 0.5 * c))

    def cross_track(self) -> float:
        """Signed distance [m] from the centre of mass to the path at the closest point
        (searched within 4 chords of the tracked arc length), inertial frame: positive when
        the centre of mass is left of the path seen along the path's direction (the path
        then lies to starboard of a vehicle heading along it)."""
        p, X = self.path, self._xy()
        s = p.project(X, self._s_hint, 4.0 * self.chord)[0]
        P, T = p.point(s), p.tangent(s)
        return float(T[0] * (X - P)[1] - T[1] * (X - P)[0])

    def _observe(self) -> np.ndarray:
        sw, c, p = self.swimmer, self.chord, self.path
        st, X = inertial_state(sw), self._xy()
        V, V_w = float(np.hypot(st.u, st.v)), float(np.hypot(sw.state.u, sw.state.v))
        self._e = self.cross_track()
        self._target = p.point(min(p.length, self._s_hint + V_w * self.lookahead_s))
        o = features(X, st.theta, st.omega, V, V_w, p, self._s_hint, self._e,
                     self.lookahead_s, bias_now(sw), self._rate, self._limits(), c)
        if self.propulsion is not None:
            o.append(self.propulsion.level(sw.gait.osc.frequency(sw.t)))
        if self._reader is not None:   # the lateral line's Cp at the latest solved instant
            o += list(self._reader.read(self._sim.last) / self._reader.q_ref)
        o = np.array(o)
        o = np.nan_to_num(o, nan=0.0, posinf=1e3, neginf=-1e3)
        sp = self.observation_space
        return np.clip(o.astype(np.float32), sp.low, sp.high)

    def _limits(self) -> tuple[float, float]:
        """(angle, rate) the action's -1..1 and the rate penalty scale to: the vehicle's
        limits, or with a gait what it leaves to the bias (control.speed.steering_room)."""
        sw = self.swimmer
        if sw is None or sw.gait is None:
            return self.max_te, self.max_rate
        a, r = steering_room(sw)
        return max(a, 1e-9), max(r, 1e-9)

    def _info(self) -> dict:
        sw, c = self.swimmer, self.chord
        return {"t": float(sw.t), "error_c": float(abs(self._e) / c),
                "progress": float(min(self._s_hint / self.path.length, 1.0)),
                "path_length_c": float(self.path.length / c),
                "theta_te_deg": float(math.degrees(sw.theta_te())),
                "completed": bool(self._completed), "diverged": bool(self._diverged),
                "lost": bool(getattr(self, "_lost", False)),
                "cause": self._cause, **self._gait_info()}

    def _gait_info(self) -> dict:
        g, t = self.swimmer.gait, self.swimmer.t
        if g is None:
            return {}
        return {"gait_frequency": float(g.osc.frequency(t)),
                "gait_frequency_target": float(g.osc.target()[0]),
                "bias_deg": float(math.degrees(bias_now(self.swimmer)))}

    # ----------------------------------------------------------------------------------------
    def render(self):
        """An (H, W, 3) uint8 frame (render_mode "rgb_array"): the path and waypoints, the
        trajectory so far, the body outline, the shed wake (point vortices coloured by the
        sign of their circulation) and the look-ahead point, in chords. None (with a warning)
        when the environment was made without a render mode."""
        if self.render_mode is None:
            gym.logger.warn("WaypointEnv.render: no render_mode given (use "
                            "render_mode='rgb_array')")
            return None
        if self.swimmer is None:
            raise RuntimeError("WaypointEnv.render: call reset() first")
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        W, H = self.render_size
        c, sw, p = self.chord, self.swimmer, self.path
        fig = Figure(figsize=(W / 100.0, H / 100.0), dpi=100)
        canvas = FigureCanvasAgg(fig)
        ax = fig.add_axes((0.08, 0.07, 0.9, 0.86))
        pp = p.point(np.linspace(0.0, p.length, 400)) / c
        ax.plot(pp[:, 0], pp[:, 1], "k--", lw=1)
        ax.plot(p.waypoints[:, 0] / c, p.waypoints[:, 1] / c, "k+", ms=8)
        tr = np.array(self._traj) / c
        ax.plot(tr[:, 0], tr[:, 1], color="tab:red", lw=1.2)
        wk, (out, wp) = sw.flow.wake, inertial_outline_wake(sw)   # inertial (sim.water)
        out, wp, X = out / c, wp / c, self._xy() / c
        col = np.where(np.asarray(wk.gamma) > 0, "tab:red", "tab:blue")
        if wk.m:
            ax.scatter(wp[:, 0], wp[:, 1], s=2, lw=0, c=col)
        ax.fill(out[:, 0], out[:, 1], fc="tab:blue", ec="navy", alpha=0.8, zorder=3)
        ax.plot(*(self._target / c), "o", mfc="none", mec="tab:green")
        allp = np.vstack([pp, tr, out])
        lo, hi = allp.min(axis=0) - 1.5, allp.max(axis=0) + 1.5
        mid, half = 0.5 * (lo + hi), 0.5 * max(*(hi - lo))
        ax.set_xlim(mid[0] - half * W / H, mid[0] + half * W / H)
        ax.set_ylim(mid[1] - half, mid[1] + half)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x / c", fontsize=7, labelpad=1)
        ax.set_title(f"t = {sw.t:.2f} s   error = {abs(self._e) / c:.3f} c   "
                     f"theta_TE = {math.degrees(sw.theta_te()):.1f} deg", fontsize=8)
        ax.tick_params(labelsize=7)
        # inset: the body and its near wake, 4 chords across, centred on the centre of mass
        ins = fig.add_axes((0.66, 0.68, 0.3, 0.23))
        ins.plot(pp[:, 0], pp[:, 1], "k--", lw=0.8)
        near = (np.hypot(*(wp - X).T) < 3.0) if wk.m else np.zeros(0, bool)
        if near.any():
            ins.scatter(wp[near, 0], wp[near, 1], s=4, lw=0, c=col[near])
        ins.fill(out[:, 0], out[:, 1], fc="tab:blue", ec="navy", alpha=0.8)
        ins.set_xlim(X[0] - 2.0, X[0] + 2.0)
        ins.set_ylim(X[1] - 1.5, X[1] + 1.5)
        ins.set_aspect("equal", adjustable="box")
        ins.set_xticks([])
        ins.set_yticks([])
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()

    def close(self):
        self.swimmer = None

