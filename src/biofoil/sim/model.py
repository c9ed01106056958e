"""A body in unsteady potential flow: place the body, solve the instant, compute the loads,
shed and convect the wake. The :class:`Simulation` (simulation.py) owns the clock.

One step reads like the paper's Fig. 2:

1. :meth:`UnsteadyFlow.place`   body shape at t in the inertial frame, surface velocities
2. :meth:`UnsteadyFlow.solve`   influence of the existing wake, Basu-Hancock iteration
                                (wake-panel length and angle, Kutta quadratic), potentials,
                                Eq. 5 pressures and loads
3. :meth:`UnsteadyFlow.advance` convect the wake and shed the new vortex

Core-level module: numpy / scipy / numba only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..body.geometry import Panels
from ..body.kinematics import Pose
from ..defaults import PAPER
from ..flow import fused, wakepanel
from ..flow import kutta as kutta_form
from ..flow.bodymatrix import GL_W, GL_X, panels_of
from ..flow.farfield import panels_velocity_far
from ..flow.loads import dphi_dt, integrate_loads, pressure_and_loads, pressure_coefficient
from ..flow.panel import (
    WAKE_MARGIN,
    BodyInstant,
    BodyMatrices,
    Instant,
    body_matrices,
    solve_instant,
)
from ..flow.singularities import blob_velocity, resolve_backend
from ..flow.wake import (
    Wake,
    amalgamate,
    fluid_impulse,
    keep_out_of_body,
    shed_and_convect,
)


def rotation(theta: float) -> np.ndarray:
    """Rotation matrix body -> inertial for pitch ``theta`` (counter-clockwise positive)."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


@dataclass
class StepResult:
    """Everything one instant produced (inertial frame)."""

    t: float
    pose: Pose
    panels: Panels          # inertial panels
    v_cp: np.ndarray        # (N, 2) surface velocity at the control points [m/s]
    sol: Instant
    cp: np.ndarray          # (N,)
    fx: float               # force per unit span [N/m], inertial x
    fy: float
    moment: float           # about the reference point, per unit span [N m / m], CCW +
    gamma_wake: float       # wake panel + shed vortices [m^2/s]


@dataclass
class FlowState:
    """The flow's state between steps (everything a step reads from the last one).

    wake         the free vortices (inertial frame)
    gamma_bound  Gamma_{k-1}, the last bound circulation [m^2/s] (Eq. 2b)
    phi_hist     the last (up to 3) surface potentials, for Eq. 5's dphi/dt
    guess_body   the last wake panel (Delta [m], angle in the body frame [rad]): the next
                 Basu-Hancock iteration's starting guess
    imp_hist     the last (up to 3) fluid impulses (P_x, P_y) [per unit span] (loads =
                 "impulse")
    n_adv        steps advanced (the amalgamation's parity)
    vortices_moved, vortices_merged   counters (wake.keep_out_of_body, wake.amalgamate)
    n_ambient    the first n_ambient free vortices are ambient ([flow]: there before the
                 start, sim.ambient): convected and acting like shed ones, never merged
                 and never counted as shed (Gamma_wake is the shed vortices' alone)
    """

    wake: Wake = field(default_factory=Wake)
    gamma_bound: float = 0.0
    phi_hist: list = field(default_factory=list)
    guess_body: tuple[float, float] | None = None
    imp_hist: list = field(default_factory=list)
    n_adv: int = 0
    vortices_moved: int = 0
    vortices_merged: int = 0
    n_ambient: int = 0


KUTTA = ("pressure", "circulation")
LOADS = ("pressure", "impulse")
FUSED = True
"""The default of ``UnsteadyFlow(fused=None)``: the fused compiled instant and advance
(flow/fused.py) where :meth:`UnsteadyFlow.fused_applies` allows them (tests set it False to
run the phase-by-phase compiled path)."""


class UnsteadyFlow:
    """The flow around one body.

    contour    (N+1, 2) body-frame nodes (clockwise, node 0 at the TE; geometry.py)
    ref_point  (2,) body-frame reference point (pose and moments refer to it) [m]
    dt         time step [s]
    core       Krasny blob radius of the free vortices [m]
    lifting    False: no Kutta condition, no wake (pure potential flow, e.g. a cylinder)
    u_ref      reference speed for Cp [m/s]
    rho        fluid density [kg/m^3] (forces per unit span)
    kutta      "circulation" (default): the paper's Eq. 2a (first-order dGamma/dt); "pressure":
               the unsteady Kutta condition as Eq. 5's equal pressures on the two trailing-edge
               panels, with Eq. 5's own backward difference of the potential's jump (no
               pressure jump left at the TE; flow.panel's module docstring says what differs)
    loads      "pressure" (this class's default, the paper's; case files default to
               "impulse", config.Solver.loads): force and moment by integrating the Eq. 5
               pressures;
               "impulse": the force F = -dP/dt of the fluid's impulse (wake.fluid_impulse,
               wake included) by Eq. 5's backward difference, the moment the pressures'
               (Cp is still Eq. 5's)
    fused      the compiled instant and advance in one call each (flow/fused.py; the same
               results bit for bit) where :meth:`fused_applies` allows; None: ``FUSED``
    """

    def __init__(self, contour: np.ndarray, ref_point: np.ndarray, dt: float, core: float,
                 lifting: bool = True, u_ref: float = 1.0, rho: float = PAPER.rho,
                 tol: float = 1e-10, max_iter: int = 50, wake_fallback: bool = False,
                 amalgamation: tuple[float, float] | None = None, backend: str | None = None,
                 kutta: str = "circulation", loads: str = "pressure",
                 fused: bool | None = None):
        if loads not in LOADS:
            raise ValueError(f"loads must be one of {LOADS}, got {loads!r}")
        self.load_model = loads
        if kutta not in KUTTA:
            raise ValueError(f"kutta must be one of {KUTTA}, got {kutta!r}")
        self.kutta = kutta
        self.ref_point = np.asarray(ref_point, dtype=float)
        self.dt = float(dt)
        self.core = float(core)
        self.lifting = bool(lifting)
        self.u_ref = float(u_ref)
        self.rho = float(rho)
        self.tol = tol
        self.max_iter = max_iter
        self.wake_fallback = bool(wake_fallback)
        # far-wake amalgamation (d_far [m], frac) or None (wake.amalgamate)
        self.amalgamation = amalgamation
        # the kernels, chosen once: "numba" (compiled) or "numpy" (the reference); None reads
        # BIOFOIL_BACKEND (default numba)
        self.backend = resolve_backend(backend)
        self.fused = FUSED if fused is None else bool(fused)
        self.state = FlowState()
        self.shape_version = 0
        self.set_shape(contour)

    # the flow state, by name (FlowState holds it)
    wake = property(lambda self: self.state.wake)
    gamma_bound = property(lambda self: self.state.gamma_bound)
    vortices_moved = property(lambda self: self.state.vortices_moved)
    vortices_merged = property(lambda self: self.state.vortices_merged)

    def add_ambient(self, vortices: np.ndarray) -> None:
        """Ambient vortices (M, 3) [x, y, gamma] (inertial [m], [m^2/s]) at the head of the
        wake, before the first step: from then on they are free vortices like the shed ones
        (FlowState.n_ambient keeps them out of merging and out of Gamma_wake)."""
        st = self.state
        if st.n_adv or st.wake.m != st.n_ambient:
            raise RuntimeError("ambient vortices go in before the first step")
        v = np.asarray(vortices, dtype=float).reshape(-1, 3)
        st.wake = Wake(np.vstack([st.wake.pos, v[:, :2]]),
                       np.concatenate([st.wake.gamma, v[:, 2]]),
                       np.concatenate([st.wake.beta, np.full(len(v), np.nan)]))
        st.n_ambient += len(v)

    # -- shape ----------------------------------------------------------------------------
    def set_shape(self, contour: np.ndarray) -> None:
        """Body-frame shape; influence matrices (and their LU) are rebuilt only when it
        changes."""
        contour = np.asarray(contour, dtype=float)
        if getattr(self, "_contour", None) is not None and np.array_equal(contour, self._contour):
            return
        self._contour = contour.copy()
        self.shape_version += 1
        self.body_panels = panels_of(contour, self.backend)
        self.mats: BodyMatrices = body_matrices(self.body_panels, self.backend)

    # -- phase 1 --------------------------------------------------------------------------
    def place(self, pose: Pose, shape_velocity: np.ndarray | None = None) -> BodyInstant:
        """On return: inertial panels of the current shape at ``pose`` and the velocity of every
        control point and of the TE node (rigid motion + ``shape_velocity`` (N+1, 2), the
        body-frame velocity of the nodes due to deformation)."""
        R = rotation(pose.theta)
        if self.backend != "numpy":
            sv = (np.zeros((0, 2)) if shape_velocity is None
                  else np.ascontiguousarray(shape_velocity, dtype=float))
            nodes, mid, tan, nrm, length, v_cp, v_te = wakepanel.place(
                self._contour, self.ref_point[0], self.ref_point[1], pose.theta, pose.x,
                pose.y, pose.u, pose.v, pose.omega, sv)
            return BodyInstant(Panels(nodes, mid, tan, nrm, length), v_cp, v_te, R)
        X0 = np.array([pose.x, pose.y])
        nodes = X0 + (self._contour - self.ref_point) @ R.T
        pan = Panels.from_nodes(nodes)
        V0 = np.array([pose.u, pose.v])
        rel = pan.mid - X0
        v_cp = V0 + pose.omega * np.column_stack([-rel[:, 1], rel[:, 0]])
        rel_te = nodes[0] - X0
        v_te = V0 + pose.omega * np.array([-rel_te[1], rel_te[0]])
        if shape_velocity is not None:
            sv = np.asarray(shape_velocity) @ R.T
            v_cp = v_cp + 0.5 * (sv[1:] + sv[:-1])
            v_te = v_te + sv[0]
        return BodyInstant(pan, v_cp, v_te, R)

    # -- phases 2-4 ----------------------------------------------------------------------
    def solve(self, t: float, pose: Pose, shape_velocity: np.ndarray | None = None) -> StepResult:
        """The instant at ``t``: place -> keep the wake out of the body -> solve the N + 3
        unknowns -> Eq. 5 pressures and loads (each a method below). Changes the flow state
        only by moving vortices out of the body and adding this instant's potential to the
        history; :meth:`advance` takes the result on."""
        body = self.place(pose, shape_velocity)
        if self.fused_applies():
            res = self._solve_fused(t, pose, body)
            if res is not None:
                return res
        self.keep_wake_outside(body)
        sol = self.solve_unknowns(body, pose)
        return self.loads(t, pose, body, sol)

    # -- the fused compiled path ----------------------------------------------------------
    def fused_applies(self) -> bool:
        """The one rule of the fused path (flow/fused.py): the compiled kernels ("numba"), a
        lifting body, no ambient vortices, and ``self.fused``. Otherwise, and for any instant
        the fused call hands back (a free vortex inside the body, an iteration that did not
        converge, a Kutta quadratic without a real root, non-finite values), the phases run
        one by one; the results are the same bit for bit either way. A subclass or a patch
        that replaces a phase method (loads, solve_unknowns, keep_wake_outside) gets the
        phases too."""
        cls = type(self)
        return (self.fused and self.backend == "numba" and self.lifting
                and self.state.n_ambient == 0 and cls.loads is PHASES[0]
                and cls.solve_unknowns is PHASES[1] and cls.keep_wake_outside is PHASES[2])

    def _solve_fused(self, t: float, pose: Pose, body: BodyInstant) -> StepResult | None:
        """keep_wake_outside, solve_unknowns and loads of the placed ``body`` in one compiled
        call (fused.instant), or None where it hands the instant back."""
        st, mats, pan = self.state, self.mats, body.panels
        wake = st.wake
        # the two angles NumPy computes (fused.py): the TE bisector and the wedge's sector
        e_bis = pan.te_bisector()
        bis = float(np.arctan2(e_bis[1], e_bis[0]))
        # np.clip's value without its call (a scalar: the same number)
        wedge = float(np.arccos(min(max(-pan.tangent[-1] @ pan.tangent[0], -1.0), 1.0)))
        half_ext = np.pi - 0.5 * wedge - WAKE_MARGIN
        g = st.guess_body
        gd, gt = (0.0, 0.0) if g is None else (float(g[0]), float(g[1] + pose.theta))
        kt = self._kutta_history()
        c_k, h_k = (0.0, 0.0) if kt is None else (float(kt[0]), float(kt[1]))
        ph, ih = st.phi_hist, st.imp_hist
        none = np.zeros(0)
        impulse = self.load_model == "impulse"
        out = fused.instant(
            pan.nodes, pan.mid, pan.tangent, pan.normal, pan.length, body.v_cp, body.v_te,
            np.ascontiguousarray(body.rot), float(pose.x), float(pose.y), bis, half_ext,
            mats.Ainv, mats.An, mats.At, mats.Bn, mats.Bt, mats.Ainv_Bn, mats.perimeter,
            mats.i_le, mats.le_node, mats.anchor, mats.path, mats.path_w, mats.phi_src,
            float(mats.phi_bound), np.ascontiguousarray(wake.pos),
            np.ascontiguousarray(wake.gamma, dtype=float),
            np.ascontiguousarray(wake.beta, dtype=float), self.core * self.core,
            float(st.gamma_bound), self.dt, g is not None, gd, gt, float(self.tol),
            int(self.max_iter), c_k, h_k, GL_X, GL_W, ph[-1] if ph else none,
            ph[-2] if len(ph) > 1 else none, min(len(ph), 2), self.u_ref,
            0.5 * self.rho * self.u_ref**2, impulse, self.rho,
            ih[-1] if ih else np.zeros(2), ih[-2] if len(ih) > 1 else np.zeros(2),
            min(len(ih), 2))
        (status, sigma, gamma, q, phi, beta, delta, theta_w, gamma_w, it, res_n, kr,
         res_w, cp, fx, fy, m, imp) = out
        if status != wakepanel.CONVERGED:
            return None
        res_k = kutta_form.residual(kr[0], kr[1], kr[2] * gamma + kr[3]
                                    - 2.0 * c_k * float(kr[4]) / self.dt)
        P = mats.perimeter
        sol = Instant(sigma, gamma, gamma * P, q, phi, beta, pan.nodes[0].copy(), delta,
                      theta_w, gamma_w, it, res_n, res_k, res_w, False)
        st.phi_hist = (ph + [phi])[-3:]
        if impulse:
            st.imp_hist = (ih + [imp])[-3:]
        return StepResult(t, pose, pan, body.v_cp, sol, cp, fx, fy, m,
                          float(wake.gamma.sum()) + sol.wake_panel_circulation)

    def _advance_fused(self, res: StepResult) -> None:
        """shed_and_convect and amalgamate after a lifting instant: the two velocity kernels,
        then one compiled call (fused.shed_convect)."""
        st, sol, pan = self.state, res.sol, res.panels
        wake = st.wake
        a, b = sol.wake_panel
        pts = np.vstack([wake.pos, (0.5 * (a + b))[None, :]])
        u = panels_velocity_far(pan.nodes, sol.sigma, np.full(pan.n, sol.gamma), pts)
        if wake.m:
            u += blob_velocity(wake.pos, wake.gamma, self.core, pts)
        st.n_adv += 1
        am = self.amalgamation
        d_far, frac = (0.0, 0.0) if am is None else (float(am[0]), float(am[1]))
        pos, gam, beta, n = fused.shed_convect(
            pts, u, np.ascontiguousarray(wake.pos), np.ascontiguousarray(wake.gamma,
                                                                         dtype=float),
            np.ascontiguousarray(sol.beta, dtype=float), sol.te, float(sol.delta),
            float(sol.theta_w), float(sol.gamma_w), self.dt, am is not None,
            float(res.pose.x), float(res.pose.y), d_far, frac, st.n_adv % 2)
        st.wake = Wake(pos, gam, beta)
        st.vortices_merged += int(n)

    def keep_wake_outside(self, body: BodyInstant) -> None:
        """On return no free vortex lies inside the placed body (wake.keep_out_of_body)."""
        st = self.state
        st.wake, moved = keep_out_of_body(st.wake, body.panels, self.core)
        st.vortices_moved += moved

    def solve_unknowns(self, body: BodyInstant, pose: Pose) -> Instant:
        """On return: the N + 3 unknowns satisfy no penetration (Eq. 1), Kelvin, the unsteady
        Kutta condition (Eq. 2b) and the wake-panel conditions (Eqs. 3-4): the paper's double
        iteration, started from the last wake panel."""
        st = self.state
        guess = None
        if st.guess_body is not None:
            guess = (st.guess_body[0], st.guess_body[1] + pose.theta)
        return solve_instant(body, self.mats, st.wake.pos, st.wake.gamma, st.wake.beta,
                             st.gamma_bound, self.dt, self.core, guess, self.lifting,
                             self.tol, self.max_iter, self.wake_fallback, self.backend,
                             self._kutta_history())

    def _kutta_history(self) -> tuple[float, float] | None:
        """(c_k, h) of Eq. 5's backward difference (loads.dphi_dt) of the potential's jump
        J = phi_0 - phi_N-1 across the trailing edge, dJ/dt = (c_k J_k - h) / dt, from the
        last surface potentials; None for Eq. 2a (kutta = "circulation") and at the first
        step, where Eq. 5 takes dphi/dt = 0 and the start is impulsive (Eq. 2a sheds the
        starting vortex)."""
        hist = self.state.phi_hist
        if self.kutta == "circulation" or not hist:
            return None
        j1 = float(hist[-1][0] - hist[-1][-1])
        if len(hist) == 1:
            return 1.0, j1
        j2 = float(hist[-2][0] - hist[-2][-1])
        return 1.5, 0.5 * (4.0 * j1 - j2)

    def loads(self, t: float, pose: Pose, body: BodyInstant, sol: Instant) -> StepResult:
        """On return: Cp by Eq. 5 (dphi/dt by second-order backward differences of the surface
        potential) and the pressure loads per unit span about the reference point."""
        st = self.state
        st.phi_hist = (st.phi_hist + [sol.phi])[-3:]
        pan = body.panels
        dpdt = dphi_dt(st.phi_hist, self.dt)
        if self.backend == "numpy":
            cp = pressure_coefficient(sol.q, body.v_cp, dpdt, self.u_ref)
            fx, fy, m = integrate_loads(cp, pan.normal, pan.length, pan.mid,
                                        np.array([pose.x, pose.y]))
        else:
            cp, fx, fy, m = pressure_and_loads(sol.q, body.v_cp, dpdt, self.u_ref, pan.normal,
                                               pan.length, pan.mid, pose.x, pose.y)
        qref = 0.5 * self.rho * self.u_ref**2
        fx, fy, m = qref * fx, qref * fy, qref * m
        if self.load_model == "impulse":
            fx, fy = self._impulse_force(pan, sol)
        # Kelvin: bound + wake panel + shed vortices = 0 (panel.py); the ambient vortices at
        # the head of the wake keep their own circulation and are not part of Gamma_wake
        shed = st.wake.gamma[st.n_ambient:] if st.n_ambient else st.wake.gamma
        return StepResult(t, pose, pan, body.v_cp, sol, cp, fx, fy, m,
                          float(shed.sum()) + sol.wake_panel_circulation)

    def _impulse_force(self, pan, sol) -> tuple[float, float]:
        """Force per unit span from the rate of change of the fluid's impulse (Lamb art. 119;
        Saffman 3.2; wake.fluid_impulse, wake included): F = -dP/dt by loads.dphi_dt's
        backward difference. Far-wake amalgamation keeps the vortices' impulse exactly (it
        merges at the circulation-weighted centroid); a vortex moved out of the body is
        treated as the flow moving it. The moment stays the pressures' (docs/method.md)."""
        st = self.state
        P = fluid_impulse(pan, sol, st.wake, self.rho, self.backend)
        st.imp_hist = (st.imp_hist + [P])[-3:]
        d = dphi_dt(st.imp_hist, self.dt)
        return -float(d[0]), -float(d[1])

    # -- phase 6 --------------------------------------------------------------------------
    def advance(self, res: StepResult) -> None:
        """Shed and convect after the instant ``res`` (the last :meth:`solve`). On return: its
        wake panel is a free vortex, every free vortex has moved with the local velocity, and
        Gamma_{k-1} is its bound circulation; bound plus wake circulation is unchanged."""
        st = self.state
        if self.fused_applies() and res.sol.delta > 0.0:
            self._advance_fused(res)
        else:
            self._advance_phases(res)
        st.gamma_bound = res.sol.gamma_bound
        if self.lifting:
            st.guess_body = (res.sol.delta, res.sol.theta_w - res.pose.theta)

    def _advance_phases(self, res: StepResult) -> None:
        """shed_and_convect, then amalgamate (the phase-by-phase advance)."""
        st = self.state
        st.wake = shed_and_convect(res.panels, res.sol, st.wake, self.core, self.dt,
                                   self.backend)
        st.n_adv += 1
        if self.amalgamation is not None:
            d_far, frac = self.amalgamation
            st.wake, n = amalgamate(st.wake, np.array([res.pose.x, res.pose.y]), d_far,
                                    frac, st.n_adv, self.backend, keep=st.n_ambient)
            st.vortices_merged += n


PHASES = (UnsteadyFlow.loads, UnsteadyFlow.solve_unknowns, UnsteadyFlow.keep_wake_outside)
"""The phase methods the fused instant stands in for (UnsteadyFlow.fused_applies)."""
