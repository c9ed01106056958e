"""The solver's invariants and fast versions of the validation cases."""

import numpy as np
import pytest

from biofoil.body.geometry import Panels, naca4
from biofoil.body.kinematics import Pose
from biofoil.config import parse_case
from biofoil.flow.panel import steady_solve
from biofoil.sim.model import UnsteadyFlow
from biofoil.sim.simulation import run_case
from biofoil.studies.validation import cases, references


def _impulsive(alpha_deg, n=40, steps=60, dt=0.02, code="0012"):
    return run_case(parse_case({"body": {"shape": f"naca{code}", "n_panels": n},
                                "motion": {"kind": "impulsive", "alpha_deg": alpha_deg},
                                "solver": {"dt": dt, "t_end": steps * dt, "rho": 1.0}}))


def test_no_penetration_residual_machine_precision():
    rec = _impulsive(5.0)
    a = rec.arrays()
    assert a["residual_normal"].max() < 1e-12
    assert a["residual_kutta"].max() < 1e-10
    assert a["residual_wake"].max() < 1e-10


def test_symmetric_body_zero_incidence_no_lift_no_shedding():
    rec = _impulsive(0.0)
    a = rec.arrays()
    c = rec.coefficients()
    assert np.abs(c["cy"]).max() < 1e-12
    assert np.abs(a["gamma_bound"]).max() < 1e-14
    assert np.abs(a["gamma_wake"]).max() < 1e-14


def test_kelvin_every_step():
    a = _impulsive(5.0).arrays()
    assert np.abs(a["gamma_bound"] + a["gamma_wake"]).max() <= 1e-12 * np.abs(
        a["gamma_bound"]).max()


def test_sign_conventions_positive_incidence():
    """Moving toward -x, nose up: lift toward +y, bound circulation clockwise (negative),
    starting vortex counter-clockwise, lower TE speed above upper while lift builds."""
    flow = UnsteadyFlow(naca4("0012", 60), np.array([0.25, 0.0]), 0.02, 0.02, rho=1.0)
    for k in range(1, 6):
        t = 0.02 * k
        r = flow.solve(t, Pose(-t, 0.0, -np.radians(5.0), -1.0, 0.0, 0.0))
        if k < 5:
            flow.advance(r)
    assert r.fy > 0
    assert r.sol.gamma_bound < 0
    assert r.sol.wake_panel_circulation > 0
    q_rel = r.sol.q - r.v_cp
    q_lower = np.hypot(*q_rel[0])
    q_upper = np.hypot(*q_rel[-1])
    assert q_lower > q_upper
    assert flow.wake.gamma[0] > 0


def test_mirror_symmetry_of_incidence():
    a = _impulsive(4.0, steps=30).coefficients()["cy"]
    b = _impulsive(-4.0, steps=30).coefficients()["cy"]
    np.testing.assert_allclose(a, -b, rtol=1e-9, atol=1e-12)


def test_steady_hess_smith_lift_slope():
    cl = steady_solve(Panels.from_nodes(naca4("0012", 160)), np.radians(5.0)).cl
    ref = references.lift_slope_thick(0.12) * np.sin(np.radians(5.0))
    assert abs(cl / ref - 1) < 0.01


def test_references_reproduce_published_values():
    np.testing.assert_allclose(references.theodorsen([0.5, 1.0, 1.5]),
                               [0.5979 - 0.1507j, 0.5394 - 0.1003j, 0.5210 - 0.0736j],
                               atol=1e-4)
    np.testing.assert_allclose(references.wagner_exact([1, 4, 10, 20]),
                               [0.6006, 0.7580, 0.8750, 0.9366], atol=1e-4)


@pytest.mark.parametrize("fn", [cases.cylinder, cases.theodorsen_case])
def test_quick_validation_cases_pass(fn):
    res = fn(quick=True)
    failed = [c for c in res.checks if c.gating and not c.passed]
    assert not failed, failed


def test_quick_wagner_thin_section():
    res = cases.wagner(quick=True)
    thin = [c for c in res.checks if c.quantity.startswith("NACA 0002")]
    assert thin and all(c.passed for c in thin), thin
    lag = [c for c in res.checks if "thickness lag" in c.quantity]
    assert lag[0].passed, lag


def test_paper_plunge_case_against_theodorsen_and_garrick():
    """The paper's headline validation (Fig. 5, Eq. 8): NACA 0012 plunging at h/c = 0.1
    cos(2 k tau), k = 1.5, here at 80 and 120 panels over 3 periods. Independent references:
    Theodorsen's lift amplitude and phase, Garrick's mean thrust (thin-airfoil theory; the
    12 % thick section with a free wake runs a few percent below it). Measured at this
    resolution: amplitude -5.7 %, phase -2.6 deg, thrust -6.2 %, 80 -> 120 panels 0.9 %."""
    res = cases.run_validation(["plunge"], quick=True)[0]
    by = {c.quantity.split(" 1")[0].split(" 8")[0]: c for c in res.checks}
    amp, phase = by["lift amplitude"], by["lift phase"]
    thrust, conv = by["mean thrust"], by["lift amplitude change"]
    assert abs(amp.deviation) < 0.08          # relative to Theodorsen
    assert abs(phase.deviation) < 5.0         # deg
    assert abs(thrust.deviation) < 0.15       # relative to Garrick
    assert abs(conv.deviation) < 0.02         # converged in panels
    assert res.passed
