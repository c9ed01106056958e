"""Exact potential flow about Joukowski and Karman-Trefftz sections from their conformal maps:
the reference for the fluid-impulse diagnostic at a sharp trailing edge (issue [fidelity] 1).

Independent of the panel method. The section is the image of the circle |zeta' - mu| = R,
R = |c - mu|, under the Karman-Trefftz map (Milne-Thomson, *Theoretical Aerodynamics*,
4th ed., 1958, section 6.5)

    z = n c [(zeta' + c)^n + (zeta' - c)^n] / [(zeta' + c)^n - (zeta' - c)^n],
    n = 2 - tau / pi,

tau the trailing-edge angle (n = 2: the Joukowski map z = zeta' + c^2 / zeta', a cusp). The
circle passes through the critical point zeta' = c (the trailing edge) and encloses -c, so the
principal power of r = (zeta' - c) / (zeta' + c) is continuous outside it and z ~ zeta' at
infinity. On zeta' = mu + R exp(i theta) the flow of a body translating with velocity U and
turning at Omega about the origin in still fluid has the stream function
psi = U_x y - U_y x - Omega |z|^2 / 2 on the boundary (Lamb, *Hydrodynamics*, 1932, art. 71);
the decaying complex potential w = sum_{k>=1} b_k zeta^-k follows from the Fourier series of
psi on the circle (b_k = 2 i psi_-k), and the fluid impulse is Lamb's -rho (closed integral of
phi n ds) (art. 119) = i rho (closed integral of phi dz) counter-clockwise, by the periodic
trapezoid rule (spectral for the Joukowski map, O(M^-(n+1)) for Karman-Trefftz).
A pure circulation Gamma (w = -i Gamma log(zeta) / 2 pi) has the impulse of a point vortex
Gamma at the conformal centre z_c = (1 / 2 pi) (closed integral of z d theta) (the vortex
sheet u_t ds = Gamma d theta / 2 pi).

Checked against the ellipse (mu = 0: semi-axes R +- c^2 / R, m_11 = rho pi b^2,
m_22 = rho pi a^2, Lamb art. 72) in tests/physics/test_impulse.py.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Section:
    """A Karman-Trefftz section: critical point c [m], circle centre mu (complex) [m], trailing
    edge angle tau [deg] (0: Joukowski)."""

    c: float
    mu: complex
    tau_deg: float = 0.0
    circle_radius: float | None = None  # None: |c - mu| (through the critical point)

    @property
    def n(self) -> float:
        return 2.0 - np.radians(self.tau_deg) / np.pi

    @property
    def radius(self) -> float:
        return abs(self.c - self.mu) if self.circle_radius is None else self.circle_radius

    def _theta_te(self) -> float:
        return float(np.angle(self.c - self.mu))

    def _circle(self, theta):
        return self.mu + self.radius * np.exp(1j * theta)

    def _map(self, zp):
        """(z, dz/dzeta') at points zeta'."""
        c, n = self.c, self.n
        r = (zp - c) / (zp + c)
        with np.errstate(divide="ignore", invalid="ignore"):  # r = 0 at the trailing edge
            lr = np.log(r)  # principal branch: continuous outside the circle
            rn = np.where(r == 0, 0.0, np.exp(n * lr))
            dz_dr = 2.0 * n * n * c * np.where(r == 0, 0.0, np.exp((n - 1.0) * lr))
        z = n * c * (1.0 + rn) / (1.0 - rn)
        dz_dr = dz_dr / (1.0 - rn) ** 2
        return z, dz_dr * 2.0 * c / (zp + c) ** 2

    def grid(self, m: int):
        """M points on the circle, half a step off the trailing edge: (theta, z, dz/dtheta)."""
        theta = self._theta_te() + 2.0 * np.pi * (np.arange(m) + 0.5) / m
        zp = self._circle(theta)
        z, dz = self._map(zp)
        return theta, z, dz * 1j * self.radius * np.exp(1j * theta)

    def contour(self, n_panels: int, chord: float = 1.0) -> np.ndarray:
        """``n_panels + 1`` nodes, clockwise from the trailing edge (biofoil's convention),
        uniform in the circle angle (so clustered at both edges), scaled and placed so that
        the trailing edge is at (chord, 0) and the leading edge (minimum x) at x = 0
        (:meth:`frame` gives the transform)."""
        s, shift = self.frame(chord)
        theta = self._theta_te() - 2.0 * np.pi * np.arange(n_panels + 1) / n_panels
        z, _ = self._map(self._circle(theta))
        if self.circle_radius is None:
            z[0] = z[-1] = self.n * self.c  # r = 0: the trailing edge
        w = s * z + shift
        return np.column_stack([w.real, w.imag])

    def frame(self, chord: float = 1.0) -> tuple[float, complex]:
        """(scale, shift) taking map coordinates to the body frame of :meth:`contour`."""
        _, z, _ = self.grid(1 << 16)
        z_te = float(z.real.max()) if self.circle_radius is not None else self.n * self.c
        x_le = float(z.real.min())
        s = chord / (z_te - x_le)
        return s, -s * x_le + 0j

    def _coefficients(self, u, omega, chord, m):
        """Laurent coefficients b_1.. of the translation-rotation potential, and the body-frame
        z, dz/dtheta on the grid."""
        s, shift = self.frame(chord)
        _, z, dz = self.grid(m)
        z, dz = s * z + shift, s * dz
        psi = u[0] * z.imag - u[1] * z.real - 0.5 * omega * np.abs(z) ** 2
        c = np.fft.fft(psi) / m  # psi_k e^{i k theta0} with theta_j = theta0 + 2 pi j / m
        theta0 = self._theta_te() + np.pi / m
        k = np.arange(1, m // 2)
        return 2j * c[m - k] * np.exp(1j * k * theta0), z, dz  # psi_-k = c[m-k] e^{i k theta0}

    def impulse(self, u, omega: float = 0.0, gamma: float = 0.0, rho: float = 1.0,
                chord: float = 1.0, m: int = 1 << 15) -> np.ndarray:
        """Exact fluid impulse (2,) [kg m/s per m] of the section in :meth:`contour`'s frame,
        translating with ``u`` (2,) [m/s], turning at ``omega`` [rad/s] about the frame's
        origin, with circulation ``gamma`` [m^2/s] (counter-clockwise) about it."""
        b, z, dz = self._coefficients(u, omega, chord, m)
        theta0 = self._theta_te() + np.pi / m
        zeta = np.exp(1j * (theta0 + 2.0 * np.pi * np.arange(m) / m))
        w = np.polynomial.polynomial.polyval(1.0 / zeta, np.concatenate([[0.0], b]))
        phi = w.real
        imp = 1j * rho * np.sum(phi * dz) * (2.0 * np.pi / m)
        imp += rho * gamma * (-1j) * np.mean(z)  # Gamma (y_c, -x_c)
        return np.array([imp.real, imp.imag])

    def kutta_circulation(self, u, omega: float = 0.0, chord: float = 1.0,
                          m: int = 1 << 15) -> float:
        """The circulation [m^2/s] (counter-clockwise) that makes the velocity finite at the
        trailing edge of the moving section: dw/dzeta = 0 at the critical point, with
        w = sum b_k zeta^-k - i Gamma log(zeta) / 2 pi (Milne-Thomson 7.2)."""
        b, _, _ = self._coefficients(u, omega, chord, m)
        zeta_te = np.exp(1j * self._theta_te())
        k = np.arange(1, len(b) + 1)
        g = 2j * np.pi * np.sum(k * b * zeta_te ** (-k))
        return float(g.real)

    def area(self, chord: float = 1.0) -> float:
        s, shift = self.frame(chord)
        _, z, dz = self.grid(1 << 14)
        return float(0.5 * np.sum((np.conj(z) * dz).imag) * (2.0 * np.pi / len(z))) * s * s


def joukowski(thickness: float, c: float = 1.0) -> Section:
    """The symmetric Joukowski section of about ``thickness`` (t / chord) with critical
    point c: circle centre -eps c, eps = thickness / 1.299 (Milne-Thomson 6.3)."""
    return Section(c, complex(-thickness / 1.299 * c, 0.0), 0.0)


def karman_trefftz(thickness: float, tau_deg: float, c: float = 1.0) -> Section:
    """The symmetric Karman-Trefftz section with trailing-edge angle ``tau_deg`` and maximum
    thickness ``thickness`` (t / chord, measured on its contour; secant on the circle offset)."""
    def t_of(eps):
        xy = Section(c, complex(-eps * c, 0.0), tau_deg).contour(2000)
        return float(np.ptp(xy[:, 1])) - thickness
    e0, e1 = 0.5 * thickness, thickness
    f0, f1 = t_of(e0), t_of(e1)
    for _ in range(30):
        if abs(f1) < 1e-12:
            break
        e0, e1, f0 = e1, e1 - f1 * (e1 - e0) / (f1 - f0), f1
        f1 = t_of(e1)
    return Section(c, complex(-e1 * c, 0.0), tau_deg)
