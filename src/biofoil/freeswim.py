"""The clock for the free-swimming vehicle: deform the body by the TE schedule, solve the flow,
integrate the rigid-body dynamics with the chosen coupling, record, stop on divergence.

Step k (t_k = k dt), after the paper's procedure:
1. body shape at theta_TE(t_k) (matrices rebuilt only when it changes) and its deformation
   velocity (analytic d shape / d theta_TE times the schedule's rate);
2. the flow at the current pose (model.UnsteadyFlow.solve): Eq. 5 pressures and loads;
3. loads times the span drive the body (dynamics.COUPLINGS), giving the state at t_{k+1};
4. the wake is convected and the new vortex shed (UnsteadyFlow.advance).
At t = 0 the undeformed (or initially deformed) body starts impulsively at the initial
velocity in fluid at rest; it flies freely for the first dt.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .config import FreeCase
from .dynamics import COUPLINGS, RigidBody, RigidState, added_mass, backward_difference
from .kinematics import Pose
from .model import UnsteadyFlow
from .panel import SolverError
from .simulation import Record, SimulationDiverged
from .vehicle import Schedule, VertebraBody
from .wake import fluid_impulse


def neutral_span(mass: float, rho: float, area: float) -> float:
    """Span [m] at which the vehicle is neutrally buoyant: mass = rho * area * span."""
    return mass / (rho * area)


@dataclass
class FreeRecord(Record):
    """A Record with the vehicle's extra histories and snapshots."""

    span: float = 1.0
    theta_te: list = field(default_factory=list)
    impulse_x: list = field(default_factory=list)   # body + fluid impulse, whole span [N s]
    impulse_y: list = field(default_factory=list)
    snapshots: list = field(default_factory=list)  # (t, outline (N+1, 2), wake (M, 3))
    added_mass_body: np.ndarray | None = None      # whole span, about the cg, undeformed

    def coefficients(self) -> dict[str, np.ndarray]:
        """cx, cy, cm of the whole vehicle: F / (q_ref c span), M / (q_ref c^2 span)."""
        a = self.arrays()
        q = 0.5 * self.rho * self.u_ref**2
        return {"cx": a["fx"] / (q * self.chord * self.span),
                "cy": a["fy"] / (q * self.chord * self.span),
                "cm": a["moment"] / (q * self.chord**2 * self.span)}


def make_vehicle(case: FreeCase):
    """(VertebraBody, Schedule, RigidBody, span) of a case."""
    b, v = case.body, case.vehicle
    vb = VertebraBody(b.chord, b.thickness, b.n_panels, v.x1_c, v.x2_c, v.n_vertebrae)
    sched = Schedule(tuple(case.schedule.times), tuple(np.radians(case.schedule.theta_te_deg)))
    span = v.span if v.span is not None else neutral_span(v.mass, case.solver.rho, vb.area(0.0))
    return vb, sched, RigidBody(v.mass, v.inertia), span


def initial_state(case: FreeCase) -> RigidState:
    """Centre of mass at (x, y), nose along the heading (pitch = heading - 180 deg)."""
    i = case.initial
    h = np.radians(i.heading_deg)
    return RigidState(i.x, i.y, h - np.pi, i.speed * np.cos(h), i.speed * np.sin(h), 0.0)


def snapshot_times(case: FreeCase) -> np.ndarray:
    o = case.output
    if o.snapshot_times:
        return np.asarray(sorted(o.snapshot_times))
    if o.n_snapshots == 0:
        return np.zeros(0)
    return np.linspace(0.0, case.solver.t_end, o.n_snapshots)


def run_free(case: FreeCase, progress: Callable[[int, int], None] | None = None) -> FreeRecord:
    """Run a free-swimming case. Raises SimulationDiverged with the partial FreeRecord."""
    vb, sched, rigid, span = make_vehicle(case)
    s = case.solver
    c = case.body.chord
    ref = np.array([case.vehicle.cg_c * c, 0.0])
    flow = UnsteadyFlow(vb.contour(sched.angle(0.0)), ref, s.dt, s.core_c * c,
                        lifting=case.body.lifting, u_ref=case.u_ref, rho=s.rho, tol=s.tol,
                        max_iter=s.max_iter, wake_fallback=s.wake_fallback == "kinematic")
    step = COUPLINGS[case.vehicle.coupling]
    rec = FreeRecord(c, case.u_ref, s.rho, case.vehicle.cg_c, span=span)
    rec.added_mass_body = span * added_mass(flow.body_panels, flow.mats, ref, s.rho)
    dt = s.dt
    n = int(round(s.t_end / dt))
    st0 = initial_state(case)
    state = RigidState(st0.x + dt * st0.u, st0.y + dt * st0.v, st0.theta, st0.u, st0.v, 0.0)
    v_max = s.max_speed_factor * max(case.initial.speed, 1e-3)
    snaps = list(snapshot_times(case))
    u_hist: list[np.ndarray] = []
    ma_cache: tuple[int, np.ndarray] | None = None
    for k in range(1, n + 1):
        t = k * dt
        th_te, rate = sched.angle(t), sched.rate(t)
        flow.set_shape(vb.contour(th_te))
        pose = Pose(state.x, state.y, state.theta, state.u, state.v, state.omega)
        try:
            r = flow.solve(t, pose, vb.contour_rate(th_te, rate))
        except (SolverError, np.linalg.LinAlgError, FloatingPointError) as exc:
            raise SimulationDiverged(k, t, str(exc), _finish(rec, flow)) from None
        force = span * np.array([r.fx, r.fy])
        moment = span * r.moment
        if ma_cache is None or ma_cache[0] != id(flow.mats):
            ma_cache = (id(flow.mats), span * added_mass(flow.body_panels, flow.mats, ref, s.rho))
        u_hist = (u_hist + [state.body_velocity()])[-3:]
        dU = backward_difference(u_hist, dt)
        if k % case.output.every == 0 or k == n:
            rec.add(r, flow.wake.m)
            rec.theta_te.append(th_te)
            pf = span * fluid_impulse(r.panels, r.sol, flow.wake, s.rho)
            rec.impulse_x.append(rigid.mass * state.u + pf[0])
            rec.impulse_y.append(rigid.mass * state.v + pf[1])
            # the recorded force is the whole vehicle's (per-span loads times the span)
            rec.fx[-1], rec.fy[-1], rec.moment[-1] = force[0], force[1], moment
        while snaps and snaps[0] <= t + 0.5 * dt:
            snaps.pop(0)
            rec.snapshots.append((t, r.panels.nodes.copy(),
                                  np.column_stack([flow.wake.pos, flow.wake.gamma])))
        state = step(state, rigid, force, moment, dt, ma_body=ma_cache[1], dU=dU)
        flow.advance()
        speed = float(np.hypot(state.u, state.v))
        if not all(np.isfinite([state.x, state.y, state.theta, state.u, state.v, state.omega])):
            raise SimulationDiverged(k, t, "non-finite body state", _finish(rec, flow))
        if speed > v_max:
            raise SimulationDiverged(k, t, f"body speed {speed:.3g} m/s exceeds "
                                     f"{s.max_speed_factor:g} x the initial speed",
                                     _finish(rec, flow))
        if progress is not None:
            progress(k, n)
    return _finish(rec, flow)


def _finish(rec: FreeRecord, flow: UnsteadyFlow) -> FreeRecord:
    rec.final_wake = np.column_stack([flow.wake.pos, flow.wake.gamma])
    rec.vortices_moved = flow.vortices_moved
    return rec
