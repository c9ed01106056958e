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


def test_pressure_kutta_with_unequal_trailing_edge_velocities():
    """Pitching about the quarter chord (the two trailing-edge control points move at
    different speeds, so the |V_0|^2 - |V_N-1|^2 term matters; review: with its sign flipped
    the jump is 4e-4): no jump left."""
    case = parse_case({"body": {"shape": "naca0012", "n_panels": 40},
                       "motion": {"kind": "pitch", "amplitude_deg": 5.0,
                                  "reduced_frequency": 1.0},
                       "solver": {"dt": 0.02, "t_end": 3.0, "kutta": "pressure"}})
    a = run_case(case).arrays()
    assert a["te_pressure_jump"][1:].max() < 1e-9


def test_pressure_kutta_falls_back_to_eq_2a_where_it_has_no_root():
    """The example schedule's -120 deg/s linear reversal at 80 panels: one step (at the knot)
    without a real root of the pressure form, solved by Eq. 2a and counted; no jump
    elsewhere."""
    from biofoil.sim.freeswim import run_free

    case = parse_case({"schedule": {"times": [0.25, 0.5, 0.75, 1.0],
                                    "theta_te_deg": [0.0, 10.0, 20.0, -10.0]},
                       "body": {"n_panels": 80},
                       "solver": {"t_end": 0.8, "kutta": "pressure", "amalgamate_far_c": 0.0},
                       "output": {"n_snapshots": 0}})
    a = run_free(case).arrays()
    fb = np.flatnonzero(a["kutta_fallback"])
    assert len(fb) == 1 and a["time"][fb[0]] == pytest.approx(0.75, abs=0.003)  # the knot
    others = np.delete(a["te_pressure_jump"][1:], fb - 1)
    assert others.max() < 1e-9
