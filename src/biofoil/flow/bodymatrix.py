"""The body's influence matrices (they depend only on its shape, invariant under rigid motion:
built once per shape, rebuilt only when the body deforms) and the steady Hess-Smith solve
(Hess & Smith 1967) that shares them. Katz & Plotkin, *Low-Speed Aerodynamics*, 2nd ed.,
sections 11.2-11.3, for the constant-strength source and vortex panels.

Core module: numpy / scipy / numba.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numba import njit

from ..body.geometry import Panels
from . import singularities
from .singularities import TWO_PI, local_coords, panel_influence, source_potential


# --------------------------------------------------------------------------------------------
# Body matrices: depend only on the body's shape (invariant under rigid motion)
# --------------------------------------------------------------------------------------------
@njit(cache=True, error_model="numpy")
def dense_solve(A, B):
    """X = A^-1 B by Gaussian elimination with partial pivoting (small dense systems, no BLAS
    threads: their start-up dominated 40 x 40 solves on a busy machine). Raises on a
    singular pivot."""
    n = A.shape[0]
    M = A.copy()
    X = B.copy()
    m = X.shape[1]
    for k in range(n):
        p = k
        big = abs(M[k, k])
        for i in range(k + 1, n):
            if abs(M[i, k]) > big:
                big = abs(M[i, k])
                p = i
        if big == 0.0:
            raise ZeroDivisionError("singular matrix")
        if p != k:
            for j in range(n):
                M[k, j], M[p, j] = M[p, j], M[k, j]
            for j in range(m):
                X[k, j], X[p, j] = X[p, j], X[k, j]
        inv = 1.0 / M[k, k]
        for i in range(k + 1, n):
            f = M[i, k] * inv
            if f != 0.0:
                for j in range(k + 1, n):
                    M[i, j] -= f * M[k, j]
                for j in range(m):
                    X[i, j] -= f * X[k, j]
    # back substitution, row k of X at once (contiguous: it vectorises); each X[k, j] takes
    # the same subtractions in the same order (i ascending) as a sum per column would
    for k in range(n - 1, -1, -1):
        inv = 1.0 / M[k, k]
        for i in range(k + 1, n):
            c = M[k, i]
            for j in range(m):
                X[k, j] -= c * X[i, j]
        for j in range(m):
            X[k, j] = X[k, j] * inv
    return X


def lu_solve(lu, b):
    """scipy.linalg.lu_solve, imported when first called: only the NumPy reference factors
    (importing scipy.linalg was a tenth of a one-step run's start-up; issue [rl] 3)."""
    from scipy.linalg import lu_solve as solve

    return solve(lu, b)


@dataclass(frozen=True)
class BodyMatrices:
    """Influence coefficients of the body on its own control points, in panel-local
    components (normal / tangential), hence valid in any frame the body is moved to.

    An        (N, N) normal velocity at i per unit sigma_j
    lu        LU factors of An
    At        (N, N) tangential velocity at i per unit sigma_j
    Bn, Bt    (N,)   normal / tangential velocity at i per unit uniform gamma
    anchor    (2,)   body-frame anchor point A = c_le + d n_le, off the body at distance
                     d = P / 8 along the outward normal of the first upper panel (index i_le)
    phi_src   (N,)   potential at A per unit sigma_j, plus the line integral of the velocity
                     from A to the control point c_le (Gauss-Legendre), per unit sigma_j
    phi_bound float  the same per unit uniform gamma (body-frame angles, docs/method.md)
    path      (G, 2) body-frame Gauss points of the segment A -> c_le, and their weights
    path_w    (G,)   times the segment vector, i.e. phi(c_le) - phi(A) = sum_g path_w_g . q_g
    i_le      leading-edge node index (also the panel whose centre is c_le)
    green_lu  LU factors of (I/2 + D), D the doublet-panel potentials at the centres
              (principal value): Green's third identity on the surface of a single-valued
              exterior potential, (I/2 + D) phi = S dphi/dn
    S         (N, N) source-panel potentials at the centres
    phi_rigid (N, 3) surface potential of unit rigid motions in body axes (u and v of the
              body-frame origin, omega about it) from Green's identity: second order, where
              integrating the tangential velocity converges at first order for rotation and
              badly for a sharp trailing edge without circulation (the added mass of NACA
              0012 at 40 panels: m22 0.88 of the plate value integrated, 1.01 by Green)
    """

    An: np.ndarray
    lu: tuple | None
    At: np.ndarray
    Bn: np.ndarray
    Bt: np.ndarray
    anchor: np.ndarray
    phi_src: np.ndarray
    phi_bound: float
    path: np.ndarray
    path_w: np.ndarray
    le_node: np.ndarray
    green_lu: tuple | None
    S: np.ndarray
    phi_rigid: np.ndarray
    i_le: int
    perimeter: float
    Ainv: np.ndarray   # (N, N) inverse of An (the compiled wake-panel iteration, wakepanel.py)
    Ainv_Bn: np.ndarray  # (N,) An^-1 Bn
    G: np.ndarray      # (N, N) I/2 + D (Green's identity)

    @cached_property
    def Ginv(self) -> np.ndarray:
        """(N, N) inverse of I/2 + D, made when first needed (non-lifting bodies)."""
        if self.green_lu is not None:
            return lu_solve(self.green_lu, np.eye(len(self.G)))
        return dense_solve(self.G, np.eye(len(self.G)))


GL_X, GL_W = np.polynomial.legendre.leggauss(6)
_GL16_X, _GL16_W = np.polynomial.legendre.leggauss(16)


def angle_integral(a: np.ndarray, b: np.ndarray, anchor: np.ndarray) -> np.ndarray:
    """Integral of the body-frame angle of (z(s) - anchor) along straight segments a->b
    (Gauss-Legendre, 6 points), per segment: (S,)."""
    s = 0.5 * (GL_X + 1.0)
    pts = a[:, None, :] + s[None, :, None] * (b - a)[:, None, :]
    d = pts - anchor
    ang = np.arctan2(d[..., 1], d[..., 0])
    length = np.hypot(*(b - a).T)
    return 0.5 * length * (ang * GL_W).sum(axis=1)


def self_influence(panels: Panels):
    """Normal / tangential velocity at the panel centres per unit sigma_j (An, At: (N, N)) and
    per unit uniform gamma (Bn, Bt: (N,)), exterior limit on each panel's own centre."""
    us, uv = panel_influence(panels.nodes, panels.mid, self_panels=np.arange(panels.n))
    nrm, tan = panels.normal, panels.tangent
    return (np.einsum("ijk,ik->ij", us, nrm), np.einsum("ijk,ik->ij", us, tan),
            np.einsum("ijk,ik->i", uv, nrm), np.einsum("ijk,ik->i", uv, tan))


def body_matrices(panels: Panels, backend: str = "numba") -> BodyMatrices:
    """Influence matrices of a body given in its *body frame* (LE node at minimum x), by the
    compiled kernels or (``backend="numpy"``) the NumPy reference."""
    n = panels.n
    reference = backend == "numpy"
    if reference:
        An, At, Bn, Bt = self_influence(panels)
        S = source_potential(panels.nodes, panels.mid)
        x, y, ln, _ = local_coords(panels.nodes, panels.mid)
        th = np.arctan2(y * ln, x * (x - ln) + y * y)  # subtended angle (singularities.py)
        np.fill_diagonal(th, 0.0)  # principal value on a straight panel
        TH = th / TWO_PI
    else:
        # the compiled path in one call (the same formulas and products, bit for bit)
        (An, At, Bn, Bt, S, anchor, phi_src, phi_bound, path, path_w, phi_rigid, i_le, Ainv,
         Ainv_Bn, G) = _matrices(panels.nodes, panels.mid, panels.normal, panels.tangent,
                                 panels.perimeter, _GL16_X, _GL16_W, GL_X, GL_W)
        return BodyMatrices(An, None, At, Bn, Bt, anchor, phi_src, phi_bound, path, path_w,
                            panels.nodes[i_le].copy(), None, S, phi_rigid, int(i_le),
                            panels.perimeter, Ainv, Ainv_Bn, G)
    # the NumPy reference from here on; _matrices repeats these formulas compiled (tested
    # equal: tests/unit/test_singularities.py test_compiled_body_matrices_match_reference)
    i_le = panels.i_le
    c_le = panels.mid[i_le]
    anchor = c_le + 0.125 * panels.perimeter * panels.normal[i_le]
    seg = c_le - anchor
    path = anchor + 0.5 * (_GL16_X[:, None] + 1.0) * seg
    path_w = 0.5 * _GL16_W[:, None] * seg[None, :]
    if reference:
        us_p, uv_p = panel_influence(panels.nodes, path)
        phi_src = (source_potential(panels.nodes, anchor[None, :])[0]
                   + np.einsum("gjk,gk->j", us_p, path_w))
        phi_bound = float(angle_integral(panels.nodes[:-1], panels.nodes[1:], anchor).sum()
                          / TWO_PI + np.einsum("gjk,gk->", uv_p, path_w))
    else:
        phi_src, phi_bound = singularities.anchor_potentials(panels.nodes, anchor, path, path_w,
                                                             GL_X, GL_W)
    G = 0.5 * np.eye(n) - TH
    # unit rigid motions: dphi/dn = n_x, n_y, (r x n)_z with r from the body-frame origin
    r, nrm = panels.mid, panels.normal
    g = np.column_stack([nrm[:, 0], nrm[:, 1], r[:, 0] * nrm[:, 1] - r[:, 1] * nrm[:, 0]])
    if reference:
        from scipy.linalg import lu_factor

        lu, green_lu = lu_factor(An), lu_factor(G)
        Ainv = lu_solve(lu, np.eye(n))
        phi_rigid = lu_solve(green_lu, S @ g)
    else:
        # numba elimination: LAPACK's thread start-up dominated these 40 x 40 solves
        lu = green_lu = None
        Ainv = dense_solve(An, np.eye(n))
        phi_rigid = dense_solve(G, S @ g)
    return BodyMatrices(An, lu, At, Bn, Bt, anchor, phi_src, phi_bound, path, path_w,
                        panels.nodes[i_le].copy(), green_lu, S, phi_rigid, i_le,
                        panels.perimeter, np.ascontiguousarray(Ainv), Ainv @ Bn,
                        G)


@njit(cache=True, error_model="numpy")
def _matrices(nodes, mid, nrm, tan, P, x16, w16, glx, glw):
    """The compiled branch of :func:`body_matrices` in one pass: the same kernels
    (singularities.self_matrices, anchor_potentials, dense_solve) and the same elementwise
    formulas and BLAS products (np.dot is the BLAS NumPy's @ calls). A copy of
    body_matrices' reference branch: change both (test_compiled_body_matrices_match_reference
    holds them equal)."""
    n = mid.shape[0]
    An, At, Bn, Bt, S, TH = singularities.self_matrices(nodes, mid, nrm, tan)
    i_le = np.argmin(nodes[:-1, 0])
    c_le = mid[i_le]
    anchor = c_le + 0.125 * P * nrm[i_le]
    seg = c_le - anchor
    G16 = x16.shape[0]
    path = np.empty((G16, 2))
    path_w = np.empty((G16, 2))
    for g in range(G16):
        f = 0.5 * (x16[g] + 1.0)
        h = 0.5 * w16[g]
        for k in range(2):
            path[g, k] = anchor[k] + f * seg[k]
            path_w[g, k] = h * seg[k]
    phi_src, phi_bound = singularities.anchor_potentials(nodes, anchor, path, path_w, glx, glw)
    G = 0.5 * np.eye(n) - TH
    # unit rigid motions: dphi/dn = n_x, n_y, (r x n)_z with r from the body-frame origin
    gm = np.empty((n, 3))
    for i in range(n):
        gm[i, 0] = nrm[i, 0]
        gm[i, 1] = nrm[i, 1]
        gm[i, 2] = mid[i, 0] * nrm[i, 1] - mid[i, 1] * nrm[i, 0]
    Ainv = dense_solve(An, np.eye(n))
    phi_rigid = dense_solve(G, np.dot(S, gm))
    return (An, At, Bn, Bt, S, anchor, phi_src, phi_bound, path, path_w, phi_rigid, i_le,
            Ainv, np.dot(Ainv, Bn), G)


@njit(cache=True, error_model="numpy")
def panel_arrays(nodes):
    """body.geometry.Panels.from_nodes' arrays (mid, tangent, normal, length) compiled: the
    same elementwise formulas, a copy of from_nodes' (change both; tests/test_fused.py
    test_compiled_panels_and_dense_solve_bit_for_bit holds them equal bit for bit); also the
    panels of wakepanel.place."""
    n = nodes.shape[0] - 1
    mid = np.empty((n, 2))
    tan = np.empty((n, 2))
    nrm = np.empty((n, 2))
    length = np.empty(n)
    for k in range(n):
        dx = nodes[k + 1, 0] - nodes[k, 0]
        dy = nodes[k + 1, 1] - nodes[k, 1]
        l = math.hypot(dx, dy)
        length[k] = l
        tan[k, 0] = dx / l
        tan[k, 1] = dy / l
        nrm[k, 0] = -(dy / l)
        nrm[k, 1] = dx / l
        mid[k, 0] = 0.5 * (nodes[k + 1, 0] + nodes[k, 0])
        mid[k, 1] = 0.5 * (nodes[k + 1, 1] + nodes[k, 1])
    return mid, tan, nrm, length


def panels_of(nodes: np.ndarray, backend: str = "numba") -> Panels:
    """Panels.from_nodes, by :func:`panel_arrays` unless ``backend="numpy"``."""
    if backend == "numpy":
        return Panels.from_nodes(nodes)
    nodes = np.ascontiguousarray(nodes, dtype=float)
    mid, tan, nrm, length = panel_arrays(nodes)
    return Panels(nodes, mid, tan, nrm, length)


# --------------------------------------------------------------------------------------------
# Steady Hess-Smith
# --------------------------------------------------------------------------------------------
@dataclass
class SteadySolution:
    sigma: np.ndarray
    gamma: float
    qt: np.ndarray     # tangential velocity at the panel centres [m/s]
    cp: np.ndarray     # 1 - (qt/U)^2
    cl: float          # pressure-integrated lift coefficient (per chord)
    cl_circulation: float  # -2 Gamma / (U c) (Kutta-Joukowski)
    cm_le: float       # moment coefficient about the LE, nose-up positive


def steady_solve(panels: Panels, alpha_rad: float, u_inf: float = 1.0) -> SteadySolution:
    """Hess & Smith (1967) steady solve of a body in its body frame with freestream at angle
    of attack ``alpha`` (flow (cos a, sin a) U): N source strengths + uniform vortex, Kutta
    condition q_t,0 = -q_t,N-1 (equal speeds at the two trailing-edge panels)."""
    n = panels.n
    nrm, tan = panels.normal, panels.tangent
    An, At, Bn, Bt = self_influence(panels)
    uinf = u_inf * np.array([np.cos(alpha_rad), np.sin(alpha_rad)])
    M = np.zeros((n + 1, n + 1))
    rhs = np.zeros(n + 1)
    M[:n, :n] = An
    M[:n, n] = Bn
    rhs[:n] = -nrm @ uinf
    M[n, :n] = At[0] + At[-1]
    M[n, n] = Bt[0] + Bt[-1]
    rhs[n] = -(tan[0] + tan[-1]) @ uinf
    x = np.linalg.solve(M, rhs)
    sigma, gamma = x[:n], x[n]
    qt = At @ sigma + gamma * Bt + tan @ uinf
    cp = 1.0 - (qt / u_inf) ** 2
    chord = float(np.ptp(panels.nodes[:, 0]))
    f = -(cp * panels.length)[:, None] * nrm / chord  # force coefficient, body axes
    lift_dir = np.array([-np.sin(alpha_rad), np.cos(alpha_rad)])
    r = panels.mid - panels.nodes[panels.i_le]
    cm = float(np.sum(r[:, 0] * f[:, 1] - r[:, 1] * f[:, 0]) / chord)
    return SteadySolution(sigma, float(gamma), qt, cp, float(f.sum(0) @ lift_dir),
                          float(-2.0 * gamma * panels.perimeter / (u_inf * chord)), -cm)
