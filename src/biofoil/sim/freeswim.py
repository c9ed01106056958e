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

from ..body.vehicle import Schedule, VertebraBody
from ..config import FreeCase
from ..flow.panel import SolverError
from ..flow.wake import fluid_impulse
from .dynamics import COUPLINGS, RigidBody, RigidState, added_mass, backward_difference
from .model import UnsteadyFlow
from .simulation import Record, SimulationDiverged, amalgamation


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


class Swimmer:
    """The free vehicle stepped by the clock: deform, solve, integrate, shed. The trailing-edge
    schedule may be changed between steps (controllers do), and :meth:`step` advances one dt.
    The record fills as it goes; a divergence raises SimulationDiverged with it."""

    def __init__(self, case: FreeCase):
        self.case = case
        self.vb, self.schedule, self.rigid, self.span = make_vehicle(case)
        s = case.solver
        c = case.body.chord
        self.ref = np.array([case.vehicle.cg_c * c, 0.0])
        self.flow = UnsteadyFlow(self.vb.contour(self.schedule.angle(0.0)), self.ref, s.dt,
                                 s.core_c * c, lifting=case.body.lifting, u_ref=case.u_ref,
                                 rho=s.rho, tol=s.tol, max_iter=s.max_iter,
                                 wake_fallback=s.wake_fallback == "kinematic",
                                 amalgamation=amalgamation(s, c))
        self.coupling = COUPLINGS[case.vehicle.coupling]
        self.rec = FreeRecord(c, case.u_ref, s.rho, case.vehicle.cg_c, span=self.span)
        self.rec.added_mass_body = self.span * added_mass(self.flow.body_panels,
                                                          self.flow.mats, self.ref, s.rho)
        self.dt = s.dt
        self.k = 0
        st0 = initial_state(case)
        # the first dt is free flight at the initial velocity
        self.state = RigidState(st0.x + self.dt * st0.u, st0.y + self.dt * st0.v, st0.theta,
                                st0.u, st0.v, 0.0)
        self.v_max = s.max_speed_factor * max(case.initial.speed, 1e-3)
        self.snaps = list(snapshot_times(case))
        self._u_hist: list[np.ndarray] = []
        self._ma: tuple[int, np.ndarray] | None = None

    @property
    def t(self) -> float:
        """Time of the current state [s] (the next step solves the flow here)."""
        return (self.k + 1) * self.dt

    def theta_te(self, t: float | None = None) -> float:
        return self.schedule.angle(self.t if t is None else t)

    def step(self, record: bool = True) -> None:
        """One time step from ``self.t``."""
        self.k += 1
        k, t, dt, s = self.k, self.k * self.dt, self.dt, self.case.solver
        flow, vb, state, span = self.flow, self.vb, self.state, self.span
        th_te, rate = self.schedule.angle(t), self.schedule.rate(t)
        flow.set_shape(vb.contour(th_te))
        try:
            r = flow.solve(t, state, vb.contour_rate(th_te, rate))
        except (SolverError, np.linalg.LinAlgError, FloatingPointError) as exc:
            raise SimulationDiverged(k, t, str(exc), self.finish()) from None
        force = span * np.array([r.fx, r.fy])
        moment = span * r.moment
        if self._ma is None or self._ma[0] != id(flow.mats):
            self._ma = (id(flow.mats), span * added_mass(flow.body_panels, flow.mats, self.ref,
                                                         s.rho))
        self._u_hist = (self._u_hist + [state.body_velocity()])[-3:]
        dU = backward_difference(self._u_hist, dt)
        if record:
            rec = self.rec
            rec.add(r, flow.wake.m)
            rec.theta_te.append(th_te)
            pf = span * fluid_impulse(r.panels, r.sol, flow.wake, s.rho)
            rec.impulse_x.append(self.rigid.mass * state.u + pf[0])
            rec.impulse_y.append(self.rigid.mass * state.v + pf[1])
            # the recorded force is the whole vehicle's (per-span loads times the span)
            rec.fx[-1], rec.fy[-1], rec.moment[-1] = force[0], force[1], moment
        while self.snaps and self.snaps[0] <= t + 0.5 * dt:
            self.snaps.pop(0)
            self.rec.snapshots.append((t, r.panels.nodes.copy(),
                                       np.column_stack([flow.wake.pos, flow.wake.gamma])))
        self.state = new = self.coupling(state, self.rigid, force, moment, dt,
                                         ma_body=self._ma[1], dU=dU)
        flow.advance()
        if not all(np.isfinite([new.x, new.y, new.theta, new.u, new.v, new.omega])):
            raise SimulationDiverged(k, t, "non-finite body state", self.finish())
        speed = float(np.hypot(new.u, new.v))
        if speed > self.v_max:
            raise SimulationDiverged(k, t, f"body speed {speed:.3g} m/s exceeds "
                                     f"{s.max_speed_factor:g} x the initial speed",
                                     self.finish())

    def outline(self) -> np.ndarray:
        """Inertial body outline (N+1, 2) at the current state and deflection."""
        from .model import rotation

        R = rotation(self.state.theta)
        nodes = self.vb.contour(self.theta_te())
        return np.array([self.state.x, self.state.y]) + (nodes - self.ref) @ R.T

    def finish(self) -> FreeRecord:
        return _finish(self.rec, self.flow)


def run_free(case: FreeCase, progress: Callable[[int, int], None] | None = None) -> FreeRecord:
    """Run a free-swimming case. Raises SimulationDiverged with the partial FreeRecord."""
    sw = Swimmer(case)
    n = int(round(case.solver.t_end / case.solver.dt))
    every = case.output.every
    for k in range(1, n + 1):
        sw.step(record=(k % every == 0 or k == n))
        if progress is not None:
            progress(k, n)
    return sw.finish()


def _finish(rec: FreeRecord, flow: UnsteadyFlow) -> FreeRecord:
    rec.final_wake = np.column_stack([flow.wake.pos, flow.wake.gamma])
    rec.vortices_moved = flow.vortices_moved
    rec.vortices_merged = flow.vortices_merged
    return rec
