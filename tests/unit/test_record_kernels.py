"""The recorders' compiled surface integrals (flow.loads.surface_integrals) against their NumPy
formulas (sim.record, backend="numpy") on instants of a deforming free run (it yaws as the
tail deflects)."""

import numpy as np
import pytest

from biofoil.config import parse_case
from biofoil.sim import record
from biofoil.sim.freeswim import run_free


@pytest.fixture(scope="module")
def instants():
    got = []
    orig = record.WorkRecorder.record

    def keep(self, out):
        got.append(out.instant)
        return orig(self, out)

    record.WorkRecorder.record = keep
    try:
        run_free(parse_case({"schedule": {"times": [0.01, 0.06], "theta_te_deg": [0.0, 10.0]},
                             "initial": {"speed": 1.0},
                             "solver": {"t_end": 0.07}, "output": {"n_snapshots": 0}}))
    finally:
        record.WorkRecorder.record = orig
    return got[::4]


def test_compiled_integrals_match_the_numpy_formulas(instants):
    assert len(instants) >= 5
    for r in instants:
        for fn, args in ((record.surface_power, (1000.0, 1.3)),
                         (record.bound_kinetic_energy, (1000.0, 0.7)),
                         (record.deformation_power, (1000.0, 0.7, 1.3))):
            want = fn(r, *args, backend="numpy")
            got = fn(r, *args)
            assert got == pytest.approx(want, rel=1e-12, abs=1e-12 * abs(want) + 1e-300)


def test_deformation_power_is_zero_for_a_rigid_surface(instants):
    """With the control points moving rigidly the deformation power vanishes (a check that
    the compiled rigid-motion velocity is the right one, not only equal to the reference)."""
    import dataclasses

    r = instants[len(instants) // 2]   # mid-ramp: the tail is moving
    p = r.pose
    rel = r.panels.mid - np.array([p.x, p.y])
    rigid = np.column_stack([p.u - p.omega * rel[:, 1], p.v + p.omega * rel[:, 0]])
    rr = dataclasses.replace(r, v_cp=rigid)
    scale = abs(record.surface_power(rr, 1000.0, 1.0))
    assert abs(record.deformation_power(rr, 1000.0, 1.0, 1.0)) <= 1e-12 * scale
    assert abs(record.deformation_power(r, 1000.0, 1.0, 1.0)) > 1e-6 * scale


def test_numpy_backend_runs_the_numpy_formulas(monkeypatch):
    """A run on the NumPy reference never calls the compiled integrals, and records the same
    power and energy histories to round-off as the compiled run."""
    case = parse_case({"schedule": {"times": [0.0025, 0.02], "theta_te_deg": [0.0, 3.0]},
                       "solver": {"t_end": 0.02}, "output": {"n_snapshots": 0}})
    fast = run_free(case).arrays()

    def refuse(*a):
        raise AssertionError("compiled surface integrals called on the NumPy backend")

    monkeypatch.setattr(record, "surface_integrals", refuse)
    ref = run_free(case, backend="numpy").arrays()
    for k in ("power", "kinetic_energy_fluid", "work_deformation"):
        np.testing.assert_allclose(fast[k], ref[k], rtol=1e-8, atol=1e-10)
