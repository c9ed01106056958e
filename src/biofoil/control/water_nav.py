"""What a navigation controller observes (:func:`observation`, public as
``control.navigation.observation``) and navigation in a uniform current (issue [flow] part 6;
docs/navigation.md "In a current").

The flow, and so the vehicle's state, is solved in the water frame (sim.water): a position
x_w and a velocity u_w relative to the drifting water are at x = x_w + X_c(t), u = u_w + C(t)
in the inertial frame. The path, its error and everything a controller observes of the
geometry are inertial (``sim.water.inertial_state``); the water-relative velocity, which the
vehicle's hydrodynamics answer to, is observed beside it (:func:`water_keys`).

Course and crab angle (Fossen, *Handbook of Marine Craft Hydrodynamics and Motion Control*,
Wiley 2011, sec. 2.5 and 10.3: course chi = heading psi + crab angle beta; in a current the
course over the ground differs from the direction the vehicle swims through the water).
With the current C known, the crab angle follows from the velocity triangle
u = V e(chi + beta) + C, V the speed through the water, e(a) = (cos a, sin a): u is along
e(chi) when its component on the left normal n(chi) = (-sin chi, cos chi) vanishes,

    V sin(beta) + C_n = 0,   beta = -asin(C_n / V),   C_n = C . n(chi),  C_t = C . e(chi)

(:func:`crab_angle`), and the speed over the ground along chi is U_t = V cos(beta) + C_t.
A course chi can be held only where |C_n| < V and U_t > 0 (:func:`holdable`; otherwise the
current cannot be crossed or stemmed along chi). Following a path of curvature kappa at
U_t, chi turns at kappa U_t; the water course chi + beta(chi, C(t)) then turns at

    r_ff = (1 + d beta / d chi) kappa U_t + d beta / dt |_chi
         = kappa U_t^2 / (V cos beta) - (dC/dt . n) / (V cos beta)     (:func:`water_turn_rate`)

differentiating V sin beta + C . n(chi) = 0 at constant V: d beta / d chi = C_t /
(V cos beta) (dn / d chi = -e), and at a fixed chi in a current C(t), d beta / dt =
-(dC/dt . n) / (V cos beta) (the chain rule; zero for a steady current). It is the yaw
rate the water course needs (the vehicle's yaw turns its velocity through the water one to
one in a steady turn). Without a current beta = 0 and r_ff = kappa V. Where the course
cannot be held the feed-forward is dropped (r_ff = 0), and near the limit V cos beta is
held >= 0.05 V (the feed-forward limited).

What this buys a course loop (control.los_pid, ``current_ff``): a loop on the course over
the ground already holds a straight leg across a steady current without a crab-angle term or
an integral (the course is what it regulates; the heading finds the crab angle by itself).
Acting on the water course instead changes the loop gain: a yaw change d psi turns the water
course by d psi but the ground course by d chi = (V cos beta / U_t) d psi at the tangent (the
derivative of the triangle), 0.87 and 1.18 with 0.15 m/s along and against the path at
V = 1 m/s: on the water course the still-water gains keep their still-water loop gain. The
gain scaling and the turn gain k_te c / V take V through the water, and the curvature
feed-forward becomes the r_ff above, (U_t / V)^2 / cos beta times the still-water kappa V
(docs/navigation.md "In a current").

Control level: numpy only.
"""

from __future__ import annotations

import math

import numpy as np

from ..defaults import PAPER

DT2 = PAPER.dt2  # Delta_T2 of the training data [s]

def current_now(sw) -> np.ndarray:
    """C(t) [m/s] (2,) of the Swimmer ``sw`` at ``sw.t``; zeros in still water."""
    cur = getattr(sw, "current", None)
    return np.zeros(2) if cur is None else cur.velocity(sw.t)


def current_accel_now(sw) -> np.ndarray:
    """dC/dt [m/s^2] (2,) of the Swimmer ``sw`` at ``sw.t`` (sim.water.Current.acceleration);
    zeros in still water and in a steady current."""
    cur = getattr(sw, "current", None)
    return np.zeros(2) if cur is None else cur.acceleration(sw.t)


def water_keys(sw, water_state) -> dict:
    """The observation's keys of the motion through the water: ``current`` (2,) [m/s],
    ``current_accel`` (2,) [m/s^2], ``u_water``, ``v_water``, ``speed_water`` [m/s] (the
    velocity of the centre of mass relative to the water, from the water-frame
    ``water_state``)."""
    u, v = float(water_state.u), float(water_state.v)
    return {"current": current_now(sw), "current_accel": current_accel_now(sw),
            "u_water": u, "v_water": v, "speed_water": float(np.hypot(u, v))}


def crab_angle(chi: float, V: float, C) -> float:
    """The crab angle beta [rad] (module docstring): swimming through the water along
    chi + beta at speed ``V`` [m/s] in the current ``C`` (2,) [m/s] goes over the ground along
    ``chi`` [rad]. A cross current as fast as V or faster cannot be crossed: beta is clipped
    to +-pi/2."""
    c_n = -math.sin(chi) * C[0] + math.cos(chi) * C[1]
    return -math.asin(min(1.0, max(-1.0, c_n / max(V, 1e-9))))


def holdable(chi: float, V: float, C) -> bool:
    """Whether the course ``chi`` [rad] can be held swimming at ``V`` [m/s] through the
    water in the current ``C`` (2,) [m/s]: |C_n| < V and U_t = V cos beta + C_t > 0
    (module docstring)."""
    c_n = -math.sin(chi) * C[0] + math.cos(chi) * C[1]
    if not abs(c_n) < V:
        return False
    c_t = math.cos(chi) * C[0] + math.sin(chi) * C[1]
    return math.sqrt(V * V - c_n * c_n) + c_t > 0.0


def crab_rates(chi: float, V: float, C, accel=None) -> tuple[float, float, float, bool]:
    """(U_t [m/s], d(chi + beta) / d chi, d beta / dt at fixed chi [rad/s], holdable) for the
    course ``chi`` at ``V`` through the water in the current ``C`` changing at ``accel`` =
    dC/dt (2,) [m/s^2] (None: steady) (module docstring; V cos beta held >= 0.05 V)."""
    beta = crab_angle(chi, V, C)
    c_t = math.cos(chi) * C[0] + math.sin(chi) * C[1]
    vc = max(V * math.cos(beta), 0.05 * V, 1e-9)
    rate = 0.0
    if accel is not None:
        rate = -(-math.sin(chi) * accel[0] + math.cos(chi) * accel[1]) / vc
    return V * math.cos(beta) + c_t, 1.0 + c_t / vc, rate, holdable(chi, V, C)


def water_turn_rate(chi: float, kappa: float, V: float, C, accel=None) -> tuple[float, float]:
    """(r_ff [rad/s], d(chi + beta) / d chi) for following a path of curvature ``kappa``
    [1/m] whose tangent is along ``chi``, at speed ``V`` through the water in the current
    ``C`` changing at ``accel`` = dC/dt (None: steady) (module docstring): r_ff = kappa U_t^2
    / (V cos beta) - (dC/dt . n) / (V cos beta); (0, 1) where the course cannot be held
    (:func:`holdable`: the feed-forward dropped)."""
    u_t, fac, rate, ok = crab_rates(chi, V, C, accel)
    if not ok:
        return 0.0, 1.0
    return fac * kappa * u_t + rate, fac


def segment_ground_speeds(path, V: float, C) -> np.ndarray:
    """U_t = V cos beta + C_t [m/s] along each waypoint segment's direction of ``path`` at
    ``V`` through the water in the steady current ``C``; NaN where the segment's course
    cannot be held (:func:`holdable`)."""
    d = np.diff(np.asarray(path.waypoints, dtype=float), axis=0)
    out = []
    for dx, dy in d:
        u_t, _, _, ok = crab_rates(math.atan2(dy, dx), V, C)
        out.append(u_t if ok else float("nan"))
    return np.array(out)


def unholdable_segments(path, V: float, C) -> list[int]:
    """Indices of the waypoint segments whose direction cannot be held at ``V`` through the
    water in the steady current ``C`` (the cross current as fast as V, or no headway)."""
    return [int(i) for i in np.flatnonzero(np.isnan(segment_ground_speeds(path, V, C)))]


def ground_time(path, V: float, C, floor: float = 0.25) -> float:
    """The time [s] to cover ``path`` at the ground speed U_t of each waypoint segment
    (:func:`segment_ground_speeds`; steady ``C``): path length x sum(l_i / U_i) / sum(l_i),
    l_i the segments' lengths, U_i held >= ``floor`` V (also where a segment cannot be
    held). In still water it is L / V up to rounding (the callers keep L / V there)."""
    d = np.diff(np.asarray(path.waypoints, dtype=float), axis=0)
    seg = np.hypot(d[:, 0], d[:, 1])
    g = np.nan_to_num(segment_ground_speeds(path, V, C), nan=0.0)
    g = np.maximum(g, floor * V)
    return float(path.length * np.sum(seg / g) / np.sum(seg))


def water_arrays(a: dict, current) -> dict:
    """Record arrays (FreeRecord.arrays(), inertial) with ``u``, ``v`` made relative to the
    water: less C(t) at each recorded time; ``a`` itself without a current."""
    if current is None:
        return a
    c = np.array([current.velocity(t) for t in a["time"]]).reshape(-1, 2)
    return {**a, "u": a["u"] - c[:, 0], "v": a["v"] - c[:, 1]}


def observation(sw, path, s_now: float, lookahead_s: float, theta_prev: float,
                theta_te_prev: float, sampling_s: float = DT2, state=None, last=None) -> dict:
    """The observation a controller's ``act`` receives (see
    :mod:`biofoil.control.controllers` for the
    protocol), built from a :class:`~biofoil.sim.freeswim.Swimmer` at its current state and a path.

    ``s_now`` [m] is the arc length of the path point closest to the centre of mass (from
    :meth:`Path2D.project`); ``theta_prev`` and ``theta_te_prev`` [rad] are the pitch and the
    trailing-edge angle Delta_T2 = 0.25 s earlier (the current ones at the start). ``state``
    (a RigidState in the swimmer's (water) frame at ``sw.t``; default ``sw.state``) is the
    motion observed (a gait's period mean); in a [flow] current it is made inertial here
    (sim.water.inertial_state).

    Keys (SI units, radians, inertial frame: x right, y up, angles counter-clockwise from +x,
    unless said otherwise):

    * ``t``, ``dt``, ``sampling_s``, ``lookahead_s`` [s]: time, solver step, controller
      sampling interval, look-ahead time Delta_T1; ``chord`` [m]; ``max_te`` [rad],
      ``max_te_rate`` [rad/s]: the vehicle's trailing-edge limits.
    * ``x`` (2,) [m]: centre of mass; ``u``, ``v`` [m/s]: its inertial velocity (over the
      ground); ``speed`` [m/s] its magnitude; ``u_body``, ``v_body`` [m/s]: that velocity in
      body axes (x_b from the nose to the tail, y_b 90 deg counter-clockwise from it), so
      forward motion has ``u_body`` < 0; ``omega`` [rad/s]: yaw rate, counter-clockwise
      positive.
    * ``current`` (2,) [m/s]: the [flow] current C(t) (zeros in still water); ``u_water``,
      ``v_water``, ``speed_water`` [m/s]: the velocity relative to the water (= ``u``, ``v``,
      ``speed`` in still water), the speed the hydrodynamics and the look-ahead go with.
    * ``theta`` [rad]: pitch (the nose points along (-cos theta, -sin theta)); ``theta_prev``;
      ``heading`` = theta + pi wrapped to [-pi, pi) [rad]: the nose direction; ``course``
      [rad]: the direction of the (inertial) velocity, the course over the ground.
    * ``theta_te``, ``theta_te_prev`` [rad]: trailing-edge angle now and Delta_T2 earlier
      (positive turns the tail toward +y_b, which turns the vehicle clockwise).
    * ``target`` (2,) [m]: the paper's look-ahead point (forward coordinate V lookahead_s along
      the nose, V the speed through the water: the distance swum in Delta_T1, as in the
      paper's still-water training); ``dy`` [m]: its lateral coordinate in body axes (the
      paper's Delta_y).
    * ``s``, ``path_length`` [m]: arc length of the closest path point and of the path;
      ``cross_track`` [m]: signed distance from the path, positive to its left (Fossen's
      cross-track error with the opposite sign convention is ``-cross_track``);
      ``path_angle`` [rad]: the path tangent's direction at ``s``; ``curvature`` [1/m]: signed
      curvature at ``s`` (positive turning counter-clockwise); ``curvature_ahead`` [1/m]: its
      mean over the next V lookahead_s of path (V through the water).
    * ``path``: the :class:`Path2D` itself (for model-based controllers).

    With a gait (navigation under thrust) ``theta_te`` and ``theta_te_prev`` are the steering
    BIAS the tail beats about, ``max_te`` and ``max_te_rate`` what the gait leaves to it
    (:func:`biofoil.control.speed.steering_room`), and there are ``theta_te_total`` [rad] (bias
    plus beat), ``gait_frequency`` [Hz] and ``speed_target`` [m/s] (None without a speed
    loop). With [sensors], the lateral line at ``last`` (the clock's latest StepOutput):
    ``sensor_p`` [Pa], ``sensor_t``, ``sensor_x_c``, ``sensor_side``, ``sensor_q_ref``
    (:meth:`biofoil.sim.sensors.SensorReader.observation`).
    """
    from ..defaults import wrap_angle
    from ..sim.sensors import line_observation
    from ..sim.water import inertial_state
    from .navigation import bias_angle
    from .path import lookahead_point

    st_w = sw.state if state is None else state
    st = inertial_state(sw, st_w)     # st_w itself in still water
    c = sw.case.body.chord
    veh = sw.case.vehicle
    X = np.array([st.x, st.y])
    V = float(np.hypot(st.u, st.v))               # over the ground
    water = water_keys(sw, st_w)
    V_look = water["speed_water"]                 # through the water (= V in still water)
    cth, sth = np.cos(st.theta), np.sin(st.theta)
    fwd = np.array([-cth, -sth])      # nose direction
    ey = np.array([-sth, cth])        # body y axis
    target = lookahead_point(path, X, fwd, s_now, V_look * lookahead_s)
    e, chi_p = path.frame(X, s_now)
    s_far = min(path.length, s_now + max(V_look * lookahead_s, 1e-9))
    k_ahead = float(np.mean(path.signed_curvature(np.linspace(s_now, s_far, 21))))
    max_te, max_rate = np.radians(veh.max_te_deg), np.radians(veh.max_te_rate_deg_s)
    extra = {}
    if sw.gait is not None:
        from .speed import steering_room

        max_te, max_rate = steering_room(sw)
        extra = {"theta_te_total": float(sw.theta_te()), "speed_target": None,
                 "gait_frequency": float(sw.gait.osc.frequency(sw.t))}
    extra.update(line_observation(sw, last))   # {} without [sensors]
    extra.update(water)
    return {**extra, "t": float(sw.t), "dt": float(sw.dt), "sampling_s": float(sampling_s),
            "lookahead_s": float(lookahead_s), "chord": float(c),
            "max_te": float(max_te), "max_te_rate": float(max_rate),
            "x": X, "u": float(st.u), "v": float(st.v), "speed": V,
            "u_body": float(cth * st.u + sth * st.v), "v_body": float(-sth * st.u + cth * st.v),
            "omega": float(st.omega), "theta": float(st.theta), "theta_prev": float(theta_prev),
            "heading": float(wrap_angle(st.theta + np.pi)),
            "course": float(np.arctan2(st.v, st.u)),
            "theta_te": float(bias_angle(sw)), "theta_te_prev": float(theta_te_prev),
            "target": target, "dy": float((target - X) @ ey),
            "s": float(s_now), "path_length": float(path.length), "cross_track": e,
            "path_angle": chi_p, "curvature": float(path.signed_curvature(s_now)),
            "curvature_ahead": k_ahead, "path": path}


