"""Navigation in a uniform current (issue [flow] part 6; control.water_nav, sim.water
.inertial_state): the observation is the still-water observation of the inertial state, the
path error is the NetCDF track's, the speed loop holds the speed through the water, the
crab angle and the MPC's drift, the CLI, the Gym env, still water unchanged. Small cases
(20 panels, dt = 0.01 s, short paths)."""

import json
import math
import warnings

import numpy as np
import pytest

from biofoil.config import ConfigError, parse_case
from biofoil.control.los_pid import LosPid
from biofoil.control.navigation import Path2D, case_controller, navigate, observation
from biofoil.control.path import lookahead_point
from biofoil.control.water_nav import (
    crab_angle,
    crab_rates,
    holdable,
    unholdable_segments,
    water_arrays,
    water_turn_rate,
)
from biofoil.sim.freeswim import Swimmer
from biofoil.sim.water import inertial_state
from conftest import invoke

C = 0.612
CUR = [0.05, 0.15]
SMALL = {"body": {"n_panels": 20}, "solver": {"dt": 0.01}, "output": {"n_snapshots": 0},
         "initial": {"speed": 1.0}}
STRAIGHT = [[0.0, 0.0], [-4.0 * C, 0.0]]
NEW_KEYS = {"current", "u_water", "v_water", "speed_water"}


def _case(points=STRAIGHT, current=CUR, **extra):
    d = {**SMALL, "waypoints": {"points": points}, **extra}
    if current is not None:
        d["flow"] = {"current": list(current)}
    return parse_case(d)


def _fly(case, T=2.5):
    nav = case.navigation
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return navigate(case, Path2D(case.waypoints.points), case_controller(case),
                        nav.sampling_s, nav.lookahead_s, T)


def test_inertial_state_is_the_state_itself_in_still_water_and_shifted_in_a_current():
    still = Swimmer(_case(current=None))
    assert inertial_state(still) is still.state
    sw = Swimmer(_case(current=[0.0, 0.0]))            # a zero current is still a current
    assert inertial_state(sw) is not sw.state
    sw = Swimmer(_case(current=CUR))
    st, ist = sw.state, inertial_state(sw)
    t = sw.t
    assert np.allclose([ist.x - st.x, ist.y - st.y], np.array(CUR) * t, rtol=0, atol=1e-15)
    assert np.allclose([ist.u - st.u, ist.v - st.v], CUR, rtol=0, atol=1e-15)
    assert ist.theta == st.theta and ist.omega == st.omega
    # later (0.5 s: C t = 0.08 m), where a sign error in X_c would show
    from biofoil.sim.clock import Simulation

    Simulation(sw, 50).run()
    st, ist = sw.state, inertial_state(sw)
    assert sw.t == pytest.approx(0.51)
    assert np.allclose([ist.x - st.x, ist.y - st.y], np.array(CUR) * sw.t, rtol=0, atol=1e-14)
    assert np.allclose([ist.u - st.u, ist.v - st.v], CUR, rtol=0, atol=1e-15)


def test_observation_in_a_current_is_the_still_water_observation_of_the_inertial_state():
    path = Path2D([[0.0, 0.1], [-2.0 * C, 0.3], [-4.0 * C, 1.5]])
    sw = Swimmer(_case(current=CUR))
    sw.state = type(sw.state)(sw.state.x, sw.state.y, 0.2, -0.9, 0.1, 0.05)
    ist = inertial_state(sw)
    still = Swimmer(_case(current=None))
    assert still.t == sw.t
    still.state = ist
    s0 = path.project(np.array([ist.x, ist.y]))[0]
    o = observation(sw, path, s0, 1.0, 0.19, 0.01)
    Vw = math.hypot(sw.state.u, sw.state.v)
    V = math.hypot(ist.u, ist.v)
    # the still-water observation at the look-ahead that gives the same distance V_w * 1 s
    r = observation(still, path, s0, Vw / V, 0.19, 0.01)
    for k in ("x", "u", "v", "speed", "u_body", "v_body", "course", "heading", "theta",
              "omega", "cross_track", "path_angle", "curvature", "s", "target", "dy",
              "curvature_ahead", "theta_te"):
        assert np.allclose(o[k], r[k], rtol=0, atol=1e-12), k
    assert np.array_equal(o["current"], CUR)
    assert np.array_equal(o["current_accel"], [0.0, 0.0])           # steady
    ramp = Swimmer(parse_case({**SMALL, "waypoints": {"points": STRAIGHT}, "flow": {
        "current_times": [0.0, 2.0], "current_values": [[0.0, 0.0], [0.1, -0.3]]}}))
    o2 = observation(ramp, path, s0, 1.0, 0.19, 0.01)
    assert np.allclose(o2["current_accel"], [0.05, -0.15], rtol=0, atol=1e-15)
    assert np.allclose(o2["current"], np.array([0.05, -0.15]) * ramp.t, rtol=0, atol=1e-15)
    assert (o["u_water"], o["v_water"]) == (sw.state.u, sw.state.v)
    assert o["speed_water"] == pytest.approx(Vw, abs=1e-15)
    assert abs(o["speed"] - Vw) > 0.01                     # ground and water speeds differ


def test_still_water_observation_new_keys_change_nothing():
    path = Path2D([[0.0, 0.0], [-2.0 * C, 0.2], [-4.0 * C, 1.0]])
    sw = Swimmer(_case(current=None))
    sw.state = type(sw.state)(sw.state.x, sw.state.y, 0.1, -0.95, 0.12, 0.03)
    st = sw.state
    s0 = path.project(np.array([st.x, st.y]))[0]
    o = observation(sw, path, s0, 1.0, 0.1, 0.0)
    assert np.array_equal(o["current"], [0.0, 0.0])
    assert np.array_equal(o["current_accel"], [0.0, 0.0])
    assert (o["u_water"], o["v_water"], o["speed_water"]) == (o["u"], o["v"], o["speed"])
    assert np.array_equal(o["x"], [st.x, st.y]) and o["speed"] == float(np.hypot(st.u, st.v))
    fwd = np.array([-np.cos(st.theta), -np.sin(st.theta)])
    tgt = lookahead_point(path, o["x"], fwd, s0, o["speed"] * 1.0)
    assert np.array_equal(o["target"], tgt)
    assert o["course"] == float(np.arctan2(st.v, st.u))


@pytest.mark.parametrize("seed", range(3))
def test_crab_angle_closes_the_velocity_triangle(seed):
    rng = np.random.default_rng(seed)
    n = 0
    while n < 50:
        chi, V = rng.uniform(-math.pi, math.pi), rng.uniform(0.6, 2.0)
        cur = rng.uniform(-0.4, 0.4, 2)       # |C| < 0.57 < V: every course can be held
        assert holdable(chi, V, cur)
        b = crab_angle(chi, V, cur)
        g = V * np.array([math.cos(chi + b), math.sin(chi + b)]) + cur
        e = np.array([math.cos(chi), math.sin(chi)])
        assert abs(e[0] * g[1] - e[1] * g[0]) < 1e-12 and g @ e > 0   # along chi, U_t > 0
        # d(chi + beta) / d chi and r_ff = kappa U_t d(chi + beta)/d chi against differences
        h = 1e-6
        num = 1.0 + (crab_angle(chi + h, V, cur) - crab_angle(chi - h, V, cur)) / (2 * h)
        r_ff, fac = water_turn_rate(chi, 0.3, V, cur)
        assert fac == pytest.approx(num, rel=1e-6)
        assert r_ff == pytest.approx(0.3 * float(g @ e) * fac, rel=1e-12)
        n += 1


def test_uncrossable_current_clips_the_crab_angle_and_drops_the_feed_forward():
    assert crab_angle(0.0, 1.0, [0.0, 2.0]) == -math.pi / 2      # cross current > V: clipped
    assert crab_angle(0.0, 1.0, [0.0, -1.0]) == math.pi / 2
    assert not holdable(0.0, 1.0, [0.3, 1.2]) and not holdable(0.0, 1.0, [0.0, 1.0])
    assert not holdable(0.0, 1.0, [-1.2, 0.1])                  # |C_n| < V, no headway
    assert holdable(0.0, 1.0, [-0.9, 0.1]) and holdable(math.pi, 1.0, [-1.2, 0.1])
    assert water_turn_rate(0.0, 0.5, 1.0, [0.3, 1.2]) == (0.0, 1.0)   # was 0.9 rad/s
    assert water_turn_rate(0.0, 0.5, 1.0, [-1.2, 0.1]) == (0.0, 1.0)
    path = Path2D([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]])           # +x, then +y
    assert unholdable_segments(path, 1.0, [0.9, -0.5]) == [1]      # no headway on +y
    assert unholdable_segments(path, 1.0, [0.0, -1.1]) == [0, 1]
    assert unholdable_segments(path, 1.0, [0.0, 0.9]) == []
    with pytest.warns(UserWarning, match=r"path segments \[0\] cannot be held"):
        navigate(_case(current=[0.0, 1.2]), Path2D(STRAIGHT), case_controller(
            _case(current=[0.0, 1.2])), 0.25, 1.0, 0.05)


def _point_swimmer(current, R, V, T=6.0, dt=2e-3, accel=True, turn=water_turn_rate):
    """A point swimming at V through the water along its water course psi (2-D kinematics:
    dx/dt = V e(psi) + C(t), the velocity triangle), psi turned at the feed-forward of the
    tangent chi of the circle of radius R about the origin (counter-clockwise) at its
    position, started on the circle at the crab angle; RK4. The largest |r - R| [m]."""
    def f(t, y):
        x, yy, psi = y
        C = current.velocity(t)
        chi = math.atan2(yy, x) + math.pi / 2
        a = current.acceleration(t) if accel else None
        r = turn(chi, 1.0 / R, V, C, a)[0]
        return np.array([V * math.cos(psi) + C[0], V * math.sin(psi) + C[1], r])

    y = np.array([R, 0.0, math.pi / 2 + crab_angle(math.pi / 2, V, current.velocity(0.0))])
    worst, t = 0.0, 0.0
    for _ in range(int(round(T / dt))):
        k1 = f(t, y)
        k2 = f(t + dt / 2, y + dt / 2 * k1)
        k3 = f(t + dt / 2, y + dt / 2 * k2)
        k4 = f(t + dt, y + dt * k3)
        y, t = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4), t + dt
        worst = max(worst, abs(math.hypot(y[0], y[1]) - R))
    return worst


def test_water_turn_rate_keeps_a_point_swimmer_on_a_circle():
    """An independent kinematic check of r_ff (control.water_nav): the point's water course
    turned at r_ff of its tangent keeps it on the circle in steady currents and in a linearly
    accelerating one (with the d beta / dt term); the steady formula in the ramp, or
    kappa U_t without d beta / d chi in a steady current, drifts."""
    from biofoil.sim.water import Current

    R, V = 3.0 * C, 1.0
    for cur in ([0.15, 0.0], [0.0, -0.25], [-0.2, 0.1]):
        assert _point_swimmer(Current.steady_at(*cur), R, V) < 1e-6 * C
    ramp = Current([0.0, 6.0], [[0.1, 0.0], [0.1, 0.3]])           # dC/dt = (0, 0.05) m/s^2
    assert _point_swimmer(ramp, R, V) < 1e-6 * C
    assert _point_swimmer(ramp, R, V, accel=False) > 0.1 * C       # r_ff alone drifts
    crude = lambda chi, k, V, Cc, a: (k * crab_rates(chi, V, Cc)[0], 1.0)  # noqa: E731
    assert _point_swimmer(Current.steady_at(0.15, 0.0), R, V, turn=crude) > 0.1 * C


def _los_obs(chi_w, V, cur, kappa=0.0, chi_p=math.pi):
    g = V * np.array([math.cos(chi_w), math.sin(chi_w)]) + np.asarray(cur, float)
    return {"chord": C, "speed": float(np.hypot(*g)), "cross_track": 0.0,
            "path_angle": chi_p, "course": float(math.atan2(g[1], g[0])), "omega": 0.0,
            "s": 1.0, "t": 0.0, "sampling_s": 0.25, "curvature": kappa,
            "current": np.asarray(cur, float), "speed_water": V,
            "u_water": V * math.cos(chi_w), "v_water": V * math.sin(chi_w)}


def test_los_pid_crab_feed_forward_and_water_speed_turn_gain():
    V, cur = 1.0, [0.0, 0.15]
    beta = math.asin(0.15 / V)             # toward -x in a +y current: the nose turns to -y
    assert crab_angle(math.pi, V, cur) == pytest.approx(beta, abs=1e-15)
    lp = LosPid(kp=1.0, ki=0.5, kd=0.0, k_te=0.72)
    assert lp.act(_los_obs(math.pi + beta, V, cur)) == pytest.approx(0.0, abs=1e-12)
    # one degree less crab: the same counter-clockwise turn (theta_TE < 0) as a still-water
    # course one degree clockwise of the path, and the same command (the same water speed)
    u = LosPid(kp=1.0, ki=0.5, kd=0.0, k_te=0.72).act(
        _los_obs(math.pi + beta - math.radians(1), V, cur))
    ref = LosPid(kp=1.0, ki=0.5, kd=0.0, k_te=0.72).act(
        _los_obs(math.pi - math.radians(1), V, [0.0, 0.0]))
    assert ref < 0 and u == pytest.approx(ref, rel=1e-9)
    # a turn with the current along the path (U_t = V + C): the feed-forward of the water
    # course, on the water speed: theta = -k_te c kappa (V + C)^2 / V / V
    lp, kappa = LosPid(kp=1.0, ki=0.0, kd=0.0, k_te=0.72, preview_c=0.0), 0.2
    o = _los_obs(math.pi / 2, V, cur, kappa, math.pi / 2)
    assert lp.act(o) == pytest.approx(-0.72 * C * kappa * (V + 0.15) ** 2 / V / V, rel=1e-12)
    # without the compensation: the still-water law on the ground speed
    lp0 = LosPid(kp=1.0, ki=0.0, kd=0.0, k_te=0.72, preview_c=0.0, current_ff=0.0)
    assert lp0.act(o) == pytest.approx(-0.72 * C * kappa, rel=1e-12)


def test_mpc_prediction_in_a_current_is_the_water_prediction_plus_the_drift():
    from biofoil.control.mpc import Mpc
    from biofoil.control.protocol import ControllerContext

    mpc = Mpc.from_context(ControllerContext(chord=C, lookahead_s=1.0, sampling_s=0.25,
                                             max_te=math.radians(30), max_te_rate=4.0))
    path = Path2D(STRAIGHT)
    th, uw, vw, cur = 0.05, -0.98, 0.08, np.array([0.1, -0.2])
    base = {"chord": C, "theta": th, "omega": 0.1, "theta_te": 0.02, "theta_te_prev": 0.0,
            "x": np.array([0.1, 0.05]), "path": path, "s": 0.1, "sampling_s": 0.25}
    still = {**base, "speed": math.hypot(uw, vw), "v_body": -math.sin(th) * uw
             + math.cos(th) * vw, "current": np.zeros(2)}
    moving = {**base, "speed": math.hypot(uw + cur[0], vw + cur[1]), "v_body": 9.9,
              "current": cur, "u_water": uw, "v_water": vw, "speed_water": math.hypot(uw, vw)}
    cmds = np.radians([[0.0] * 4, [5.0] * 4, [-10.0, -10.0, 3.0, 3.0]])
    p0, p1 = mpc.predict(still, cmds), mpc.predict(moving, cmds)
    drift = 0.25 * np.arange(1, 5)[:, None] * cur
    assert np.allclose(p1 - p0, drift[None], rtol=0, atol=1e-13)


def test_mpc_disturbance_estimate_is_the_same_for_the_same_water_motion():
    """The same water-frame motion over one interval seen in still water, a steady current
    and a linearly changing one (x = x_w + X_c(t), sim.water) gives the same disturbance
    estimate: the drift (C_0 + C_1) / 2 (t_1 - t_0) taken out is exact for C linear in t."""
    from biofoil.control.mpc import Mpc
    from biofoil.control.protocol import ControllerContext
    from biofoil.sim.water import Current

    ctx = ControllerContext(chord=C, lookahead_s=1.0, sampling_s=0.25,
                            max_te=math.radians(30), max_te_rate=4.0)
    path = Path2D(STRAIGHT)
    uw, vw = -0.98, 0.08
    w0, w1 = np.array([0.1, 0.05]), np.array([0.1 - 0.25 * 0.97, 0.05 + 0.25 * 0.11])
    currents = {"still": None, "steady": Current.steady_at(0.1, -0.2),
                "ramp": Current([0.0, 1.0], [[0.1, -0.2], [-0.3, 0.2]])}
    got = {}
    for name, cur in currents.items():
        mpc = Mpc.from_context(ctx, disturbance_gain=0.5)
        for t, xw, th in ((1.0, w0, 0.05), (1.25, w1, 0.08)):
            Xc, Cc = ((np.zeros(2), np.zeros(2)) if cur is None
                      else (cur.displacement(t), cur.velocity(t)))
            vb = -math.sin(th) * uw + math.cos(th) * vw
            obs = {"chord": C, "theta": th, "omega": 0.1, "theta_te": 0.02,
                   "theta_te_prev": 0.0, "x": xw + Xc, "path": path, "s": 0.1,
                   "sampling_s": 0.25, "t": t, "current": Cc, "u_water": uw, "v_water": vw,
                   "speed_water": math.hypot(uw, vw),
                   "speed": math.hypot(uw + Cc[0], vw + Cc[1]),
                   "v_body": vb if cur is None else 9.9}
            mpc.act(obs)
            if t == 1.0:     # the same first command in all three (the search's may differ)
                last = list(mpc._last)
                last[3] = last[3].copy()
                last[3][5] = 0.05
                mpc._last = tuple(last)
        got[name] = mpc.bias[1:3].copy()
    assert np.abs(got["still"]).min() > 1e-3                       # a non-trivial estimate
    assert np.allclose(got["steady"], got["still"], rtol=0, atol=1e-12)
    assert np.allclose(got["ramp"], got["still"], rtol=0, atol=1e-12)


def test_path_error_is_the_recorded_inertial_track_and_summary_water_speed():
    from biofoil.io import record_dataset

    case = _case(navigation={"controller": "los-pid"})
    res = _fly(case, 3.0)
    ds = record_dataset(res.record, case.model_dump(mode="json"))
    assert ds.attrs["current_u"] == CUR[0] and ds.attrs["current_v"] == CUR[1]
    path = Path2D(STRAIGHT)
    x, y, t = ds["x"].values, ds["y"].values, ds["time"].values
    e = np.array([path.project(np.array(p))[1] for p in zip(x, y, strict=True)]) / C
    # error_c[i] is the state after step i, the recorded row i + 1 (the last is not recorded)
    assert len(e) == len(res.error_c)
    assert np.allclose(e[1:], res.error_c[:-1], rtol=0, atol=1e-12)
    # the track is inertial: the water-frame positions drift by C t from still water's
    still = _fly(_case(current=None, navigation={"controller": "los-pid"}), 0.05)
    assert still.record.arrays()["x"][0] == pytest.approx(x[0] - CUR[0] * t[0], abs=1e-15)
    s = res.summary(C)
    aw = water_arrays(res.record.arrays(), res.current)
    assert s["mean_speed_water"] == pytest.approx(float(np.mean(np.hypot(aw["u"], aw["v"]))))
    assert abs(s["mean_speed_water"] - s["mean_speed"]) > 0.02
    assert res.completed and s["max_error_c"] < 0.2
    # the final snapshot (outline, wake) is inertial too: its trailing-edge node one step
    # from the last recorded one (the water frame's would be |C| t = 0.5 c away)
    te = res.record.snapshots[-1][1][0]
    assert np.hypot(te[0] - ds["te_x"].values[-1], te[1] - ds["te_y"].values[-1]) < 0.05 * C


def test_speed_loop_holds_the_speed_through_the_water():
    gait = {"kind": "tail-beat", "frequency_hz": 2.0, "amplitude_deg": 10.0}
    case = _case([[0.0, 0.0], [-6.0 * C, 0.0]], [-0.2, 0.0], gait=gait,
                 drag={"model": "ittc57"},
                 navigation={"controller": "los-pid", "speed": 1.0,
                             "speed_options": {"transient_s": 0.5}})
    res = _fly(case, 2.0)
    a = res.record.arrays()
    aw = water_arrays(a, res.current)
    assert np.allclose(aw["u"], a["u"] + 0.2) and np.array_equal(aw["v"], a["v"])
    # the loop's last speed is the last gait period's mean speed through the water
    log, dt = res.speed_log, case.solver.dt
    t_last, u_last = log["t"][-1], log["speed"][-1]
    n = int(round(1.0 / (res.record.arrays()["gait_frequency"][-1] * dt)))
    k = int(np.searchsorted(a["time"], t_last - 0.5 * dt))   # rows before t_last
    w = np.hypot(aw["u"], aw["v"])[:k]
    g = np.hypot(a["u"], a["v"])[:k]
    n = min(n, k)
    assert abs(u_last - w[-n:].mean()) < 0.02 * u_last < abs(u_last - g[-n:].mean())
    from biofoil.control.speed import speed_figures

    s = res.summary(C)
    fig = speed_figures(aw, 1.0, 0.5)
    assert s["speed_error_mean_pct"] == fig["speed_error_mean_pct"]
    assert s["speed_error_mean_pct"] != speed_figures(a, 1.0, 0.5)["speed_error_mean_pct"]


def test_navigation_case_takes_a_current_and_checks_it(tmp_path):
    case = _case()
    assert case.flow.current == CUR
    assert _case(navigation={"controller": "naive"}).navigation.controller == "naive"
    f = tmp_path / "nav.toml"
    f.write_text("[initial]\nspeed = 1.0\n[waypoints]\npoints = [[0.0, 0.0], [-2.0, 0.0]]\n"
                 "[flow]\ncurrent = [0.0, 0.15, 1.0]\n")
    code, _, err = invoke("navigate", f, "-o", tmp_path / "out")
    assert code == 2 and "flow.current" in err and len(err.strip().splitlines()) == 1, err
    with pytest.raises(ConfigError, match="current_ff"):
        case_controller(_case(navigation={"controller": "los-pid",
                                          "controller_options": {"current_ff": 0.5}}))


def test_cli_navigates_in_a_current(tmp_path):
    import xarray as xr

    f = tmp_path / "nav.toml"
    f.write_text("[body]\nn_panels = 20\n[solver]\ndt = 0.01\n[initial]\nspeed = 1.0\n"
                 "[waypoints]\npoints = [[0.0, 0.0], [-1.5, 0.0]]\n"
                 "[navigation]\ncontroller = \"mpc\"\nmax_time_s = 3.0\n"
                 "[flow]\ncurrent = [0.0, -0.1]\n")
    code, out, err = invoke("navigate", f, "-o", tmp_path / "out", "--json")
    assert code == 0, err
    summ = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summ["completed"] and "mean_speed_water" in summ
    with xr.open_dataset(tmp_path / "out" / "trajectory.nc") as ds:
        assert ds.attrs["current_v"] == -0.1 and ds.sizes["time"] > 100


def test_gym_env_in_a_current_observes_the_inertial_state():
    pytest.importorskip("gymnasium")
    from biofoil.envs import WaypointEnv
    from biofoil.sim.water import inertial_outline_wake

    d = {"body": {"n_panels": 20}, "solver": {"dt": 0.01}, "flow": {"current": [0.0, 0.2]},
         "vehicle": {}}
    env = WaypointEnv(d, path=STRAIGHT, control_interval_s=0.05, speed_c=1.0 / C)
    env.reset(seed=0)
    for _ in range(10):                                   # 0.5 s: C t = 0.1 m = 0.16 c
        obs, r, *_ , info = env.step(np.zeros(1, np.float32))
    sw = env.swimmer
    ist = inertial_state(sw)
    assert sw.t == pytest.approx(0.51)
    assert ist.y - sw.state.y == pytest.approx(0.2 * sw.t, abs=1e-12)
    assert ist.x - sw.state.x == pytest.approx(0.0, abs=1e-15)
    e = -Path2D(STRAIGHT).project(np.array([ist.x, ist.y]))[1]     # right of the path
    assert env.cross_track() == pytest.approx(e, abs=1e-12) and e < -0.1
    assert obs[0] == pytest.approx(e / C, abs=1e-6)
    assert r == pytest.approx(-abs(e) / C, abs=1e-6)            # no rate: the error alone
    assert info["error_c"] == pytest.approx(abs(e) / C, abs=1e-12)
    assert obs[3] == pytest.approx(math.hypot(ist.u, ist.v) / C, rel=1e-6)
    # components 1-2: the look-ahead point V_w lookahead_s along the path, V_w through the water
    p, X = env.path, np.array([ist.x, ist.y])
    Vw, Vg = math.hypot(sw.state.u, sw.state.v), math.hypot(ist.u, ist.v)
    fwd = np.array([-math.cos(ist.theta), -math.sin(ist.theta)])
    ey = np.array([-math.sin(ist.theta), math.cos(ist.theta)])
    for V, same in ((Vw, True), (Vg, False)):
        tgt = p.point(min(p.length, env._s_hint + V * env.lookahead_s))
        ok = np.allclose(obs[1:3], [(tgt - X) @ fwd / C, (tgt - X) @ ey / C], atol=1e-5)
        assert ok == same
    # the rendered outline and wake are inertial (render's helper): the water frame's shifted
    # by X_c(t), the outline round the inertial centre of mass
    out, wp = inertial_outline_wake(sw)
    assert np.allclose(out - sw.outline(), [0.0, 0.2 * sw.t], rtol=0, atol=1e-14)
    assert np.allclose(wp - sw.flow.wake.pos, [0.0, 0.2 * sw.t], rtol=0, atol=1e-14)
    def inside(pts):      # the centre of mass within the outline's bounding box
        return bool(np.all(pts.min(axis=0) <= X) and np.all(X <= pts.max(axis=0)))

    assert inside(out) and not inside(sw.outline())     # the water frame's is 0.16 c off
    # the default time limit at the ground speed along the path (a steady current): the
    # current is across the leg here, U_t = V cos beta
    beta = math.asin(0.2 / 1.0)
    assert env._t_max == pytest.approx(1.5 * env.path.length / math.cos(beta), rel=1e-12)
    head = WaypointEnv({**d, "flow": {"current": [0.5, 0.0]}}, path=STRAIGHT, speed_c=1.0 / C)
    head.reset(seed=0)
    assert head._t_max == pytest.approx(1.5 * head.path.length / 0.5, rel=1e-12)
    still = WaypointEnv({k: v for k, v in d.items() if k != "flow"}, path=STRAIGHT,
                        speed_c=1.0 / C)
    still.reset(seed=0)
    assert still._t_max == 1.5 * still.path.length / 1.0


def test_los_pid_settles_on_a_straight_path_at_the_crab_angle():
    """A regression check of the crab geometry in closed loop (the paper's panels and dt: the
    20-panel, 0.01 s vehicle limit-cycles on long paths, in still water too): across a
    steady 0.15 m/s current the vehicle comes onto the path and swims through the water at
    the crab angle asin(C_perp / V) off it. It does not test the compensation: the
    still-water law on the ground course (current_ff = 0) settles the same way on a straight
    leg (the reviewer measured the same 7.74 deg and 0.88 % c rms)."""
    case = parse_case({"waypoints": {"points": [[0.0, 0.0], [-10.0 * C, 0.0]]},
                       "initial": {"speed": 1.0}, "output": {"n_snapshots": 0},
                       "navigation": {"controller": "los-pid"},
                       "flow": {"current": [0.0, 0.15]}})
    res = _fly(case, 6.0)
    a = res.record.arrays()
    t, uw, vw = a["time"], a["u"], a["v"] - 0.15
    m = (t > 4.0) & (t < 5.0)
    off = np.angle(np.exp(1j * (np.arctan2(vw, uw) - math.pi)))     # water course - path
    crab = np.arcsin(0.15 / np.hypot(uw, vw))
    assert res.completed
    assert abs(np.degrees(np.mean(off[m] - crab[m]))) < 0.1
    assert np.degrees(np.mean(crab[m])) > 7.0                        # not a trivial angle
    assert abs(np.mean(a["y"][m])) < 0.002 * C


@pytest.mark.parametrize("along", [-0.15, 0.15])
def test_los_pid_compensation_beats_the_still_water_law_on_an_arc(along):
    """Closed loop, the compensation's own effect: a 4 c arc (86 deg) flown under thrust
    (10 deg, 2.5 Hz beat, 1 m/s through the water) with 0.15 m/s along the first tangent,
    behind the vehicle (-x) or against it (+x), no crab needed at the start. Measured first:
    rms 0.86 against 3.44 % c (behind), 0.60 against 2.99 % c (against) for current_ff = 1
    and 0; the test asks only for half."""
    from biofoil.control.navigation import arc_points

    pts = arc_points(4.0 * C, 6.0 * C, 0.5 * C).tolist()
    rms = {}
    for ff in (1.0, 0.0):
        case = parse_case({"waypoints": {"points": pts}, "initial": {"speed": 1.0},
                           "output": {"n_snapshots": 0}, "flow": {"current": [along, 0.0]},
                           "gait": {"kind": "tail-beat", "frequency_hz": 2.5,
                                    "amplitude_deg": 10.0}, "drag": {"model": "ittc57"},
                           "navigation": {"controller": "los-pid", "speed": 1.0,
                                          "controller_options": {"current_ff": ff}}})
        res = _fly(case, 8.0)
        assert res.completed
        rms[ff] = res.summary(C)["rms_error_c"]
    assert rms[1.0] < 0.5 * rms[0.0]
