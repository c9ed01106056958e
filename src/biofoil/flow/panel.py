"""Assemble and solve one instant of the unsteady panel method (the paper's Eqs. 1-4,
Basu & Hancock 1978), and the steady Hess-Smith solve.

Unknowns at step k: source strengths sigma_j (N), one uniform vortex density gamma on all
panels (bound circulation Gamma_k = gamma P, P the perimeter, counter-clockwise positive), and
the trailing-edge wake panel: length Delta_k, angle theta_k and uniform density gamma_w.

* No penetration at the N panel centres (Eq. 1): normal velocity of all singularities equals
  the normal velocity of the moving surface.
* Kelvin: gamma_w Delta_k = Gamma_{k-1} - Gamma_k (bound + wake panel + shed vortices = 0).
* Unsteady Kutta condition (Eq. 2), equal pressure on the two trailing-edge panels: the
  paper's Eq. 2a or Eq. 5's own equal pressures (flow.kutta). Because sigma is linear in
  gamma for a given wake panel, either is a quadratic in gamma, solved exactly (the converged
  value of the paper's inner iteration), taking the root continuous with the linearised
  solution.
* Wake panel (Eqs. 3-4): tangent to the local flow relative to the trailing edge at its
  midpoint, length = that speed times dt; found by fixed-point iteration, each iteration
  re-solving the Kutta problem (the paper's double iteration, Fig. 2).

Core module: numpy / scipy only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..body.geometry import Panels
from ..defaults import wrap_angle
from . import kutta as kutta_form
from . import wakepanel
from .bodymatrix import (
    GL_W,
    GL_X,
    BodyMatrices,
    SteadySolution,
    angle_integral,
    body_matrices,
    lu_solve,
    steady_solve,
)
from .singularities import (
    TWO_PI,
    blob_velocity,
    panel_influence,
    panels_velocity,
    vortex_panel_velocity,
)

__all__ = ["BodyInstant", "BodyMatrices", "Instant", "SolverError", "SteadySolution",
           "body_matrices", "solve_instant", "steady_solve", "unwrap_angles"]


class SolverError(RuntimeError):
    """An instant that cannot be solved or did not converge."""


# --------------------------------------------------------------------------------------------
# One instant
# --------------------------------------------------------------------------------------------
@dataclass
class BodyInstant:
    """The body at one instant, inertial frame.

    panels     inertial panels
    v_cp       (N, 2) [m/s] velocity of each control point (rigid motion + deformation)
    v_te       (2,)   [m/s] velocity of the trailing-edge node
    rot        (2, 2) rotation body -> inertial (columns: body x, body y axes)
    """

    panels: Panels
    v_cp: np.ndarray
    v_te: np.ndarray
    rot: np.ndarray


@dataclass
class Instant:
    """Solution at one instant. On return the normal velocity residual is at machine
    precision, the Kutta quadratic is satisfied, and gamma_wake_panel * delta ==
    gamma_prev - gamma_bound (Kelvin)."""

    sigma: np.ndarray        # (N,) [m/s]
    gamma: float             # uniform bound vortex density [m/s]
    gamma_bound: float       # Gamma_k = gamma P [m^2/s], counter-clockwise positive
    q: np.ndarray            # (N, 2) [m/s] total (absolute) exterior velocity at control points
    phi: np.ndarray          # (N,) [m^2/s] exterior potential at control points
    beta: np.ndarray         # (M,) unwrapped body-frame angles of the free vortices (state)
    te: np.ndarray           # (2,) trailing-edge node
    delta: float             # wake panel length [m] (0 for non-lifting)
    theta_w: float           # wake panel angle, inertial [rad]
    gamma_w: float           # wake panel density [m/s]
    iterations: int
    residual_normal: float   # max |normal velocity error| / velocity scale
    residual_kutta: float    # |Kutta equation| / q^2 scale
    residual_wake: float     # last relative change of (Delta, theta) in the iteration
    wake_fallback: bool = False  # the iteration did not converge: kinematic wake panel
    kutta_fallback: bool = False  # Eq. 5's Kutta form had no real root: Eq. 2a this step

    @property
    def wake_panel(self) -> tuple[np.ndarray, np.ndarray]:
        e = np.array([np.cos(self.theta_w), np.sin(self.theta_w)])
        return self.te, self.te + self.delta * e

    @property
    def wake_panel_circulation(self) -> float:
        return self.gamma_w * self.delta


def _solve_A(mats: BodyMatrices, b: np.ndarray) -> np.ndarray:
    """An^-1 b: LAPACK on reference matrices, the stored inverse on compiled ones."""
    return lu_solve(mats.lu, b) if mats.lu is not None else mats.Ainv @ b


def unwrap_angles(raw: np.ndarray, previous: np.ndarray) -> np.ndarray:
    """Continue ``previous`` angles by the wrapped increments to ``raw`` (same length)."""
    # (previous + remainder) - pi, in this order: the NumPy reference's rounding
    return previous + np.remainder(raw - previous + np.pi, TWO_PI) - np.pi


NO_KUTTA_ROOT = kutta_form.NO_KUTTA_ROOT


def _not_converged(max_iter: int, res_w: float, tol: float) -> SolverError:
    if res_w <= tol:  # converged, but only with the panel held on the wedge's edge
        return SolverError("wake-panel iteration's fixed point lies on the trailing-edge "
                           "wedge's boundary (the panel would lie along the surface) and is "
                           "rejected; [solver] wake_fallback = 'kinematic' lays it along the "
                           "trailing edge's path instead")
    return SolverError(f"wake-panel iteration did not converge in {max_iter} iterations "
                       f"(last relative change {res_w:.2e})")


def _kinematic_wake_panel(vortex_pos, vortex_gamma, core, te, v_te, bis, half_ext, dt,
                          P, backend: str = "numba") -> tuple[float, float]:
    """(Delta, theta) when no consistent wake panel exists (violent trailing-edge motion):
    along the path of the trailing edge through the fluid, the kinematic relative velocity,
    kept out of the wedge."""
    wk = blob_velocity(vortex_pos, vortex_gamma, core, te[None, :], backend)[0] - v_te
    theta_w = _clamp_to_exterior(float(np.arctan2(wk[1], wk[0])), bis, half_ext)
    return max(float(np.hypot(*wk)) * dt, 1e-6 * P), theta_w


def solve_instant(
    body: BodyInstant,
    mats: BodyMatrices,
    vortex_pos: np.ndarray,
    vortex_gamma: np.ndarray,
    vortex_beta: np.ndarray,
    gamma_prev: float,
    dt: float,
    core: float,
    guess: tuple[float, float] | None,
    lifting: bool = True,
    tol: float = 1e-10,
    max_iter: int = 50,
    fallback: bool = False,
    backend: str = "numba",
    kutta: tuple[float, float] | None = None,
) -> Instant:
    """Solve the N + 3 unknowns at one instant (paper Fig. 2).

    ``vortex_*`` are the free (shed) vortices with their unwrapped body-frame angles from the
    previous step (new ones carry NaN and are initialised here). ``gamma_prev`` is
    Gamma_{k-1}. ``guess`` = (Delta, theta_w) to start the wake-panel iteration from
    (None: trailing-edge bisector, length |v_te| dt). ``fallback``: when the iteration does
    not converge, lay the wake panel along the kinematic relative velocity of the trailing
    edge instead of failing (``Instant.wake_fallback`` says so; residual_wake keeps the last
    iteration's change). ``kutta``: None for the paper's Eq. 2a, (c_k, h) for Eq. 5's equal
    trailing-edge pressures with J's backward difference (c_k J_k - h) / dt (module docstring);
    where that quadratic has no real root (a violent tail reversal at fine panels) the step is
    solved by Eq. 2a instead and ``Instant.kutta_fallback`` says so.
    """
    if kutta is not None and lifting:
        try:
            return _solve(body, mats, vortex_pos, vortex_gamma, vortex_beta, gamma_prev, dt,
                          core, guess, lifting, tol, max_iter, fallback, backend, kutta)
        except SolverError as exc:
            if str(exc) != NO_KUTTA_ROOT:
                raise
        sol = _solve(body, mats, vortex_pos, vortex_gamma, vortex_beta, gamma_prev, dt, core,
                     guess, lifting, tol, max_iter, fallback, backend, None)
        sol.kutta_fallback = True
        return sol
    return _solve(body, mats, vortex_pos, vortex_gamma, vortex_beta, gamma_prev, dt, core,
                  guess, lifting, tol, max_iter, fallback, backend, None)


def _solve(body, mats, vortex_pos, vortex_gamma, vortex_beta, gamma_prev, dt, core, guess,
           lifting, tol, max_iter, fallback, backend, kutta) -> Instant:
    """:func:`solve_instant` with one Kutta form."""
    pan = body.panels
    nrm, tan = pan.normal, pan.tangent
    P = mats.perimeter
    reference = backend == "numpy"
    if reference:
        F = blob_velocity(vortex_pos, vortex_gamma, core, pan.mid, backend)  # at the cps
        Fn = np.einsum("ik,ik->i", F, nrm)
        Ft = np.einsum("ik,ik->i", F, tan)
        Vn = np.einsum("ik,ik->i", body.v_cp, nrm)
        Vt = np.einsum("ik,ik->i", body.v_cp, tan)
        vscale = max(float(np.abs(body.v_cp).max()), float(np.abs(F).max(initial=0.0)), 1e-300)
    else:
        # the same, in one pass (serial: at most N M = 40 x a few thousand pairs)
        Fn, Ft, Vn, Vt, vscale = wakepanel.control_point_velocities(
            np.ascontiguousarray(vortex_pos[:, 0]), np.ascontiguousarray(vortex_pos[:, 1]),
            np.ascontiguousarray(vortex_gamma, dtype=float), core * core, pan.mid, nrm, tan,
            np.ascontiguousarray(body.v_cp))
    te = pan.nodes[0].copy()

    if not lifting:
        sigma = _solve_A(mats, Vn - Fn)
        gamma, gamma_w, delta, theta_w = 0.0, 0.0, 0.0, 0.0
        Cn = Ct = np.zeros(pan.n)
        it, res_w, res_k = 0, 0.0, 0.0
        fallback_used = False
    else:
        e_bis = pan.te_bisector()
        bis = float(np.arctan2(e_bis[1], e_bis[0]))
        if guess is None:
            delta = max(float(np.hypot(*body.v_te)) * dt, 1e-6 * P)
            theta_w = bis
        else:
            delta, theta_w = guess
        # the wake panel may not enter the body: its angle stays in the exterior sector of
        # the trailing-edge wedge, WAKE_MARGIN short of either surface
        wedge = float(np.arccos(np.clip(-pan.tangent[-1] @ pan.tangent[0], -1.0, 1.0)))
        half_ext = np.pi - 0.5 * wedge - WAKE_MARGIN
        theta_w = _clamp_to_exterior(theta_w, bis, half_ext)
        dref = max(delta, 1e-12)
        if not reference:
            return _solve_lifting_compiled(body, mats, vortex_pos, vortex_gamma, vortex_beta,
                                           gamma_prev, dt, core, delta, theta_w, dref, bis,
                                           half_ext, Vn, Fn, Vt, Ft, vscale, te, tol,
                                           max_iter, fallback, kutta)
        res_w = np.inf
        r_old = None
        relax = 1.0
        L1, L0, wl = kutta_form.terms(kutta, body, pan, P, gamma_prev, dt)
        c_k = 0.0 if kutta is None else kutta[0]

        def kutta_pass(delta, theta_w):
            """Eqs. 1-2 for a given wake panel: sigma = sa + gamma sb, q = qa + gamma qb."""
            e = np.array([np.cos(theta_w), np.sin(theta_w)])
            Cw = panel_influence(np.array([te, te + delta * e]), pan.mid)[1][:, 0, :]
            Cn = np.einsum("ik,ik->i", Cw, nrm)
            Ct = np.einsum("ik,ik->i", Cw, tan)
            sa = _solve_A(mats, Vn - Fn - (gamma_prev / delta) * Cn)
            sb = _solve_A(mats, -(mats.Bn - (P / delta) * Cn))
            qa = mats.At @ sa + (gamma_prev / delta) * Ct + Ft - Vt
            qb = mats.At @ sb + mats.Bt - (P / delta) * Ct
            # pressure form: J = -wl . Q_t, Q_t = qa + Vt + gamma qb
            l1 = L1 - 2.0 * c_k * float(wl @ qb) / dt
            l0 = L0 - 2.0 * c_k * float(wl @ (qa + Vt)) / dt
            gamma = kutta_form.root(qa[0], qb[0], qa[-1], qb[-1], l1, l0, gamma_prev / P)
            if gamma is None:
                raise SolverError(NO_KUTTA_ROOT)
            return e, Cn, Ct, qa, qb, gamma, sa + gamma * sb, (gamma_prev - gamma * P) / delta

        fallback_used = False
        for it in range(1, max_iter + 1):  # noqa: B007 (it is reported)
            e, Cn, Ct, qa, qb, gamma, sigma, gamma_w = kutta_pass(delta, theta_w)
            # velocity at the wake-panel midpoint (its own contribution is zero there)
            mpt = (te + 0.5 * delta * e)[None, :]
            qm = panels_velocity(pan.nodes, sigma, np.full(pan.n, gamma), mpt, backend)[0]
            qm += blob_velocity(vortex_pos, vortex_gamma, core, mpt, backend)[0]
            w = qm - body.v_te
            d_new = float(np.hypot(*w)) * dt
            th_raw = float(np.arctan2(w[1], w[0]))
            th_new = _clamp_to_exterior(th_raw, bis, half_ext, theta_w)
            clamped = th_new != th_raw
            # residual of the fixed point (Delta / Delta_ref, theta)
            r = np.array([(d_new - delta) / dref,
                          wrap_angle(th_new - theta_w)])
            res_w = float(np.abs(r).max())
            if not np.isfinite(res_w):
                raise SolverError("wake-panel iteration produced non-finite values")
            if res_w <= tol and not clamped:
                break
            # Aitken-relaxed fixed-point update (Irons & Tuck 1969)
            if r_old is not None:
                dr = r - r_old
                den = float(dr @ dr)
                if den > 0.0:
                    relax = float(np.clip(-relax * (r_old @ dr) / den, 0.05, 1.0))
            r_old = r
            delta = max(delta + relax * r[0] * dref, 1e-3 * dref)
            # flow into the wedge: keep the panel on the sector edge while its length
            # iterates; a fixed point there (the panel wrapped round a surface) is rejected
            theta_w = th_new if clamped else _clamp_to_exterior(theta_w + relax * r[1], bis,
                                                                 half_ext)
        else:
            if not fallback:
                raise _not_converged(max_iter, res_w, tol)
            delta, theta_w = _kinematic_wake_panel(vortex_pos, vortex_gamma, core, te,
                                                   body.v_te, bis, half_ext, dt, P, backend)
            e, Cn, Ct, qa, qb, gamma, sigma, gamma_w = kutta_pass(delta, theta_w)
            fallback_used = True
        qt = qa + Vt + gamma * qb
        res_k = kutta_form.residual(qa[0] + gamma * qb[0], qa[-1] + gamma * qb[-1],
                                L1 * gamma + L0 - 2.0 * c_k * float(wl @ qt) / dt)

    # ---- velocities on the surface (exterior limit), in inertial components
    Qn = mats.An @ sigma + gamma * mats.Bn + gamma_w * Cn + Fn
    Qt = mats.At @ sigma + gamma * mats.Bt + gamma_w * Ct + Ft
    res_n = float(np.abs(Qn - Vn).max()) / vscale
    q = Qn[:, None] * nrm + Qt[:, None] * tan

    # ---- surface potential
    if not lifting and len(vortex_gamma) == 0:
        # single-valued exterior potential with known Neumann data: Green's identity
        phi = (lu_solve(mats.green_lu, mats.S @ Qn) if mats.green_lu is not None
               else mats.Ginv @ (mats.S @ Qn))
        beta = np.zeros(0)
    else:
        phi, beta = _lifting_potential(body, mats, sigma, gamma, Qt, vortex_pos, vortex_gamma,
                                       vortex_beta, core, te, delta, theta_w, gamma_w,
                                       backend)

    return Instant(sigma, gamma, gamma * P, q, phi, beta, te, delta, theta_w, gamma_w,
                   it, res_n, res_k, res_w if lifting else 0.0, fallback_used)


def _solve_lifting_compiled(body, mats, vortex_pos, vortex_gamma, vortex_beta, gamma_prev, dt,
                            core, delta, theta_w, dref, bis, half_ext, Vn, Fn, Vt, Ft, vscale,
                            te, tol, max_iter, fallback, kutta=None) -> Instant:
    """The lifting branch of :func:`solve_instant` on the compiled iteration
    (wakepanel.iterate); same equations, same results to rounding."""
    pan = body.panels
    P = mats.perimeter
    L1, L0, wl = kutta_form.terms(kutta, body, pan, P, gamma_prev, dt)
    c_k = 0.0 if kutta is None else float(kutta[0])
    u = mats.At.T @ wl
    kt = np.array([L1, L0, c_k, float(u @ (mats.Ainv @ (Vn - Fn))), float(wl @ Ft),
                   float(u @ mats.Ainv_Bn), float(wl @ mats.Bt)])
    Ainv = mats.Ainv
    s0 = Ainv @ (Vn - Fn)
    sx = np.ascontiguousarray(vortex_pos[:, 0])
    sy = np.ascontiguousarray(vortex_pos[:, 1])
    sg = np.ascontiguousarray(vortex_gamma, dtype=float)
    Cn, Ct, c, sigma = wakepanel.workspace(pan.n)
    geo = (pan.nodes, pan.mid, pan.normal, pan.tangent, Ainv, mats.At, mats.Bt, s0,
           mats.Ainv_Bn, Ft, Vt)
    status, it, delta, theta_w, gamma, gamma_w, res_w = wakepanel.iterate(
        delta, theta_w, dref, bis, half_ext, te, body.v_te, *geo, sx, sy, sg, core * core,
        gamma_prev, P, dt, tol, max_iter, Cn, Ct, c, sigma, kt, u, wl)
    if status == wakepanel.NO_KUTTA_ROOT:
        raise SolverError(NO_KUTTA_ROOT)
    if status == wakepanel.NON_FINITE:
        raise SolverError("wake-panel iteration produced non-finite values")
    fallback_used = False
    if status == wakepanel.NOT_CONVERGED:
        if not fallback:
            raise _not_converged(max_iter, res_w, tol)
        delta, theta_w = _kinematic_wake_panel(vortex_pos, vortex_gamma, core, te, body.v_te,
                                               bis, half_ext, dt, P)
        gamma, gamma_w, ok = wakepanel.kutta_pass(delta, theta_w, te, *geo[1:], gamma_prev,
                                                  P, dt, Cn, Ct, c, sigma, kt, u, wl)
        if not ok:
            raise SolverError(NO_KUTTA_ROOT)
        fallback_used = True
    Qn, Qt, q = wakepanel.surface_velocity(sigma, gamma, gamma_w, mats.An, mats.At, mats.Bn,
                                           mats.Bt, Cn, Ct, Fn, Ft, pan.normal, pan.tangent)
    res_k = kutta_form.residual(Qt[0] - Vt[0], Qt[-1] - Vt[-1],
                            L1 * gamma + L0 - 2.0 * c_k * float(wl @ Qt) / dt)
    res_n = float(np.abs(Qn - Vn).max()) / vscale
    phi, beta = _lifting_potential(body, mats, sigma, gamma, Qt, vortex_pos, vortex_gamma,
                                   vortex_beta, core, te, delta, theta_w, gamma_w)
    return Instant(sigma, gamma, gamma * P, q, phi, beta, te, delta, theta_w, gamma_w,
                   it, res_n, res_k, res_w, fallback_used)


def _lifting_potential(body, mats, sigma, gamma, Qt, vortex_pos, vortex_gamma, vortex_beta,
                       core, te, delta, theta_w, gamma_w, backend: str = "numba"):
    """Surface potential with circulation: analytic at the anchor A off the body, the line
    integral of the velocity from A to the centre of panel i_le, then Q.t integrated round the
    surface both ways (jump Gamma at the TE). Returns (phi, unwrapped free-vortex angles)."""
    pan = body.panels
    if backend != "numpy":
        # one compiled pass (wakepanel.lifting_potential); the NumPy reference follows
        return wakepanel.lifting_potential(
            pan.nodes, mats.i_le, np.ascontiguousarray(body.rot), mats.le_node, mats.anchor,
            mats.path, mats.path_w, mats.phi_src, float(mats.phi_bound), sigma, float(gamma),
            Qt, pan.length, np.ascontiguousarray(vortex_pos[:, 0]),
            np.ascontiguousarray(vortex_pos[:, 1]),
            np.ascontiguousarray(vortex_gamma, dtype=float),
            np.ascontiguousarray(vortex_beta, dtype=float), core * core, te, float(delta),
            float(theta_w), float(gamma_w), GL_X, GL_W)
    X0 = pan.nodes[mats.i_le] - body.rot @ mats.le_node  # inertial origin of the body frame
    anchor = X0 + body.rot @ mats.anchor
    path = X0 + mats.path @ body.rot.T
    path_w = mats.path_w @ body.rot.T
    phi_c = mats.phi_src @ sigma + gamma * mats.phi_bound
    beta = _free_vortex_angles(vortex_pos, vortex_beta, anchor, body.rot)
    if len(vortex_gamma):
        phi_c += float(vortex_gamma @ beta) / TWO_PI
        phi_c += float(np.sum(blob_velocity(vortex_pos, vortex_gamma, core, path, backend)
                              * path_w))
    if gamma_w != 0.0:
        w_end = te + delta * np.array([np.cos(theta_w), np.sin(theta_w)])
        a_b, b_b = body.rot.T @ (te - anchor), body.rot.T @ (w_end - anchor)
        ang = float(angle_integral(a_b[None], b_b[None], np.zeros(2))[0])
        phi_c += gamma_w * ang / TWO_PI
        phi_c += float(np.sum(vortex_panel_velocity(te, w_end, gamma_w, path, backend)
                              * path_w))
    return _integrate_surface_potential(phi_c, Qt, pan.length, mats.i_le), beta


WAKE_MARGIN = np.radians(10.0)


def _clamp_to_exterior(theta: float, bisector: float, half_sector: float,
                       side: float | None = None) -> float:
    """``theta`` limited to within ``half_sector`` of the trailing-edge ``bisector``. An angle
    inside the body's wedge goes to the sector edge on the side of ``side`` (the current
    angle, for continuity), else to the nearer edge."""
    d = wrap_angle(theta - bisector)
    if abs(d) <= half_sector:
        return theta
    if side is not None:
        ds = wrap_angle(side - bisector)
        d = ds if ds != 0.0 else d
    return bisector + float(np.copysign(half_sector, d))


def _free_vortex_angles(pos, beta_prev, anchor, rot) -> np.ndarray:
    """Body-frame angles of (z_j - anchor), unwrapped against the previous step's values
    (NaN for vortices new since then)."""
    if len(pos) == 0:
        return np.zeros(0)
    d = (pos - anchor) @ rot  # body-frame components
    raw = np.arctan2(d[:, 1], d[:, 0])
    out = raw.copy()
    ok = np.isfinite(beta_prev)
    out[ok] = unwrap_angles(raw[ok], beta_prev[ok])
    return out


def _integrate_surface_potential(phi_c, Qt, length, i0) -> np.ndarray:
    """Exterior potential at the panel centres from its value ``phi_c`` at the centre of panel
    ``i0``, integrating the tangential velocity (midpoint rule on each half panel) both ways
    round to the trailing edge."""
    h = 0.5 * Qt * length
    phi = np.empty_like(Qt)
    up = h[i0:]
    phi[i0:] = phi_c + 2.0 * np.cumsum(up) - up - up[0]
    lo = h[:i0 + 1][::-1]
    phi[:i0 + 1] = (phi_c - (2.0 * np.cumsum(lo) - lo - lo[0]))[::-1]
    return phi
