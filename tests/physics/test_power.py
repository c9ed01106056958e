"""NetCDF power (issue [swim] 3): the surface's rate of work against Garrick's heave power and
efficiency, and its identity with the rigid-body work for a rigid body."""

import numpy as np
import pytest

from biofoil.studies.validation.references import theodorsen
from biofoil.studies.validation.swim import heave_power, swim


def test_heave_power_and_efficiency_against_garrick():
    """k = 1.5, h0 = 0.1 c, 40 panels, 3 periods: input power +1.2 % and efficiency -5.3 % of
    Garrick's
    (measured; within 10 %)."""
    r = heave_power(40, ncyc=3)
    C = theodorsen(1.5)
    F, G = C.real, C.imag
    assert r["cp_input"] == pytest.approx(np.pi * 0.3**2 * F, rel=0.10)
    assert r["efficiency"] == pytest.approx((F * F + G * G) / F, rel=0.10)
    assert 0 < r["surface_power"] < r["cp_input"]  # the thrust's work is the difference


def test_swim_validation_passes_quick():
    res = swim(quick=True)
    assert res.passed, [(c.quantity, c.measured) for c in res.checks]
