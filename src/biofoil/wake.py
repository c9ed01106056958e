"""The shed wake: free point vortices, shedding from the wake panel, convection.

Core module (numpy + numba kernels from :mod:`biofoil.singularities`).

At the end of step k the wake panel (strength gamma_w Delta_k = Gamma_{k-1} - Gamma_k)
becomes a point vortex placed at the panel midpoint advanced by the local velocity times dt
(Basu & Hancock 1978, eq. 14 as implemented in public codes); every earlier vortex moves with
the local flow velocity (first-order Euler, as the paper integrates the body). On return the
sum of bound circulation and wake circulation is unchanged (zero from rest).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .geometry import Panels
from .panel import Instant
from .singularities import blob_velocity, panels_velocity, vortex_panel_velocity


@dataclass
class Wake:
    """Free vortices, inertial frame: positions (M, 2) [m], circulations (M,) [m^2/s]
    (counter-clockwise positive) and the unwrapped body-frame angles used for the potential
    (M,) [rad] (NaN until first seen by a solve)."""

    pos: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    gamma: np.ndarray = field(default_factory=lambda: np.zeros(0))
    beta: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def m(self) -> int:
        return len(self.gamma)

    @property
    def circulation(self) -> float:
        return float(self.gamma.sum())


def flow_velocity(panels: Panels, sol: Instant, wake: Wake, core: float,
                  points: np.ndarray) -> np.ndarray:
    """Total velocity (P, 2) at off-body ``points``: source and bound-vortex panels, the wake
    panel and the free vortices (Krasny blobs)."""
    n = panels.n
    u = panels_velocity(panels.nodes, sol.sigma, np.full(n, sol.gamma), points)
    if sol.delta > 0.0 and sol.gamma_w != 0.0:
        a, b = sol.wake_panel
        u += vortex_panel_velocity(a, b, sol.gamma_w, points)
    if wake.m:
        u += blob_velocity(wake.pos, wake.gamma, core, points)
    return u


def shed_and_convect(panels: Panels, sol: Instant, wake: Wake, core: float, dt: float) -> Wake:
    """Convect the free vortices with the local velocity and append the vortex shed from the
    wake panel (returns a new Wake; inputs are not modified)."""
    if sol.delta == 0.0:  # non-lifting: nothing is shed
        if wake.m == 0:
            return wake
        u = flow_velocity(panels, sol, wake, core, wake.pos)
        return Wake(wake.pos + dt * u, wake.gamma.copy(), sol.beta.copy())
    a, b = sol.wake_panel
    mid = 0.5 * (a + b)
    pts = np.vstack([wake.pos, mid[None, :]])
    # the wake panel induces no velocity at its own midpoint (principal value), so it acts on
    # the earlier vortices only
    u = panels_velocity(panels.nodes, sol.sigma, np.full(panels.n, sol.gamma), pts)
    if wake.m:
        u += blob_velocity(wake.pos, wake.gamma, core, pts)
        u[:-1] += vortex_panel_velocity(a, b, sol.gamma_w, wake.pos)
    return Wake(pts + dt * u, np.append(wake.gamma, sol.wake_panel_circulation),
                np.append(sol.beta, np.nan))
