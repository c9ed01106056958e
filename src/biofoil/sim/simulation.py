"""The clock: run a prescribed-motion case step by step, record, stop on divergence.

The model (:class:`biofoil.sim.model.UnsteadyFlow`) only knows how to step; this module owns the
time loop, the divergence checks and the record. The first instant solved is t = dt: at
t = 0 the body starts impulsively from rest in fluid at rest with no circulation (Gamma_0 = 0).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..body import kinematics as kin
from ..body.geometry import make_contour
from ..config import Case
from ..flow.panel import SolverError
from .model import StepResult, UnsteadyFlow


class SimulationDiverged(RuntimeError):
    """A run that stopped: carries the step, the time, the cause and the partial record."""

    def __init__(self, step: int, t: float, cause: str, record: Record):
        super().__init__(f"diverged at step {step} (t = {t:.6g} s): {cause}")
        self.step, self.t, self.cause, self.record = step, t, cause, record


@dataclass
class Record:
    """Time histories (lists while running; :meth:`arrays` turns them into arrays)."""

    chord: float
    u_ref: float
    rho: float
    moment_point_c: float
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
    final_wake: np.ndarray | None = None
    vortices_moved: int = 0  # shed vortices pushed back out of the body (wake.keep_out_of_body)
    vortices_merged: int = 0  # far-wake amalgamations (wake.amalgamate)

    def add(self, r: StepResult, n_vort: int) -> None:
        p = r.pose
        for name, val in (("time", r.t), ("x", p.x), ("y", p.y), ("theta", p.theta),
                          ("u", p.u), ("v", p.v), ("omega", p.omega), ("fx", r.fx),
                          ("fy", r.fy), ("moment", r.moment),
                          ("gamma_bound", r.sol.gamma_bound), ("gamma_wake", r.gamma_wake),
                          ("iterations", r.sol.iterations),
                          ("residual_normal", r.sol.residual_normal),
                          ("residual_kutta", r.sol.residual_kutta),
                          ("residual_wake", r.sol.residual_wake), ("n_vortices", n_vort),
                          ("wake_fallback", float(r.sol.wake_fallback))):
            getattr(self, name).append(val)
        self.cp.append(r.cp.copy())
        self.panel_x.append(r.panels.mid[:, 0].copy())
        self.panel_y.append(r.panels.mid[:, 1].copy())

    def arrays(self) -> dict[str, np.ndarray]:
        out = {}
        for k, v in self.__dict__.items():
            if isinstance(v, list) and k != "snapshots":
                out[k] = np.asarray(v, dtype=float)
        return out

    def coefficients(self) -> dict[str, np.ndarray]:
        """cx, cy per (q_ref c) and cm per (q_ref c^2), inertial axes, about the reference
        point; q_ref = rho u_ref^2 / 2."""
        a = self.arrays()
        q = 0.5 * self.rho * self.u_ref**2
        return {"cx": a["fx"] / (q * self.chord), "cy": a["fy"] / (q * self.chord),
                "cm": a["moment"] / (q * self.chord**2)}


def make_motion(case: Case):
    """The prescribed motion of a case (kinematics objects in SI units)."""
    m = case.motion
    c = case.body.chord
    if m.kind == "surge":
        return kin.Surge(m.speed, m.amplitude, m.frequency_hz)
    if m.kind == "plunge":
        return kin.Plunge(m.speed, m.amplitude_c * c,
                          kin.omega_from_reduced_frequency(m.reduced_frequency, m.speed, c))
    if m.kind == "pitch":
        return kin.Pitch(m.speed, np.radians(m.mean_deg), np.radians(m.amplitude_deg),
                         kin.omega_from_reduced_frequency(m.reduced_frequency, m.speed, c))
    return kin.Impulsive(m.speed, np.radians(m.alpha_deg))


def reference_c(case: Case) -> float:
    """Body reference point as x / c: the pivot for pitch motions, else ``body.ref``."""
    return case.motion.pivot_c if case.motion.kind == "pitch" else case.body.ref


def amalgamation(solver, chord: float) -> tuple[float, float] | None:
    """(d_far [m], frac) for UnsteadyFlow, or None when amalgamation is off."""
    if solver.amalgamate_far_c <= 0:
        return None
    return solver.amalgamate_far_c * chord, solver.amalgamate_frac


def make_flow(case: Case) -> UnsteadyFlow:
    b, s = case.body, case.solver
    c = b.chord
    contour = make_contour(b.shape, b.n_panels, b.chord)
    ref_c = reference_c(case)
    return UnsteadyFlow(contour, np.array([ref_c * b.chord, 0.0]), s.dt, s.core_c * b.chord,
                        lifting=b.is_lifting, u_ref=case.u_ref, rho=s.rho, tol=s.tol,
                        max_iter=s.max_iter, wake_fallback=s.wake_fallback == "kinematic",
                        amalgamation=amalgamation(s, c))


def run_case(case: Case, progress: Callable[[int, int], None] | None = None,
             keep_flow: bool = False, flow: UnsteadyFlow | None = None) -> Record:
    """Run a prescribed-motion case (on ``flow`` if given, a fresh :func:`make_flow` else).
    Raises SimulationDiverged (with the partial record) if a step fails to converge or
    produces non-finite values."""
    flow = flow if flow is not None else make_flow(case)
    motion = make_motion(case)
    dt = case.solver.dt
    n = int(round(case.solver.t_end / dt))
    rec = Record(case.body.chord, case.u_ref, case.solver.rho, reference_c(case))
    every = case.output.every
    for k in range(1, n + 1):
        t = k * dt
        try:
            r = flow.solve(t, motion.pose(t))
        except (SolverError, np.linalg.LinAlgError, FloatingPointError) as exc:
            rec.final_wake = np.column_stack([flow.wake.pos, flow.wake.gamma])
            raise SimulationDiverged(k, t, str(exc), rec) from None
        bad = _nonfinite(r)
        if bad:
            rec.final_wake = np.column_stack([flow.wake.pos, flow.wake.gamma])
            raise SimulationDiverged(k, t, f"non-finite {bad}", rec)
        if k % every == 0 or k == n:
            rec.add(r, flow.wake.m)
        flow.advance()
        if progress is not None:
            progress(k, n)
    rec.final_wake = np.column_stack([flow.wake.pos, flow.wake.gamma])
    rec.vortices_moved = flow.vortices_moved
    rec.vortices_merged = flow.vortices_merged
    if keep_flow:
        rec.flow = flow  # type: ignore[attr-defined]
    return rec


def _nonfinite(r: StepResult) -> str:
    if not np.all(np.isfinite(r.cp)):
        return "pressure coefficient"
    if not (np.isfinite(r.fx) and np.isfinite(r.fy) and np.isfinite(r.moment)):
        return "loads"
    if not np.isfinite(r.sol.gamma_bound):
        return "bound circulation"
    return ""
