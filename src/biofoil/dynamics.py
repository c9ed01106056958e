"""Rigid-body 3-DOF dynamics of the free vehicle and its coupling to the flow.

State (inertial frame): centre of mass (x, y) [m], pitch theta [rad], velocity (u, v) [m/s],
angular velocity omega [rad/s]. Loads are the pressure force and moment about the centre of
mass, per unit span times the span.

Coupling schemes (named, swappable; REFERENCES.md section 5):

* ``explicit`` (the paper): first-order Euler of m a = F, I omegadot = M with the loads of
  the current step. The pressure's added-mass reaction is then computed from the lagged
  backward difference of the potential, and the scheme diverges when the added mass exceeds
  the body's mass by enough (the paper saw "near-instability" at low mass).
* ``added-mass`` (default): the body equations in body axes with the added-mass matrix M_a of
  the current shape (panel solution of unit rigid-body motions) on the left-hand side,

      (M_b + M_a) (U_{n+1} - U_n) / dt = F_n + M_a D[U]_n + gyroscopic terms of M_b,

  where D[U]_n is exactly the backward difference of the body-axis velocities that the
  pressure's dphi/dt used (loads.dphi_dt), so M_a D[U]_n cancels the lagged added-mass force
  inside F_n and the new acceleration carries the full added mass.

Core module: numpy only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import Panels
from .kinematics import Pose
from .panel import BodyMatrices


def added_mass(panels: Panels, mats: BodyMatrices, ref: np.ndarray, rho: float) -> np.ndarray:
    """Added-mass matrix per unit span (3, 3) in body axes about the body-frame point ``ref``:
    M_jk = -rho sum_i phi_k,i g_j,i l_i, with phi_k the surface potential of unit motion k
    (u, v of ``ref``, omega about it; d phi_k / dn = g_k, g_3 = (r x n)_z), from the same
    Green's-identity potentials the flow solver uses for rigid motion (panel.body_matrices).
    ``panels`` are the body-frame panels the matrices were built on."""
    px, py = ref
    # motions about ref from motions about the origin: omega x (r - p) = omega x r - omega x p
    T = np.array([[1.0, 0.0, py], [0.0, 1.0, -px], [0.0, 0.0, 1.0]])
    r, nrm = panels.mid, panels.normal
    g = np.column_stack([nrm[:, 0], nrm[:, 1], r[:, 0] * nrm[:, 1] - r[:, 1] * nrm[:, 0]]) @ T
    phi = mats.phi_rigid @ T
    return -rho * (g * panels.length[:, None]).T @ phi


@dataclass(frozen=True)
class RigidState(Pose):
    """The free body's state: a Pose (centre of mass, pitch, inertial velocities) that the
    dynamics integrates."""

    def body_velocity(self) -> np.ndarray:
        """(u_b, v_b, omega): velocity in body axes."""
        c, s = np.cos(self.theta), np.sin(self.theta)
        return np.array([c * self.u + s * self.v, -s * self.u + c * self.v, self.omega])


@dataclass(frozen=True)
class RigidBody:
    mass: float      # [kg]
    inertia: float   # about the centre of mass [kg m^2]


def step_explicit(state: RigidState, body: RigidBody, force: np.ndarray, moment: float,
                  dt: float, **_) -> RigidState:
    """The paper's scheme: Euler on the accelerations, then on the velocities (the new
    velocity moves the body)."""
    u = state.u + dt * force[0] / body.mass
    v = state.v + dt * force[1] / body.mass
    om = state.omega + dt * moment / body.inertia
    return RigidState(state.x + dt * u, state.y + dt * v, state.theta + dt * om, u, v, om)


def step_added_mass(state: RigidState, body: RigidBody, force: np.ndarray, moment: float,
                    dt: float, ma_body: np.ndarray, dU: np.ndarray, **_) -> RigidState:
    """Added-mass coupling in body axes (module docstring). ``ma_body`` is the added mass
    (3, 3) of the whole span about the centre of mass, ``dU`` the pressure's backward
    difference of the body-axis velocities."""
    c, s = np.cos(state.theta), np.sin(state.theta)
    Ub = state.body_velocity()
    Fb = np.array([c * force[0] + s * force[1], -s * force[0] + c * force[1], moment])
    m, I = body.mass, body.inertia
    gyro = np.array([m * Ub[1] * Ub[2], -m * Ub[0] * Ub[2], 0.0])
    lhs = np.diag([m, m, I]) + ma_body
    dUn = np.linalg.solve(lhs, Fb + ma_body @ dU + gyro)
    U1 = Ub + dt * dUn
    th = state.theta + dt * U1[2]
    c1, s1 = np.cos(th), np.sin(th)
    u = c1 * U1[0] - s1 * U1[1]
    v = s1 * U1[0] + c1 * U1[1]
    return RigidState(state.x + dt * u, state.y + dt * v, th, u, v, U1[2])


COUPLINGS = {"explicit": step_explicit, "added-mass": step_added_mass}


def backward_difference(history: list[np.ndarray], dt: float) -> np.ndarray:
    """The same operator as loads.dphi_dt, applied to a history of vectors (latest last)."""
    if len(history) >= 3:
        return (3.0 * history[-1] - 4.0 * history[-2] + history[-3]) / (2.0 * dt)
    if len(history) == 2:
        return (history[-1] - history[-2]) / dt
    return np.zeros_like(history[-1])


def kinetic_energy(state: RigidState, body: RigidBody, ma_body: np.ndarray) -> float:
    """Kinetic energy of body plus (non-circulatory) fluid, 1/2 U^T (M_b + M_a) U."""
    U = state.body_velocity()
    M = np.diag([body.mass, body.mass, body.inertia]) + ma_body
    return float(0.5 * U @ M @ U)
