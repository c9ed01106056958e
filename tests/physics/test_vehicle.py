"""The free-swimming vehicle (issue [vehicle]): symmetry, invariants, Kirchhoff, convergence,
the paper's Fig. 8 transient and low-mass stability."""

import numpy as np
import pytest

from biofoil.body.geometry import ellipse
from biofoil.body.kinematics import Pose
from biofoil.body.vehicle import Schedule, VertebraBody, paper_schedule
from biofoil.config import parse_case
from biofoil.sim.dynamics import (
    COUPLINGS,
    RigidBody,
    RigidState,
    added_mass,
    backward_difference,
    kinetic_energy,
)
from biofoil.sim.freeswim import run_free
from biofoil.sim.model import UnsteadyFlow
from biofoil.sim.simulation import SimulationDiverged

C = 0.612
EXAMPLE = {"times": [0.25, 0.5, 0.75, 1.0], "theta_te_deg": [0.0, 10.0, 20.0, -10.0]}


def _free(schedule=None, t_end=0.5, backend=None, **sections):
    d = {"schedule": schedule or {"times": [0.1, 0.3], "theta_te_deg": [0.0, 15.0]},
         "solver": {"t_end": t_end, **sections.pop("solver", {})},
         "output": {"n_snapshots": 0}}
    d.update(sections)
    return run_free(parse_case(d), backend=backend)


# --- geometry -------------------------------------------------------------------------------
def test_vertebra_body_undeformed_is_naca_and_length_preserved():
    from biofoil.body.geometry import naca4

    vb = VertebraBody()
    np.testing.assert_allclose(vb.contour(0.0), naca4("0012", 40, C), atol=1e-14)
    for deg in (-30, 10, 30):
        sk = vb.skeleton(np.radians(deg))
        assert np.hypot(*np.diff(sk, axis=0).T).sum() == pytest.approx(C, rel=1e-12)
        # slope 0 up to x1, tan(theta_TE) beyond x2
        assert vb.slope(np.array([0.1, 0.39]), np.radians(deg)) == pytest.approx([0, 0])
        assert vb.slope(np.array([0.85]), np.radians(deg))[0] == pytest.approx(
            np.tan(np.radians(deg)))
    tail = vb.contour(np.radians(20))[0]
    assert tail[1] > 0  # positive deflection turns the tail toward +y_body


def test_shape_rate_matches_second_order_difference_of_panel_centres():
    """The paper differences the panel centres of the last three shapes (second order); the
    analytic rate must agree with it to O(dt^2)."""
    vb = VertebraBody()
    sched = Schedule((0.0, 0.25), (0.0, np.radians(20.0)))
    t, dt = 0.2, 1e-4
    shapes = [vb.contour(sched.angle(t - k * dt)) for k in (0, 1, 2)]
    mids = [0.5 * (p[1:] + p[:-1]) for p in shapes]
    diff = (3 * mids[0] - 4 * mids[1] + mids[2]) / (2 * dt)
    r = vb.contour_rate(sched.angle(t), sched.rate(t))
    analytic = 0.5 * (r[1:] + r[:-1])
    np.testing.assert_allclose(analytic, diff, atol=1e-6 * np.abs(analytic).max())


def test_paper_schedule_respects_limits_and_bad_schedules_rejected():
    s = paper_schedule(-30, 30, -30)
    assert s.check_limits(np.radians(30), np.radians(240)) == ""
    from biofoil.config import ConfigError

    with pytest.raises(ConfigError, match="max_te_rate_deg_s"):
        parse_case({"schedule": {"times": [0.0, 0.1], "theta_te_deg": [0.0, 30.0]}})
    with pytest.raises(ConfigError, match="max_te_deg"):
        parse_case({"schedule": {"times": [0.0, 1.0], "theta_te_deg": [0.0, 31.0]}})


# --- invariants -----------------------------------------------------------------------------
@pytest.mark.parametrize("loads", ["pressure", "impulse"])
def test_straight_glide_stays_straight_and_drag_shrinks_with_panels(loads):
    """Integrated Eq. 5 pressures leave a residual (numerical) d'Alembert drag that shrinks
    with the panels; the impulse's rate of change has none (the impulse of a steady glide is
    constant: d'Alembert's theorem)."""
    drag = {}
    for n in (40, 80):
        rec = _free({"times": [0.0], "theta_te_deg": [0.0]}, t_end=0.25,
                    body={"n_panels": n}, solver={"loads": loads})
        a = rec.arrays()
        assert np.abs(a["y"]).max() < 1e-9 * C
        assert np.abs(a["theta"]).max() < 1e-12
        assert np.abs(a["gamma_bound"]).max() < 1e-13
        assert np.abs(a["gamma_wake"]).max() < 1e-13
        speed = np.hypot(a["u"], a["v"])
        assert abs(speed[-1] / speed[0] - 1) < 5e-3  # residual d'Alembert drag only
        drag[n] = float(np.median(a["fx"]))  # residual d'Alembert drag [N], toward +x
    if loads == "pressure":
        assert 0 < drag[80] < drag[40]
    else:
        assert abs(drag[40]) < 1e-9 and abs(drag[80]) < 1e-9


def test_mirror_symmetry():
    a = _free({"times": [0.1, 0.3], "theta_te_deg": [0.0, 15.0]}).arrays()
    b = _free({"times": [0.1, 0.3], "theta_te_deg": [0.0, -15.0]}).arrays()
    scale = np.abs(a["y"]).max()
    np.testing.assert_allclose(b["y"], -a["y"], atol=1e-9 * scale)
    np.testing.assert_allclose(b["theta"], -a["theta"], atol=1e-9 * np.abs(a["theta"]).max())
    np.testing.assert_allclose(b["x"], a["x"], rtol=1e-12)


def test_rotated_start_rotates_trajectory():
    a = _free().arrays()
    b = _free(initial={"heading_deg": 270.0}).arrays()  # rotated by +90 deg
    # (x, y) -> (-y, x)
    scale = np.abs(a["x"]).max()
    np.testing.assert_allclose(b["x"], -a["y"], atol=1e-9 * scale)
    np.testing.assert_allclose(b["y"], a["x"], atol=1e-9 * scale)
    np.testing.assert_allclose(b["theta"] - np.pi / 2, a["theta"], atol=1e-9)


def test_kelvin_every_step_free_swimming():
    a = _free().arrays()
    assert np.abs(a["gamma_bound"] + a["gamma_wake"]).max() <= 1e-12 * np.abs(
        a["gamma_bound"]).max()


# --- Kirchhoff (non-lifting) ----------------------------------------------------------------
def test_ellipse_added_mass_matrix():
    a, b, rho = 1.0, 0.3, 1000.0
    flow = UnsteadyFlow(ellipse(200, a, b), np.array([a, 0.0]), 0.01, 0.01, lifting=False)
    M = added_mass(flow.body_panels, flow.mats, np.array([a, 0.0]), rho)
    ref = rho * np.pi * np.array([b * b, a * a, (a * a - b * b) ** 2 / 8])
    np.testing.assert_allclose(np.diag(M), ref, rtol=0.01)
    assert np.abs(M - np.diag(np.diag(M))).max() < 1e-6 * ref.max()


def _kirchhoff_energy_drift(dt, t_end=1.0):
    a, b, rho = 0.5, 0.15, 1000.0
    ref = np.array([a, 0.0])
    flow = UnsteadyFlow(ellipse(80, a, b), ref, dt, 0.01, lifting=False, rho=rho)
    Ma = added_mass(flow.body_panels, flow.mats, ref, rho)
    m = 0.5 * rho * np.pi * a * b  # half the displaced mass: m / m22 = 0.15
    body = RigidBody(m, m * (a * a + b * b) / 8)
    st = RigidState(0.0, 0.0, 0.0, -np.cos(0.3), 0.3, 0.0)
    e0 = kinetic_energy(st, body, Ma)
    p0 = np.array([[np.cos(st.theta), -np.sin(st.theta)], [np.sin(st.theta), np.cos(st.theta)]]) @ (
        (np.diag([m, m, body.inertia]) + Ma) @ st.body_velocity())[:2]
    hist, drift, pdrift = [], 0.0, 0.0
    for k in range(1, int(round(t_end / dt)) + 1):
        r = flow.solve(k * dt, Pose(st.x, st.y, st.theta, st.u, st.v, st.omega))
        hist = (hist + [st.body_velocity()])[-3:]
        st = COUPLINGS["added-mass"](st, body, np.array([r.fx, r.fy]), r.moment, dt,
                                     ma_body=Ma, dU=backward_difference(hist, dt))
        flow.advance(r)
        R = np.array([[np.cos(st.theta), -np.sin(st.theta)],
                      [np.sin(st.theta), np.cos(st.theta)]])
        p = R @ ((np.diag([m, m, body.inertia]) + Ma) @ st.body_velocity())[:2]
        drift = max(drift, abs(kinetic_energy(st, body, Ma) / e0 - 1))
        pdrift = max(pdrift, float(np.hypot(*(p - p0)) / np.hypot(*p0)))
    return drift, pdrift, st


def test_kirchhoff_free_ellipse_conserves_energy_and_impulse_converging_in_dt():
    e1, p1, s1 = _kirchhoff_energy_drift(0.005)
    e2, p2, s2 = _kirchhoff_energy_drift(0.0025)
    assert abs(s1.theta) > np.radians(5)  # the Munk moment turns it: a real test
    assert e2 < 0.06 and p2 < 0.03
    # first-order scheme: the energy error nearly halves with dt; the impulse error falls to
    # the 80-panel discretisation floor (~0.01)
    assert e2 < 0.7 * e1 and p2 < 0.9 * p1


# --- convergence, Fig. 8, low mass ----------------------------------------------------------
def _end(dt, n):
    a = _free(EXAMPLE, t_end=1.75, solver={"dt": dt}, body={"n_panels": n}).arrays()
    imp = np.column_stack([a["impulse_x"], a["impulse_y"]])
    drift = float(np.hypot(*(imp[-1] - imp[0])) / np.hypot(*imp[0]))
    return np.array([a["x"][-1], a["y"][-1]]), a["theta"][-1], drift, int(a["wake_fallback"].sum())


def test_convergence_of_the_example_schedule():
    """Position and heading converge in dt and in panels; the total impulse of body plus fluid
    (wake included), which a free body conserves, drifts less as both are refined. At 80
    panels the -120 deg/s tail reversal has no consistent Basu-Hancock wake panel for a step
    or two; the kinematic fallback is used there (counted)."""
    p0, t0, d0, f0 = _end(0.0025, 40)
    p1, t1, _, _ = _end(0.00125, 40)
    p2, t2, _, f2 = _end(0.0025, 80)
    _, _, d3, _ = _end(0.00125, 80)
    disp = np.hypot(*p0)
    assert np.hypot(*(p1 - p0)) / disp < 0.01                # dt 0.0025 -> 0.00125
    assert np.hypot(*(p2 - p0)) / disp < 0.01                # 40 -> 80 panels
    assert abs(t1 - t0) < np.radians(0.5) and abs(t2 - t0) < np.radians(0.5)
    assert d3 < 0.7 * d0 and d0 < 0.1
    assert f0 == 0 and f2 <= 3


def test_fig8_transient_moves_opposite_then_turns():
    """After a +y_body tail deflection the body's mid-chord first moves toward -y (opposite
    to the deflection), then the vehicle turns toward +y (paper Fig. 8)."""
    rec = _free({"times": [0.25, 0.5], "theta_te_deg": [0.0, 20.0]}, t_end=1.5)
    a = rec.arrays()
    lever = (0.5 - 0.12) * C
    y_mid = a["y"] + np.sin(a["theta"]) * lever
    early = (a["time"] > 0.25) & (a["time"] < 0.6)
    assert y_mid[early].min() < -0.01 * C
    assert y_mid[-1] > 0.1 * C and a["y"][-1] > 0.1 * C


def test_low_mass_stable_coupling_converges_explicit_diverges():
    low = {"mass": 0.05 * 97.695, "inertia": 0.05 * 6.42, "span": 0.32811808177579216}
    ends = []
    for dt in (0.0025, 0.00125):
        a = _free(EXAMPLE, t_end=1.75, solver={"dt": dt}, vehicle=low).arrays()
        ends.append(np.array([a["x"][-1], a["y"][-1]]))
    assert np.hypot(*(ends[1] - ends[0])) / np.hypot(*ends[0]) < 0.01
    with pytest.raises(SimulationDiverged):
        _free(EXAMPLE, t_end=1.75, vehicle={**low, "coupling": "explicit"})


def test_compiled_step_matches_numpy_reference():
    """The compiled instant (wake-panel iteration, body matrices, body multipole on the wake)
    against the NumPy reference path on a deforming free-swimming run: same trajectory to the
    iteration tolerance."""
    sched = {"times": [0.02, 0.1], "theta_te_deg": [0.0, 15.0]}
    ra, rb = _free(sched, t_end=0.15, backend="numba"), _free(sched, t_end=0.15, backend="numpy")
    assert (ra.backend, rb.backend) == ("numba", "numpy")
    a, b = ra.arrays(), rb.arrays()
    for k in ("x", "y", "theta"):
        assert np.abs(a[k] - b[k]).max() < 1e-9 * C
    for k in ("fx", "fy", "moment", "impulse_x", "impulse_y"):
        assert np.abs(a[k] - b[k]).max() <= 1e-6 * np.abs(b[k]).max(), k


@pytest.mark.parametrize("deg", [0.0, 7.5, -30.0])
def test_compiled_skin_matches_numpy_reference(deg):
    vb = VertebraBody(n_panels=40)
    th = np.radians(deg)
    np.testing.assert_allclose(vb._contour(th), vb._contour_np(th), rtol=0, atol=1e-15)


def test_compiled_added_mass_step_matches_numpy_reference():
    from biofoil.sim.dynamics import step_added_mass, step_added_mass_np

    rng = np.random.default_rng(5)
    body = RigidBody(10.0, 0.5)
    for _ in range(20):
        st = RigidState(*rng.normal(size=6))
        q = rng.normal(size=(3, 3))
        ma = 50.0 * (q @ q.T + np.eye(3))          # symmetric positive definite
        args = (st, body, rng.normal(size=2) * 20, float(rng.normal()), 0.0025)
        kw = {"ma_body": ma, "dU": rng.normal(size=3)}
        a, b = step_added_mass(*args, **kw), step_added_mass_np(*args, **kw)
        np.testing.assert_allclose([a.x, a.y, a.theta, a.u, a.v, a.omega],
                                   [b.x, b.y, b.theta, b.u, b.v, b.omega], rtol=1e-12,
                                   atol=1e-13)
