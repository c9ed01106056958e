"""What the clock records: time histories (:class:`Record`, :class:`FreeRecord`) and the
recorders that fill them from each step's output (``sim.clock.Recorder``). Budgets and
diagnostics (the impulse) are recorders too, never code inside the step.

Orchestration level: numpy only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..flow.loads import surface_integrals
from ..flow.wake import fluid_impulse
from .clock import Recorder, StepOutput
from .model import StepResult
from .swimming import swimming_summary


def wake_array(wake) -> np.ndarray:
    """(M, 3) positions [m] and circulations [m^2/s] of the free vortices."""
    return np.column_stack([wake.pos, wake.gamma])


def shed_part(wake, n_ambient: int):
    """The shed vortices of ``wake`` (the first ``n_ambient`` are ambient, sim.ambient)."""
    if not n_ambient:
        return wake
    return type(wake)(wake.pos[n_ambient:], wake.gamma[n_ambient:], wake.beta[n_ambient:])


def te_pressure_jump(cp: np.ndarray) -> float:
    """|Cp_0 - Cp_{N-1}| / max |Cp|: what is left of the pressure jump across the trailing
    edge that the unsteady Kutta condition (Eq. 2) removes, in the Eq. 5 pressures."""
    return float(abs(cp[0] - cp[-1]) / max(float(np.abs(cp).max()), 1e-300))


def _integrals(r: StepResult) -> tuple[float, float, float]:
    """flow.loads.surface_integrals of the instant (compiled; each function below keeps
    its NumPy formula as the reference, backend="numpy")."""
    pan, p = r.panels, r.pose
    return surface_integrals(r.v_cp, pan.normal, pan.length, r.cp, r.sol.phi, pan.mid,
                             float(p.x), float(p.y), float(p.u), float(p.v), float(p.omega))


def surface_power(r: StepResult, rho: float, u_ref: float, backend: str = "numba") -> float:
    """Rate of work of the body surface on the fluid per unit span [W/m]: closed integral of
    p (V . n) ds with the Eq. 5 pressure and the surface velocity V (rigid motion and
    deformation; the surface pushes the fluid with p n ds). Garrick's heave power is the
    reference (docs/validation.md)."""
    if backend != "numpy":
        return 0.5 * rho * u_ref**2 * _integrals(r)[0]
    vn = np.einsum("ik,ik->i", r.v_cp, r.panels.normal)
    return 0.5 * rho * u_ref**2 * float(np.sum(r.cp * vn * r.panels.length))


def bound_kinetic_energy(r: StepResult, rho: float, span: float,
                         backend: str = "numba") -> float:
    """Kinetic energy of the fluid bound to the body [J], whole span: -(rho / 2) (closed
    integral of phi (V . n) ds) (Lamb, *Hydrodynamics*, 1932, art. 45), V . n the surface's
    normal velocity (= the fluid's, Eq. 1): the whole kinetic energy of the fluid for a body
    without a wake (the added-mass energy, checked against the exact value of a
    Karman-Trefftz section); with circulation the surface term of a potential cut at the
    trailing edge (docs/method.md)."""
    if backend != "numpy":
        return -0.5 * rho * span * _integrals(r)[1]
    vn = np.einsum("ik,ik->i", r.v_cp, r.panels.normal)
    return -0.5 * rho * span * float(np.sum(r.sol.phi * vn * r.panels.length))


def deformation_power(r: StepResult, rho: float, span: float, u_ref: float,
                      backend: str = "numba") -> float:
    """Rate of work of the surface on the fluid beyond the rigid motion [W], whole span:
    closed integral of p (V - V_rigid) . n ds (the surface pushes the fluid with p n ds),
    p by Eq. 5."""
    if backend != "numpy":
        return 0.5 * rho * u_ref**2 * span * _integrals(r)[2]
    pan, p = r.panels, r.pose
    rel = pan.mid - np.array([p.x, p.y])
    vr = np.column_stack([p.u - p.omega * rel[:, 1], p.v + p.omega * rel[:, 0]])
    vdn = np.einsum("ik,ik->i", r.v_cp - vr, pan.normal)
    return 0.5 * rho * u_ref**2 * span * float(np.sum(r.cp * vdn * pan.length))


@dataclass
class Record:
    """Time histories (lists while running; :meth:`arrays` turns them into arrays)."""

    chord: float
    u_ref: float
    rho: float
    moment_point_c: float
    backend: str = "numba"  # the kernels that computed it (sim.model.UnsteadyFlow.backend)
    time: list = field(default_factory=list)
    x: list = field(default_factory=list)
    y: list = field(default_factory=list)
    theta: list = field(default_factory=list)
    u: list = field(default_factory=list)
    v: list = field(default_factory=list)
    omega: list = field(default_factory=list)
    fx: list = field(default_factory=list)
    fy: list = field(default_factory=list)
    moment: list = field(default_factory=list)
    gamma_bound: list = field(default_factory=list)
    gamma_wake: list = field(default_factory=list)
    cp: list = field(default_factory=list)
    panel_x: list = field(default_factory=list)
    panel_y: list = field(default_factory=list)
    iterations: list = field(default_factory=list)
    residual_normal: list = field(default_factory=list)
    residual_kutta: list = field(default_factory=list)
    residual_wake: list = field(default_factory=list)
    n_vortices: list = field(default_factory=list)
    wake_fallback: list = field(default_factory=list)
    te_pressure_jump: list = field(default_factory=list)
    kutta_fallback: list = field(default_factory=list)
    power: list = field(default_factory=list)   # per unit span (x span for the vehicle)
    # [flow] (sim.ambient): the ambient vortices' tracks, (n_ambient,) per recorded step
    ambient_x: list = field(default_factory=list)
    ambient_y: list = field(default_factory=list)
    ambient_gamma: list = field(default_factory=list)
    # [sensors] (sim.sensors): the lateral line's p - p_inf [Pa], (n_sensor,) per step
    sensor_p: list = field(default_factory=list)
    final_wake: np.ndarray | None = None  # the shed vortices (the ambient ones excluded)
    vortices_moved: int = 0  # free vortices pushed back out of the body (keep_out_of_body)
    vortices_merged: int = 0  # far-wake amalgamations (wake.amalgamate)
    n_ambient: int = 0
    sensor_side: tuple = ()                 # "upper" | "lower" of each sensor
    sensor_x_c: np.ndarray | None = None    # chordwise station of each sensor
    flow_attrs: dict = field(default_factory=dict)  # sim.ambient.flow_attributes
    snapshots: list = field(default_factory=list)  # (t, outline (N+1, 2), wake (M, 3))
    # [output] field_grid (sim.field): (t, u (ny, nx), v (ny, nx)) and the axes (xs, ys)
    fields: list = field(default_factory=list)
    field_axes: tuple | None = None

    def add(self, r: StepResult, n_vort: int, loads: tuple | None = None,
            frame: tuple | None = None) -> None:
        """Append one solved instant; ``loads`` (fx, fy, moment) replaces the instant's
        per-span loads (the vehicle records its whole-span loads). ``frame`` (X_c, Y_c, C_x,
        C_y) turns a water-frame instant inertial (sim.water: positions + X_c, velocities +
        C); None: the instant is inertial already (no current)."""
        p = r.pose
        fx, fy, moment = (r.fx, r.fy, r.moment) if loads is None else loads
        x, y, u, v = p.x, p.y, p.u, p.v
        if frame is not None:
            x, y, u, v = x + frame[0], y + frame[1], u + frame[2], v + frame[3]
        for name, val in (("time", r.t), ("x", x), ("y", y), ("theta", p.theta),
                          ("u", u), ("v", v), ("omega", p.omega), ("fx", fx),
                          ("fy", fy), ("moment", moment),
                          ("gamma_bound", r.sol.gamma_bound), ("gamma_wake", r.gamma_wake),
                          ("iterations", r.sol.iterations),
                          ("residual_normal", r.sol.residual_normal),
                          ("residual_kutta", r.sol.residual_kutta),
                          ("residual_wake", r.sol.residual_wake), ("n_vortices", n_vort),
                          ("wake_fallback", float(r.sol.wake_fallback)),
                          ("kutta_fallback", float(r.sol.kutta_fallback))):
            getattr(self, name).append(val)
        self.te_pressure_jump.append(te_pressure_jump(r.cp))
        self.power.append(self.span_factor() * surface_power(r, self.rho, self.u_ref,
                                                             self.backend))
        self.cp.append(r.cp.copy())
        if frame is None:
            self.panel_x.append(r.panels.mid[:, 0].copy())
            self.panel_y.append(r.panels.mid[:, 1].copy())
        else:
            self.panel_x.append(r.panels.mid[:, 0] + frame[0])
            self.panel_y.append(r.panels.mid[:, 1] + frame[1])

    def span_factor(self) -> float:
        """1 (per unit span); the vehicle's records are whole-span."""
        return 1.0

    def trim(self) -> None:
        """Cut every history to the length of the shortest (an interrupt can land between
        the appends of one step): the record then holds whole steps only."""
        hists = self._histories()
        n = min((len(v) for v in hists.values() if v), default=0)
        for v in hists.values():
            del v[n:]

    def _histories(self) -> dict[str, list]:
        """The per-step histories by name (the list fields; snapshots and fields are not per
        step)."""
        return {k: v for k, v in self.__dict__.items()
                if isinstance(v, list) and k not in ("snapshots", "fields")}

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v, dtype=float) for k, v in self._histories().items()}

    def coefficients(self) -> dict[str, np.ndarray]:
        """cx, cy per (q_ref c) and cm per (q_ref c^2), inertial axes, about the reference
        point; q_ref = rho u_ref^2 / 2."""
        a = self.arrays()
        q = 0.5 * self.rho * self.u_ref**2
        return {"cx": a["fx"] / (q * self.chord), "cy": a["fy"] / (q * self.chord),
                "cm": a["moment"] / (q * self.chord**2)}


@dataclass
class FreeRecord(Record):
    """A Record with the vehicle's extra histories and snapshots."""

    span: float = 1.0
    theta_te: list = field(default_factory=list)
    impulse_x: list = field(default_factory=list)   # body + fluid impulse, whole span [N s]
    impulse_y: list = field(default_factory=list)
    kinetic_energy_body: list = field(default_factory=list)   # rigid body [J]
    kinetic_energy_fluid: list = field(default_factory=list)  # bound to the body [J]
    work_deformation: list = field(default_factory=list)      # since the start [J]
    drag_x: list = field(default_factory=list)    # viscous closure, inertial [N]
    drag_y: list = field(default_factory=list)
    te_x: list = field(default_factory=list)      # trailing edge, inertial [m]
    te_y: list = field(default_factory=list)
    gait_frequency: list = field(default_factory=list)  # [Hz]; 0 without a gait
    gait_phase: list = field(default_factory=list)      # [rad]
    mass: float = 0.0                                   # of the vehicle [kg]
    added_mass_body: np.ndarray | None = None      # whole span, about the cg, undeformed

    def span_factor(self) -> float:
        return self.span

    def swimming(self) -> dict:
        """Cruise speed, Strouhal number, efficiency, cost of transport (sim.swimming); {}
        without a gait."""
        return swimming_summary(self.arrays(), self.mass)

    def coefficients(self) -> dict[str, np.ndarray]:
        """cx, cy, cm of the whole vehicle: F / (q_ref c span), M / (q_ref c^2 span)."""
        a = self.arrays()
        q = 0.5 * self.rho * self.u_ref**2
        return {"cx": a["fx"] / (q * self.chord * self.span),
                "cy": a["fy"] / (q * self.chord * self.span),
                "cm": a["moment"] / (q * self.chord**2 * self.span)}


def frame_at(current, t: float) -> tuple | None:
    """(X_c, Y_c, C_x, C_y) of a current (sim.water.Current) at t, None without one."""
    return None if current is None else current.offsets(t)


def inertial_points(xy: np.ndarray, frame: tuple | None) -> np.ndarray:
    """Water-frame points (..., 2) or (M, 3) rows [x, y, ...] made inertial (+ X_c); a copy."""
    out = np.array(xy, dtype=float, copy=True)
    if frame is not None and out.size:
        out[..., 0] += frame[0]
        out[..., 1] += frame[1]
    return out


class FlowRecorder(Recorder):
    """Fills a :class:`Record` with every ``every``-th solved instant of ``flow``; on finish
    (or a divergence) adds the final wake and the vortex counters. With a ``current``
    (sim.water.Current) the water-frame instants are recorded inertial: positions + X_c(t),
    velocities + C(t); the final wake, the one the next instant would see, at
    (steps advanced + 1) dt."""

    def __init__(self, rec: Record, flow, every: int = 1, current=None):
        self.rec, self.flow, self.every = rec, flow, max(1, int(every))
        self.current = current
        rec.backend = flow.backend

    def record(self, out: StepOutput) -> None:
        self.rec.add(out.instant, out.wake.m - self.flow.state.n_ambient,
                     out.extra.get("loads"), frame_at(self.current, out.instant.t))

    def finish(self) -> Record:
        rec, flow = self.rec, self.flow
        rec.trim()
        rec.final_wake = wake_array(shed_part(flow.wake, flow.state.n_ambient))
        if self.current is not None:
            t_wake = (flow.state.n_adv + 1) * flow.dt
            rec.final_wake = inertial_points(rec.final_wake, frame_at(self.current, t_wake))
        rec.vortices_moved = flow.vortices_moved
        rec.vortices_merged = flow.vortices_merged
        return rec

    def result(self) -> Record:
        return self.rec


class VehicleRecorder(FlowRecorder):
    """A FlowRecorder for the free vehicle: whole-span loads, theta_TE and the total impulse
    of body plus fluid (``flow.wake.fluid_impulse`` of the instant's wake, whole span)."""

    def __init__(self, rec: FreeRecord, swimmer, every: int = 1):
        super().__init__(rec, swimmer.flow, every, swimmer.current)
        self.mass, self.span, self.rho = swimmer.rigid.mass, swimmer.span, swimmer.flow.rho
        self.inertia = swimmer.rigid.inertia
        self.backend = swimmer.flow.backend
        self.gait = swimmer.gait
        rec.mass = self.mass

    def record(self, out: StepOutput) -> None:
        r, rec = out.instant, self.rec
        super().record(out)
        rec.theta_te.append(out.extra["theta_te"])
        pf = self.span * fluid_impulse(r.panels, r.sol, out.wake, self.rho, self.backend)
        rec.impulse_x.append(self.mass * r.pose.u + pf[0])
        rec.impulse_y.append(self.mass * r.pose.v + pf[1])
        p = r.pose
        rec.kinetic_energy_body.append(0.5 * self.mass * (p.u**2 + p.v**2)
                                       + 0.5 * self.inertia * p.omega**2)
        rec.kinetic_energy_fluid.append(bound_kinetic_energy(r, self.rho, self.span,
                                                             self.backend))
        rec.work_deformation.append(float("nan"))  # WorkRecorder fills it in
        drag = out.extra.get("drag", (0.0, 0.0))
        rec.drag_x.append(float(drag[0]))
        rec.drag_y.append(float(drag[1]))
        fr = frame_at(self.current, r.t)
        rec.te_x.append(float(r.panels.nodes[0, 0]) + (0.0 if fr is None else fr[0]))
        rec.te_y.append(float(r.panels.nodes[0, 1]) + (0.0 if fr is None else fr[1]))
        g = self.gait
        rec.gait_frequency.append(g.osc.frequency(out.t) if g is not None else 0.0)
        rec.gait_phase.append(g.osc.phase(out.t) if g is not None else 0.0)


class WorkRecorder(Recorder):
    """The deformation work, integrated at every step (trapezoidal, from the first instant
    t = dt) whatever ``output.every`` is, written into the FreeRecord's work_deformation at
    the steps the VehicleRecorder before it in the clock's list recorded."""

    every = 1

    def __init__(self, rec: FreeRecord, swimmer):
        self.rec, self.span, self.rho = rec, swimmer.span, swimmer.flow.rho
        self.u_ref, self.backend = swimmer.flow.u_ref, swimmer.flow.backend
        self.work, self._last = 0.0, None

    def record(self, out: StepOutput) -> None:
        power = deformation_power(out.instant, self.rho, self.span, self.u_ref, self.backend)
        if self._last is not None:
            self.work += 0.5 * (power + self._last[1]) * (out.t - self._last[0])
        self._last = (out.t, power)
        rec = self.rec
        if rec.work_deformation and rec.time and rec.time[-1] == out.instant.t:
            rec.work_deformation[-1] = self.work


class SnapshotRecorder(Recorder):
    """Outline and wake at the requested times [s] (each kept at the first step within half a
    dt of it), into ``rec.snapshots``."""

    def __init__(self, rec: Record, times, dt: float, n_ambient: int = 0,
                 current=None):
        self.rec, self.snaps, self.dt, self.every = rec, sorted(times), dt, 1
        self.n_ambient = n_ambient   # the wake's first n_ambient are not shed (sim.ambient)
        self.current = current       # sim.water.Current: recorded inertial (+ X_c(t))

    def record(self, out: StepOutput) -> None:
        t = out.t
        while self.snaps and self.snaps[0] <= t + 0.5 * self.dt:
            self.snaps.pop(0)
            fr = frame_at(self.current, t)
            self.rec.snapshots.append((t, inertial_points(out.instant.panels.nodes, fr),
                                       inertial_points(wake_array(shed_part(
                                           out.wake, self.n_ambient)), fr)))
