"""The two unsteady Kutta forms (issue [fidelity] 7): the paper's Eq. 2a leaves a pressure jump
across the trailing edge in the Eq. 5 pressures; the 'pressure' form (Eq. 5's own equal
pressures) leaves none, on both backends, and changes the loads only at the discretisation
level."""

import numpy as np
import pytest

from biofoil.config import parse_case
from biofoil.sim.simulation import run_case


def _plunge(kutta, backend=None, n=40):
    case = parse_case({"body": {"shape": "naca0012", "n_panels": n},
                       "motion": {"kind": "plunge", "amplitude_c": 0.1,
                                  "reduced_frequency": 1.5},
                       "solver": {"dt": 0.0209439510239, "t_end": 4.18879020479,
                                  "kutta": kutta}})
    return run_case(case, backend=backend).arrays()


def test_pressure_kutta_leaves_no_trailing_edge_pressure_jump():
    """Plunge at k = 1.5, h0 = 0.1 c (the paper's Fig. 5 case), 40 panels, two periods: Eq. 2a
    leaves a jump of 0.019 of max |Cp| at the median step (0.38 at the start; measured); the
    pressure form 6e-14 after the first step (the impulsive start, where Eq. 5's dphi/dt is
    an impulse); the lift amplitude moves by 0.12 %."""
    a, b = _plunge("circulation"), _plunge("pressure")
    assert np.median(a["te_pressure_jump"][2:]) > 1e-3
    assert b["te_pressure_jump"][1:].max() < 1e-8
    assert b["kutta_fallback"].sum() == 0
    half = len(a["fy"]) // 2
    amp_a, amp_b = np.ptp(a["fy"][half:]), np.ptp(b["fy"][half:])
    assert amp_b == pytest.approx(amp_a, rel=0.01)


def test_pressure_kutta_compiled_matches_numpy():
    a, b = _plunge("pressure", "numba"), _plunge("pressure", "numpy")
    for k in ("fy", "gamma_bound", "te_pressure_jump"):
        np.testing.assert_allclose(a[k], b[k], rtol=1e-9, atol=1e-11 * np.abs(b[k]).max())
