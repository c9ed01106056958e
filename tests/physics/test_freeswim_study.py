"""`biofoil validate impulse freeswim` (issue [fidelity] 1-3, 8) at reduced resolution, the
Richardson estimator against a known sequence, and the energy budget's variables."""

import numpy as np
import pytest

from biofoil.defaults import PAPER
from biofoil.studies.validation.freeswim import RIGID, free_run, freeswim, impulse, richardson


def test_richardson_recovers_order_and_limit():
    """f(h) = 2 + 0.3 h^1.5 at h = 1, 1/2, 1/4: order 1.5, limit 2, error of f(1) 0.3."""
    f = [2 + 0.3 * h**1.5 for h in (1.0, 0.5, 0.25)]
    p, f_inf, err = richardson(*f)
    assert p == pytest.approx(1.5, rel=1e-12)
    assert f_inf == pytest.approx(2.0, rel=1e-12)
    assert err == pytest.approx(0.3, rel=1e-12)
    # oscillating levels: no order
    assert np.isnan(richardson(1.0, 2.0, 1.5)[0])


def test_freeswim_study_gates_hold_at_reduced_resolution():
    res = freeswim(quick=True)
    failed = [c.quantity for c in res.checks if c.gating and not c.passed]
    assert not failed, failed
    # the goals are reported with their measured values, met or not
    goals = [c for c in res.checks if not c.gating]
    assert goals and all(np.isfinite(c.measured) for c in goals)
    assert {"convergence", "impulse", "glide", "core"} <= set(res.tables)


def test_impulse_study_passes_at_reduced_resolution():
    res = impulse(quick=True)
    assert res.passed, [(c.quantity, c.measured) for c in res.checks if not c.passed]


def test_energy_budget_of_a_rigid_and_a_deforming_run():
    """Rigid (tail held from t = 0): no deformation work, exactly; the body's kinetic energy
    is m |U|^2 / 2 + I omega^2 / 2 of the recorded state. Deforming: work is done (the tail's
    swing puts energy into the fluid: positive), and the bound fluid energy is positive."""
    a = free_run(RIGID, 40, t_end=0.2)
    assert np.all(a["work_deformation"] == 0.0)
    m, inertia = PAPER.mass, PAPER.inertia
    ke = 0.5 * m * (a["u"] ** 2 + a["v"] ** 2) + 0.5 * inertia * a["omega"] ** 2
    np.testing.assert_allclose(a["kinetic_energy_body"], ke, rtol=1e-14)
    b = free_run({"times": [0.05, 0.3], "theta_te_deg": [0.0, 20.0], "ramp": "smooth"}, 40,
                 t_end=0.35)
    assert b["work_deformation"][-1] > 0.0
    assert np.all(b["kinetic_energy_fluid"] > 0.0)


def test_deformation_work_does_not_depend_on_the_output_interval():
    """The work is integrated at every step (review: integrating only the recorded steps made
    a linear ramp's work 0.443 J at every = 1 and 0.808 J at every = 7)."""
    from biofoil.config import parse_case
    from biofoil.sim.freeswim import run_free

    def work(every):
        case = parse_case({"schedule": {"times": [0.1, 0.35], "theta_te_deg": [0.0, 20.0]},
                           "solver": {"t_end": 0.4}, "output": {"n_snapshots": 0,
                                                                "every": every}})
        a = run_free(case).arrays()
        return a["time"], a["work_deformation"]

    t1, w1 = work(1)
    t7, w7 = work(7)
    assert not np.isnan(w7).any() and w1[-1] > 0.1
    np.testing.assert_allclose(w7, np.interp(t7, t1, w1), rtol=1e-12, atol=1e-15)
