"""Independent references: exact solutions and classical theories (no solver code here).

* Theodorsen function C(k) = H1(2)(k) / (H1(2)(k) + i H0(2)(k))  (Theodorsen, NACA Rep. 496,
  1935).
* Plunge h_up = h0 e^{i w t}:  C_L = pi (h0 / b) [k^2 - 2 i k C(k)] e^{i w t}  (b = c / 2).
* Garrick (NACA Rep. 567, 1936), pure plunge: mean thrust C_T = pi (w h0 / U)^2 (F^2 + G^2).
* Wagner function, exact: phi(s) = (2 / pi) int_0^inf F(k) / k sin(k s) dk (Bisplinghoff,
  Ashley & Halfman, *Aeroelasticity*, 1955, eq. 5-317), s in semichords; R.T. Jones'
  approximation 1 - 0.165 e^{-0.0455 s} - 0.335 e^{-0.3 s}.
* Cylinder of radius a translating with speed U(t) in fluid at rest, beta from the direction
  of motion (Milne-Thomson; the paper's Eq. 7 in consistent form):
  Cp = (U / U_ref)^2 (1 - 4 sin^2 beta) + 2 a Udot cos(beta) / U_ref^2.
* Thickness-corrected lift slope of a symmetric section: 2 pi (1 + 0.77 t/c) (per rad).
"""

from __future__ import annotations

import numpy as np
from scipy import integrate, special


def theodorsen(k):
    """Theodorsen's function C(k) (k > 0, semichord-based)."""
    k = np.asarray(k, dtype=float)
    h1 = special.hankel2(1, k)
    h0 = special.hankel2(0, k)
    return h1 / (h1 + 1j * h0)


def plunge_lift(k: float, h0_over_b: float) -> complex:
    """Complex lift-coefficient amplitude for h_up = h0 cos(w t) = Re(h0 e^{iwt})."""
    return complex(np.pi * h0_over_b * (k**2 - 2j * k * theodorsen(k)))


def garrick_thrust_plunge(k: float, h0_over_b: float) -> float:
    """Garrick's mean thrust coefficient (per 1/2 rho U^2 c) for pure plunge."""
    c = theodorsen(k)
    return float(np.pi * (k * h0_over_b) ** 2 * (c.real**2 + c.imag**2))


def wagner_jones(s):
    """R.T. Jones' approximation of the Wagner function (s in semichords)."""
    s = np.asarray(s, dtype=float)
    return 1.0 - 0.165 * np.exp(-0.0455 * s) - 0.335 * np.exp(-0.3 * s)


def wagner_exact(s):
    """Exact Wagner function by the Fourier-sine integral of F(k)/k (QUADPACK QAWF)."""
    s_arr = np.atleast_1d(np.asarray(s, dtype=float))
    out = np.empty_like(s_arr)

    def f(k):
        return (theodorsen(k).real - 0.5) / k if k > 0 else 0.0

    for i, sv in enumerate(s_arr):
        # F = 1/2 + (F - 1/2): the constant part integrates to (2/pi)(1/2)(pi/2) = 1/2
        val, _ = integrate.quad(f, 0.0, np.inf, weight="sin", wvar=sv, limlst=200)
        out[i] = 0.5 + 2.0 / np.pi * val
    return out if np.ndim(s) else float(out[0])


def cylinder_cp(beta, speed, accel, radius, u_ref):
    """Exact Cp on a circular cylinder moving at ``speed`` (>0) with ``accel`` = d speed / dt."""
    beta = np.asarray(beta, dtype=float)
    return ((speed / u_ref) ** 2 * (1.0 - 4.0 * np.sin(beta) ** 2)
            + 2.0 * radius * accel * np.cos(beta) / u_ref**2)


def lift_slope_thick(t_over_c: float) -> float:
    """Inviscid lift slope of a symmetric section, per radian: 2 pi (1 + 0.77 t/c)."""
    return 2.0 * np.pi * (1.0 + 0.77 * t_over_c)


def harmonic_fit(t: np.ndarray, y: np.ndarray, omega: float) -> tuple[float, complex]:
    """Least-squares fit y ~ a0 + Re(A e^{i w t}); returns (a0, A)."""
    M = np.column_stack([np.ones_like(t), np.cos(omega * t), np.sin(omega * t)])
    a0, ac, as_ = np.linalg.lstsq(M, y, rcond=None)[0]
    return float(a0), complex(ac, -as_)
