"""The fused compiled step (flow/fused.py, sim.model.UnsteadyFlow.fused_applies) gives the
phase-by-phase compiled path's results bit for bit over whole runs, falls back to it where it
hands an instant back, and stays within the backends' agreement of the NumPy reference."""

import numpy as np
import pytest

from biofoil.config import parse_case
from biofoil.flow import fused
from biofoil.sim import model
from biofoil.sim.freeswim import run_free
from biofoil.sim.simulation import make_flow, run_case

# a paper training case, shortened: straight, then the tail deflects every step
TRAINING = {"schedule": {"times": [0.05, 0.15, 0.25, 0.35], "theta_te_deg": [0.0, 20, 0, 15]},
            "solver": {"t_end": 0.45}, "output": {"n_snapshots": 2}}
PLUNGE = {"body": {"shape": "naca0012", "n_panels": 24, "chord": 1.0},
          "motion": {"kind": "plunge", "speed": 1.0, "amplitude_c": 0.1,
                     "reduced_frequency": 1.5},
          "solver": {"dt": 0.02, "t_end": 0.6}}


def _case(base, **solver):
    d = {k: dict(v) for k, v in base.items()}
    d["solver"].update(solver)
    return parse_case(d)


def _free(case, monkeypatch, fused_on, backend="numba"):
    monkeypatch.setattr(model, "FUSED", fused_on)
    rec = run_free(case, backend=backend)
    return rec.arrays(), rec.final_wake, rec


def _same(a, b):
    bad = [k for k in a if not np.array_equal(a[k], b[k], equal_nan=True)]
    assert not bad, bad


@pytest.mark.parametrize("solver", [{}, {"kutta": "pressure"},
                                    {"loads": "pressure", "amalgamate_far_c": 0.0}],
                         ids=["paper", "kutta-pressure", "pressure-loads-direct"])
def test_fused_free_run_is_the_phase_path_bit_for_bit(solver, monkeypatch):
    case = _case(TRAINING, **solver)
    a, wa, ra = _free(case, monkeypatch, False)
    b, wb, rb = _free(case, monkeypatch, True)
    _same(a, b)
    assert np.array_equal(wa, wb)
    assert ra.vortices_merged == rb.vortices_merged and ra.vortices_moved == rb.vortices_moved
    assert len(ra.snapshots) == len(rb.snapshots) == 2
    for sa, sb in zip(ra.snapshots, rb.snapshots, strict=True):
        assert all(np.array_equal(x, y) for x, y in zip(sa, sb, strict=True))


def test_fused_free_run_agrees_with_the_numpy_reference(monkeypatch):
    a, wa, _ = _free(_case(TRAINING), monkeypatch, True)
    b, wb, _ = _free(_case(TRAINING), monkeypatch, True, backend="numpy")
    for k in ("x", "y", "theta", "u", "v", "fx", "fy", "moment", "gamma_bound"):
        assert np.abs(a[k] - b[k]).max() <= 1e-8 * max(np.abs(b[k]).max(), 1e-12), k
    assert wa.shape == wb.shape


def test_fused_prescribed_run_is_the_phase_path_bit_for_bit(monkeypatch):
    monkeypatch.setattr(model, "FUSED", False)
    a = run_case(parse_case(PLUNGE)).arrays()
    monkeypatch.setattr(model, "FUSED", True)
    b = run_case(parse_case(PLUNGE)).arrays()
    _same(a, b)


def test_instants_handed_back_run_the_phases(monkeypatch):
    """Every other instant handed back (as a vortex inside the body or an unconverged
    iteration would): the run is still the phase path's, bit for bit."""
    real = fused.instant
    calls = {"n": 0, "back": 0}

    def flaky(*args):
        calls["n"] += 1
        if calls["n"] % 2:
            calls["back"] += 1
            return (fused.VORTEX_INSIDE,) + real(*args)[1:]
        return real(*args)

    case = _case(TRAINING)
    a, wa, _ = _free(case, monkeypatch, False)
    monkeypatch.setattr(fused, "instant", flaky)
    b, wb, _ = _free(case, monkeypatch, True)
    assert calls["back"] > 10
    _same(a, b)
    assert np.array_equal(wa, wb)


def test_the_rule(monkeypatch):
    monkeypatch.setattr(model, "FUSED", True)
    assert make_flow(parse_case(PLUNGE), backend="numba").fused_applies()
    assert not make_flow(parse_case(PLUNGE), backend="numpy").fused_applies()
    cyl = parse_case({**PLUNGE, "body": {"shape": "cylinder", "n_panels": 24}})
    assert not make_flow(cyl, backend="numba").fused_applies()
    flow = make_flow(parse_case(PLUNGE), backend="numba")
    flow.add_ambient(np.array([[5.0, 1.0, 0.1]]))
    assert not flow.fused_applies()
    monkeypatch.setattr(model, "FUSED", False)
    assert not make_flow(parse_case(PLUNGE), backend="numba").fused_applies()
    flow = model.UnsteadyFlow(make_flow(parse_case(PLUNGE))._contour, np.zeros(2), 0.02, 0.02,
                              fused=True)
    assert flow.fused_applies()


def test_any_inside():
    square = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]])
    assert fused.any_inside(np.array([[2.0, 2.0], [0.5, 0.5]]), square)
    assert not fused.any_inside(np.array([[2.0, 2.0], [0.5, 1.5]]), square)
    assert not fused.any_inside(np.zeros((0, 2)), square)


def _solve_by_columns(A, B):
    """Gaussian elimination with partial pivoting in plain Python floats, the back
    substitution a sum per column (dense_solve before its row-wise loop)."""
    M, X = A.tolist(), B.tolist()
    n, m = len(M), len(X[0])
    for k in range(n):
        p = max(range(k, n), key=lambda i: (abs(M[i][k]), -i))
        M[k], M[p] = M[p], M[k]
        X[k], X[p] = X[p], X[k]
        inv = 1.0 / M[k][k]
        for i in range(k + 1, n):
            f = M[i][k] * inv
            if f != 0.0:
                for j in range(k + 1, n):
                    M[i][j] -= f * M[k][j]
                for j in range(m):
                    X[i][j] -= f * X[k][j]
    for k in range(n - 1, -1, -1):
        inv = 1.0 / M[k][k]
        for j in range(m):
            s = X[k][j]
            for i in range(k + 1, n):
                s -= M[k][i] * X[i][j]
            X[k][j] = s * inv
    return np.array(X)


def test_compiled_panels_and_dense_solve_bit_for_bit():
    """bodymatrix.panels_of is Panels.from_nodes, and dense_solve's row-wise back
    substitution gives the column-wise sums' values (the same operations in the same
    order)."""
    from biofoil.body.geometry import Panels
    from biofoil.body.vehicle import VertebraBody
    from biofoil.flow.bodymatrix import body_matrices, dense_solve, panels_of

    vb = VertebraBody(n_panels=24)
    for th in np.radians([0.0, 7.0, -18.0]):
        c = vb.contour(th)
        a, b = Panels.from_nodes(c), panels_of(c)
        for f in ("nodes", "mid", "tangent", "normal", "length"):
            assert np.array_equal(getattr(a, f), getattr(b, f)), f
        m = body_matrices(b)
        for A, B in ((m.An, np.eye(24)), (m.G, m.S[:, :3].copy())):
            assert np.array_equal(dense_solve(A, B), _solve_by_columns(A, B))


def test_vectorised_blob_sums_are_wakepanels_bit_for_bit():
    """The blob sums turned round so that they vectorise (wakepanel.blob_sums, which the
    control-point velocities and the surface potential use, fused or phase by phase) give
    singularities.blob_sum's values point by point, bit for bit."""
    from biofoil.flow import wakepanel
    from biofoil.flow.singularities import blob_sum

    rng = np.random.default_rng(7)
    pts = rng.normal(size=(41, 2))
    for m in (0, 1, 37, 300):
        sx, sy = 1.0 + rng.normal(size=m), rng.normal(size=m)
        sg = 0.01 * rng.normal(size=m)
        U, V = wakepanel.blob_sums(pts[:, 0].copy(), pts[:, 1].copy(), sx, sy, sg, 1e-4)
        ref = np.array([blob_sum(x, y, sx, sy, sg, 1e-4) for x, y in pts])
        assert np.array_equal(U, ref[:, 0]) and np.array_equal(V, ref[:, 1])


def test_fused_with_a_current_sensors_and_a_field_grid(monkeypatch):
    """The special paths around the flow (a [flow] current, the lateral line, a field grid)
    see the same instants fused or phase by phase."""
    d = {k: dict(v) for k, v in TRAINING.items()}
    d["solver"]["t_end"] = 0.2
    d["flow"] = {"current": [0.2, 0.1]}
    d["sensors"] = {"stations_c": [0.3, 0.7]}
    d["output"] = {"snapshot_times": [0.1], "field_grid": {"x": [-0.6, 0.6], "y": [-0.3, 0.3],
                                                           "nx": 5, "ny": 4}}
    case = parse_case(d)
    a, wa, ra = _free(case, monkeypatch, False)
    real, calls = fused.instant, []
    monkeypatch.setattr(fused, "instant", lambda *args: calls.append(1) or real(*args))
    b, wb, rb = _free(case, monkeypatch, True)
    assert len(calls) == len(b["time"])  # every instant fused
    _same(a, b)
    assert np.array_equal(wa, wb) and len(ra.fields) == len(rb.fields) == 1
    assert all(np.array_equal(x, y) for x, y in zip(ra.fields[0], rb.fields[0], strict=True))
    assert np.asarray(a["sensor_p"]).size
