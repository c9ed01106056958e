"""The free-swimming vehicle as a model of the clock (``sim.clock``): deform the body by the TE
schedule, solve the flow, integrate the rigid-body dynamics with the chosen coupling, shed
and convect. Recording and the divergence checks are the clock's.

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

import numpy as np

from ..body.geometry import check_non_lifting
from ..body.vehicle import Schedule, VertebraBody
from ..config import FreeCase
from ..flow.singularities import resolve_backend
from .clock import Simulation, StepOutput
from .dynamics import COUPLINGS, RigidBody, RigidState, added_mass, backward_difference
from .model import rotation
from .record import FreeRecord, SnapshotRecorder, VehicleRecorder, WorkRecorder
from .simulation import case_flow


def neutral_span(mass: float, rho: float, area: float) -> float:
    """Span [m] at which the vehicle is neutrally buoyant: mass = rho * area * span."""
    return mass / (rho * area)


def make_vehicle(case: FreeCase, backend: str | None = None):
    """(VertebraBody, Schedule, RigidBody, span) of a case (None: BIOFOIL_BACKEND)."""
    b, v = case.body, case.vehicle
    backend = resolve_backend(backend)
    vb = VertebraBody(b.chord, b.thickness, b.n_panels, v.x1_c, v.x2_c, v.n_vertebrae,
                      backend)
    if not b.lifting:
        check_non_lifting(vb.contour(0.0), False)
    sched = Schedule(tuple(case.schedule.times), tuple(np.radians(case.schedule.theta_te_deg)),
                     case.schedule.ramp)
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
    """The free vehicle, the model contract of ``sim.clock``: :meth:`step` advances one dt
    through the phases of the paper's Fig. 2 and returns a ``StepOutput``; it records,
    checks and writes nothing (the clock does). Controllers steer with :meth:`command`."""

    def __init__(self, case: FreeCase, backend: str | None = None):
        self.case = case
        self.backend = resolve_backend(backend)
        self.vb, self.schedule, self.rigid, self.span = make_vehicle(case, self.backend)
        s = case.solver
        self.ref = np.array([case.vehicle.cg_c * case.body.chord, 0.0])
        self.flow = case_flow(case, self.vb.contour(self.schedule.angle(0.0)), self.ref,
                              case.body.lifting, self.backend)
        self.coupling = COUPLINGS[case.vehicle.coupling]
        self.dt = s.dt
        self.k = 0
        st0 = initial_state(case)
        # the first dt is free flight at the initial velocity
        self.state = RigidState(st0.x + self.dt * st0.u, st0.y + self.dt * st0.v, st0.theta,
                                st0.u, st0.v, 0.0)
        self.v_max = s.max_speed_factor * max(case.initial.speed, 1e-3)
        self._u_hist: list[np.ndarray] = []
        self._ma: tuple[int, np.ndarray] | None = None

    @property
    def t(self) -> float:
        """Time of the current state [s] (the next step solves the flow here)."""
        return (self.k + 1) * self.dt

    def theta_te(self, t: float | None = None) -> float:
        return self.schedule.angle(self.t if t is None else t)

    def command(self, schedule: Schedule) -> None:
        """Steer: the trailing-edge schedule from now on (a controller's command)."""
        self.schedule = schedule

    def added_mass_body(self) -> np.ndarray:
        """Added mass (3, 3) of the whole span about the centre of mass, current shape
        (cached per shape: the body matrices change only when the body deforms)."""
        flow = self.flow
        if self._ma is None or self._ma[0] != flow.shape_version:
            self._ma = (flow.shape_version, self.span * added_mass(
                flow.body_panels, flow.mats, self.ref, flow.rho))
        return self._ma[1]

    def step(self) -> StepOutput:
        """One dt from ``self.t``: deform -> place, solve, Eq. 5 loads -> couple; the output's
        ``state`` is the body at t + dt (:meth:`commit` sheds, convects and takes it on)."""
        k = self.k + 1
        t, dt = k * self.dt, self.dt
        flow, vb, state, span = self.flow, self.vb, self.state, self.span
        # deform: the shape at theta_TE(t) and its deformation velocity
        th_te, rate = self.schedule.angle(t), self.schedule.rate(t)
        flow.set_shape(vb.contour(th_te))
        # place, solve the N + 3 unknowns (the double iteration), Eq. 5 pressures and loads
        r = flow.solve(t, state, vb.contour_rate(th_te, rate))
        wake = flow.wake
        force = span * np.array([r.fx, r.fy])
        moment = span * r.moment
        # couple: the body dynamics with the added mass of the current shape
        self._u_hist = (self._u_hist + [state.body_velocity()])[-3:]
        dU = backward_difference(self._u_hist, dt)
        new = self.coupling(state, self.rigid, force, moment, dt,
                            ma_body=self.added_mass_body(), dU=dU)
        return StepOutput(k, t, r, wake, new, {"theta_te": th_te,
                                               "loads": (force[0], force[1], moment)})

    def commit(self, out: StepOutput) -> None:
        """Take the step on: shed the wake panel's vortex, convect the wake, move the body."""
        self.flow.advance(out.instant)
        self.k, self.state = out.k, out.state

    def state_checks(self) -> list:
        """The divergence checks of a free run (for the clock)."""
        v_max, factor = self.v_max, self.case.solver.max_speed_factor

        def finite_state(out: StepOutput) -> str:
            s = out.state
            ok = all(np.isfinite([s.x, s.y, s.theta, s.u, s.v, s.omega]))
            return "" if ok else "non-finite body state"

        def speed(out: StepOutput) -> str:
            sp = float(np.hypot(out.state.u, out.state.v))
            return (f"body speed {sp:.3g} m/s exceeds {factor:g} x the initial speed"
                    if sp > v_max else "")

        return [finite_state, speed]

    def new_record(self) -> FreeRecord:
        """An empty FreeRecord for this vehicle (added mass of the starting shape)."""
        case, s = self.case, self.case.solver
        rec = FreeRecord(case.body.chord, case.u_ref, s.rho, case.vehicle.cg_c, span=self.span)
        rec.added_mass_body = self.added_mass_body().copy()
        return rec

    def recorders(self, every: int = 1) -> list:
        """The vehicle's recorders: histories every ``every`` steps, snapshots at the case's
        times."""
        rec = self.new_record()
        return [VehicleRecorder(rec, self, every),
                SnapshotRecorder(rec, snapshot_times(self.case), self.dt),
                WorkRecorder(rec, self)]

    def outline(self) -> np.ndarray:
        """Inertial body outline (N+1, 2) at the current state and deflection."""
        R = rotation(self.state.theta)
        nodes = self.vb.contour(self.theta_te())
        return np.array([self.state.x, self.state.y]) + (nodes - self.ref) @ R.T


def run_free(case: FreeCase, progress: Callable[[int, int], None] | None = None,
             backend: str | None = None) -> FreeRecord:
    """Run a free-swimming case on ``backend`` ("numba" | "numpy"; None: BIOFOIL_BACKEND).
    Raises SimulationDiverged with the partial FreeRecord."""
    sw = Swimmer(case, backend)
    n = int(round(case.solver.t_end / case.solver.dt))
    recs = sw.recorders(case.output.every)
    Simulation(sw, n, recorders=recs, state_checks=sw.state_checks(), progress=progress).run()
    return recs[0].finish()
