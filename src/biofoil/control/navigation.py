"""Autonomous waypoint navigation, the paper's procedure (steps 1-7):

1. at the sampling instant t_i, the look-ahead distance Delta_x = V Delta_T;
2. the path point ahead whose forward coordinate (along the nose) is Delta_x;
3. its lateral coordinate in body axes is Delta_y;
4. dy_bar = Delta_y / (V Delta_T), K and dtheta from the history (over Delta_T2);
5. the network gives theta_TE,i+1, clipped to the angle limit and reached by a linear ramp
   over Delta_T2 (clipped to the rate limit);
6. the panel method simulates to the next sampling instant;
7. repeat to the end of the path.

Navigation error: perpendicular distance from the body reference point (centre of mass) to
the path, in chords.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicSpline

from ..defaults import PAPER, wrap_angle
from .paper import PaperController  # noqa: F401 (apps/demo.py imports it from here)

DT2 = PAPER.dt2  # Delta_T2 of the training data [s]


class PathError(ValueError):
    """Waypoints that cannot make a path, or a start the vehicle cannot fly it from."""


MAX_START_OFFSET_C = 10.0
"""The farthest [chords] the vehicle may start from the path: a start farther away is refused
(the controllers steer onto a path from nearby; they are not a homing law)."""


def check_start(path: Path2D, x: np.ndarray, chord: float) -> None:
    """A PathError (one line naming ``initial``) unless the vehicle at ``x`` [m] can fly the
    path: not at or past its end, and within MAX_START_OFFSET_C chords of it."""
    s, d = path.project(np.asarray(x, dtype=float))
    end = float(np.hypot(*(np.asarray(x) - path.point(path.length))))
    start = float(np.hypot(*(np.asarray(x) - path.point(0.0))))
    # at the end, and nearer the end than the start (a closed path's start is its end too)
    if (s >= path.length - 0.5 * chord and end < max(abs(d), 0.5 * chord) + 1e-12
            and end < start - 0.01 * chord):
        raise PathError(f"initial: the vehicle starts at the end of the path ({end / chord:.2f}"
                        " c from its last waypoint); start it before the end")
    if abs(d) > MAX_START_OFFSET_C * chord:
        raise PathError(f"initial: the vehicle starts {abs(d) / chord:.1f} c from the path, "
                        f"more than {MAX_START_OFFSET_C:g} c; start it near the path")


class ControllerError(ValueError):
    """A controller that returned something other than a finite command."""


class Path2D:
    """Cubic spline through the waypoints, parameterised by arc length (chord-length knots,
    then re-parameterised on a dense table)."""

    def __init__(self, points, n_dense: int = 4000):
        p = np.asarray(points, dtype=float)
        if p.ndim != 2 or p.shape[1] != 2:
            raise PathError("waypoints.points: expected a list of [x, y] pairs")
        if len(p) < 2:
            raise PathError(f"waypoints.points: need at least 2 waypoints, got {len(p)}")
        if not np.all(np.isfinite(p)):
            raise PathError("waypoints.points: NaN or infinite coordinate")
        seg = np.hypot(*np.diff(p, axis=0).T)
        if np.any(seg <= 1e-12 * max(1.0, np.abs(p).max())):
            i = int(np.argmin(seg))
            raise PathError(f"waypoints.points: consecutive duplicates at index {i} and {i + 1}")
        u = np.concatenate([[0.0], np.cumsum(seg)])
        sp = CubicSpline(u, p, bc_type="natural")
        uu = np.linspace(0.0, u[-1], n_dense)
        xy = sp(uu)
        s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
        self.waypoints = p
        self.length = float(s[-1])
        self._s, self._xy = s, xy
        self._u_of_s = np.interp
        self._uu = uu
        self._sp = sp

    def point(self, s) -> np.ndarray:
        u = np.interp(s, self._s, self._uu)
        return self._sp(u)

    def tangent(self, s) -> np.ndarray:
        u = np.interp(s, self._s, self._uu)
        d = self._sp(u, 1)
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def curvature(self, s) -> np.ndarray:
        u = np.interp(s, self._s, self._uu)
        d1, d2 = self._sp(u, 1), self._sp(u, 2)
        return np.abs(d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]) / np.linalg.norm(
            d1, axis=-1) ** 3

    def project(self, x: np.ndarray, s_hint: float | None = None, window: float | None = None):
        """(arc length of the closest path point, distance). Searching near ``s_hint`` keeps
        the projection from jumping to another branch of a self-approaching path."""
        xy, s = self._xy, self._s
        if s_hint is not None and window is not None:
            m = (s >= s_hint - window) & (s <= s_hint + window)
            xy, s = xy[m], s[m]
        d = np.hypot(xy[:, 0] - x[0], xy[:, 1] - x[1])
        i = int(np.argmin(d))
        # refine on the neighbouring segments
        lo, hi = max(i - 1, 0), min(i + 1, len(s) - 1)
        best_s, best_d = s[i], d[i]
        for j in range(lo, hi):
            a, b = xy[j], xy[j + 1]
            ab = b - a
            t = float(np.clip((x - a) @ ab / max(ab @ ab, 1e-300), 0.0, 1.0))
            q = a + t * ab
            dd = float(np.hypot(*(x - q)))
            if dd < best_d:
                best_d, best_s = dd, s[j] + t * (s[j + 1] - s[j])
        return float(best_s), float(best_d)

    def signed_curvature(self, s) -> np.ndarray:
        """Signed curvature [1/m] at arc length ``s`` [m]: positive where the path turns
        counter-clockwise (to its left), inertial frame."""
        u = np.interp(s, self._s, self._uu)
        d1, d2 = self._sp(u, 1), self._sp(u, 2)
        return (d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]) / np.linalg.norm(
            d1, axis=-1) ** 3

    def frame(self, x: np.ndarray, s: float) -> tuple[float, float]:
        """(signed cross-track error [m], path tangent angle [rad]) of the inertial point
        ``x`` [m] relative to the path point at arc length ``s`` [m]. The error is positive
        when ``x`` lies to the left of the path (the side its normal n = (-t_y, t_x) points
        to); the tangent angle is atan2(t_y, t_x), counter-clockwise from +x."""
        p, t = self.point(s), self.tangent(s)
        return (float((x[0] - p[0]) * -t[1] + (x[1] - p[1]) * t[0]),
                float(np.arctan2(t[1], t[0])))

    def tight_segments(self, min_radius: float) -> list[int]:
        """Indices of waypoint segments where the path turns tighter than ``min_radius``."""
        out = []
        w_s = [self.project(w)[0] for w in self.waypoints]
        for i in range(len(w_s) - 1):
            ss = np.linspace(w_s[i], w_s[i + 1], 50)
            if np.any(self.curvature(ss) * min_radius > 1.0):
                out.append(i)
        return out


def arc_points(radius: float, length: float, spacing: float) -> np.ndarray:
    """Points of an arc from the origin heading toward -x, turning toward +y."""
    n = max(3, int(np.ceil(length / spacing)) + 1)
    phi = np.linspace(0.0, length / radius, n)
    return np.column_stack([-radius * np.sin(phi), radius * (1.0 - np.cos(phi))])


@dataclass
class NavResult:
    record: object                 # FreeRecord of the run
    path: Path2D
    t_sample: list = field(default_factory=list)
    commands_deg: list = field(default_factory=list)
    error_c: np.ndarray | None = None  # per recorded step, chords
    completed: bool = False
    final_distance_c: float = np.nan

    def summary(self, chord: float) -> dict:
        a = self.record.arrays()
        e = self.error_c
        return {"rms_error_c": float(np.sqrt(np.mean(e**2))), "max_error_c": float(e.max()),
                "final_distance_c": float(self.final_distance_c),
                "mean_speed": float(np.mean(np.hypot(a["u"], a["v"]))),
                "duration_s": float(a["time"][-1]), "completed": bool(self.completed),
                "n_commands": len(self.commands_deg),
                "wake_fallback_steps": int(a["wake_fallback"].sum()),
                "backend": self.record.backend}


def navigate(case, path: Path2D, controller, sampling_s: float, lookahead_s: float,
             max_time_s: float, progress=None, ramp: str | None = None) -> NavResult:
    """Run the procedure on a free-swimming case (its [schedule] is ignored) with any
    controller of the :class:`biofoil.control.controllers.Controller` protocol: ``reset()`` once,
    then ``act(observation(...))`` -> theta_TE command [rad] every ``sampling_s`` [s]. A
    non-finite command raises :class:`ControllerError`; a ``max_time_s`` of more than the
    case's ``solver.max_steps`` steps a ConfigError, before anything is allocated.

    ``ramp`` (None: the case's navigation.ramp, "smooth" by default): how the tail goes to
    each command, "linear" over max(Delta_T2, |change| / max rate) (the paper's, as its
    training data) or "smooth" (body.schedule.smooth_command: C2 from the present angle, rate
    and acceleration, over the shortest duration >= Delta_T2 within the rate limit)."""
    from ..body.schedule import Schedule, smooth_command
    from ..sim.clock import Simulation
    from ..sim.freeswim import Swimmer
    from ..sim.record import wake_array

    dt = case.solver.dt
    n_max = int(round(max_time_s / dt))
    if n_max > case.solver.max_steps:  # before anything is allocated
        from ..config import ConfigError

        raise ConfigError(f"navigation.max_time_s: {max_time_s:g} s is {n_max} steps of "
                          f"{dt:g} s, more than solver.max_steps = {case.solver.max_steps}")
    sw = Swimmer(case)
    c = case.body.chord
    v = case.vehicle
    max_te, max_rate = np.radians(v.max_te_deg), np.radians(v.max_te_rate_deg_s)
    per = max(1, int(round(sampling_s / dt)))
    lag = max(1, int(round(DT2 / dt)))
    if ramp is None:
        ramp = getattr(getattr(case, "navigation", None), "ramp", "smooth")
    controller.reset()
    check_start(path, np.array([sw.state.x, sw.state.y]), c)
    recorders = sw.recorders(every=1)
    res = NavResult(recorders[0].result(), path)
    hist_theta, hist_te = [sw.state.theta], [sw.theta_te()]
    tight = path.tight_segments(2.0 * c)
    if tight:
        warnings.warn(f"path segments {tight} turn tighter than 2 chords; the vehicle may "
                      "not follow them", stacklevel=2)
    errors = []
    nav = {"s_hint": path.project(np.array([sw.state.x, sw.state.y]))[0], "s_now": 0.0}

    def where(sim) -> None:
        """Before each step: the closest path point; stop at the path's end."""
        X = np.array([sw.state.x, sw.state.y])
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
        obs = observation(sw, path, nav["s_now"], lookahead_s, hist_theta[i_prev],
                          hist_te[i_prev], sampling_s)
        raw = controller.act(obs)
        try:
            cmd = float(raw)
        except (TypeError, ValueError):
            cmd = float("nan")
        if not np.isfinite(cmd):
            raise ControllerError(f"controller {getattr(controller, 'name', controller)!r}"
                                  f" returned {raw!r} at t = {sw.t:g} s, expected a "
                                  "finite trailing-edge command [rad]")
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
        hist_te.append(sw.theta_te())
        errors.append(path.project(np.array([sw.state.x, sw.state.y]), nav["s_hint"],
                                   4.0 * c)[1] / c)
        if progress:
            progress(min(nav["s_now"] / path.length, 1.0))

    Simulation(sw, n_max, recorders=recorders, state_checks=sw.state_checks(), before=[where],
               after=[track], controller=steer, sampling_steps=per).run()
    res.record = recorders[0].finish()
    res.record.snapshots.append((sw.t, sw.outline(), wake_array(sw.flow.wake)))
    res.error_c = np.asarray(errors) if errors else np.zeros(1)
    X = np.array([sw.state.x, sw.state.y])
    res.final_distance_c = float(np.hypot(*(X - path.point(path.length))) / c)
    return res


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
                        nav.ramp)

    def summary(self, res: NavResult) -> dict:
        """``res.summary`` in chords with the controller and its timing (summary.json)."""
        nav = self.case.navigation
        return {**res.summary(self.case.body.chord), "controller": nav.controller,
                "sampling_s": nav.sampling_s, "lookahead_s": nav.lookahead_s,
                "ramp": nav.ramp}


def prepare_case(case_file, controller: str | None = None, model=None) -> NavSetup:
    """Load a navigation case file and build its controller: ``controller`` (a name) and
    ``model`` (a model file) override the case's navigation.controller and navigation.model
    (a relative navigation.model is read beside the case file). Bad input raises ConfigError
    (or ModelError) naming the key: '--controller' when given, else the case's."""
    from pathlib import Path

    from ..config import ConfigError, NavCase, load_case
    from .protocol import ControllerContext, check_name, make_controller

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
    ctrl = make_controller(nav.controller,
                           ControllerContext.from_case(case, str(mpath) if mpath else None),
                           nav.controller_options, "--controller" if controller is not None
                           else f"{case_file}: navigation.controller")
    meta = getattr(getattr(ctrl, "net", None), "meta", None) or getattr(
        getattr(ctrl, "model", None), "meta", None) or {}
    return NavSetup(case, path, ctrl, mpath, meta)


def observation(sw, path: Path2D, s_now: float, lookahead_s: float, theta_prev: float,
                theta_te_prev: float, sampling_s: float = DT2) -> dict:
    """The observation a controller's ``act`` receives (see
    :mod:`biofoil.control.controllers` for the
    protocol), built from a :class:`~biofoil.sim.freeswim.Swimmer` at its current state and a path.

    ``s_now`` [m] is the arc length of the path point closest to the centre of mass (from
    :meth:`Path2D.project`); ``theta_prev`` and ``theta_te_prev`` [rad] are the pitch and the
    trailing-edge angle Delta_T2 = 0.25 s earlier (the current ones at the start).

    Keys (SI units, radians, inertial frame: x right, y up, angles counter-clockwise from +x,
    unless said otherwise):

    * ``t``, ``dt``, ``sampling_s``, ``lookahead_s`` [s]: time, solver step, controller
      sampling interval, look-ahead time Delta_T1; ``chord`` [m]; ``max_te`` [rad],
      ``max_te_rate`` [rad/s]: the vehicle's trailing-edge limits.
    * ``x`` (2,) [m]: centre of mass; ``u``, ``v`` [m/s]: its inertial velocity; ``speed``
      [m/s]; ``u_body``, ``v_body`` [m/s]: the velocity in body axes (x_b from the nose to the
      tail, y_b 90 deg counter-clockwise from it), so forward motion has ``u_body`` < 0;
      ``omega`` [rad/s]: yaw rate, counter-clockwise positive.
    * ``theta`` [rad]: pitch (the nose points along (-cos theta, -sin theta)); ``theta_prev``;
      ``heading`` = theta + pi wrapped to [-pi, pi) [rad]: the nose direction; ``course``
      [rad]: the direction of the velocity.
    * ``theta_te``, ``theta_te_prev`` [rad]: trailing-edge angle now and Delta_T2 earlier
      (positive turns the tail toward +y_b, which turns the vehicle clockwise).
    * ``target`` (2,) [m]: the paper's look-ahead point (forward coordinate V lookahead_s along
      the nose); ``dy`` [m]: its lateral coordinate in body axes (the paper's Delta_y).
    * ``s``, ``path_length`` [m]: arc length of the closest path point and of the path;
      ``cross_track`` [m]: signed distance from the path, positive to its left (Fossen's
      cross-track error with the opposite sign convention is ``-cross_track``);
      ``path_angle`` [rad]: the path tangent's direction at ``s``; ``curvature`` [1/m]: signed
      curvature at ``s`` (positive turning counter-clockwise); ``curvature_ahead`` [1/m]: its
      mean over the next V lookahead_s of path.
    * ``path``: the :class:`Path2D` itself (for model-based controllers).
    """
    st = sw.state
    c = sw.case.body.chord
    veh = sw.case.vehicle
    X = np.array([st.x, st.y])
    V = float(np.hypot(st.u, st.v))
    cth, sth = np.cos(st.theta), np.sin(st.theta)
    fwd = np.array([-cth, -sth])      # nose direction
    ey = np.array([-sth, cth])        # body y axis
    target = _lookahead_point(path, X, fwd, s_now, V * lookahead_s)
    e, chi_p = path.frame(X, s_now)
    s_far = min(path.length, s_now + max(V * lookahead_s, 1e-9))
    k_ahead = float(np.mean(path.signed_curvature(np.linspace(s_now, s_far, 21))))
    return {"t": float(sw.t), "dt": float(sw.dt), "sampling_s": float(sampling_s),
            "lookahead_s": float(lookahead_s), "chord": float(c),
            "max_te": float(np.radians(veh.max_te_deg)),
            "max_te_rate": float(np.radians(veh.max_te_rate_deg_s)),
            "x": X, "u": float(st.u), "v": float(st.v), "speed": V,
            "u_body": float(cth * st.u + sth * st.v), "v_body": float(-sth * st.u + cth * st.v),
            "omega": float(st.omega), "theta": float(st.theta), "theta_prev": float(theta_prev),
            "heading": float(wrap_angle(st.theta + np.pi)),
            "course": float(np.arctan2(st.v, st.u)),
            "theta_te": float(sw.theta_te()), "theta_te_prev": float(theta_te_prev),
            "target": target, "dy": float((target - X) @ ey),
            "s": float(s_now), "path_length": float(path.length), "cross_track": e,
            "path_angle": chi_p, "curvature": float(path.signed_curvature(s_now)),
            "curvature_ahead": k_ahead, "path": path}


def _lookahead_point(path: Path2D, X, fwd, s_now, dist) -> np.ndarray:
    """The path point beyond ``s_now`` whose forward coordinate (X + d fwd) is ``dist``; the
    path end if none."""
    ss = np.linspace(s_now, min(path.length, s_now + 4.0 * dist + 1e-9), 400)
    pts = path.point(ss)
    f = (pts - X) @ fwd - dist
    i = np.nonzero(f >= 0)[0]
    if len(i) == 0:
        return path.point(min(path.length, s_now + dist))
    j = int(i[0])
    if j == 0:
        return pts[0]
    a = f[j - 1] / (f[j - 1] - f[j])
    return pts[j - 1] + a * (pts[j] - pts[j - 1])
