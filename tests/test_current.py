"""Uniform currents (issue [flow] part 1, sim.water): Galilean invariance of prescribed and
free runs, an accelerating stream past a fixed cylinder (Froude-Krylov plus added mass), a
neutrally buoyant vehicle keeping pace with accelerating water, bad input (navigation in a
current: tests/test_nav_current.py)."""

import numpy as np
import pytest

from biofoil.config import parse_case
from biofoil.sim.freeswim import run_free
from biofoil.sim.simulation import run_case
from biofoil.sim.water import Current
from conftest import invoke

C = np.array([0.3, 0.0])


def _plunge(speed, flow=None):
    d = {"body": {"shape": "naca0012", "n_panels": 30},
         "motion": {"kind": "plunge", "speed": speed, "amplitude_c": 0.1,
                    "reduced_frequency": 1.0 / speed},       # the same omega = 2 rad/s
         "solver": {"dt": 0.02, "t_end": 0.6, "u_ref": 1.0},
         "flow": {"vortices": [[-0.6, 0.4, 0.2]]}}
    if flow:
        d["flow"].update(flow)
    return run_case(parse_case(d)).arrays()


def _rel(a, b):
    return float(np.abs(a - b).max() / max(float(np.abs(b).max()), 1e-300))


def test_current_velocity_displacement_exact():
    cur = Current([1.0, 3.0], [[0.0, 0.0], [2.0, -1.0]])
    assert np.allclose(cur.velocity(0.5), 0.0) and np.allclose(cur.velocity(5.0), [2, -1])
    assert np.allclose(cur.acceleration(2.0), [1.0, -0.5]) and not cur.acceleration(4).any()
    # X(t) = int_0^t C: 0 until 1 s, then (t - 1)^2 / 2 (1, -1/2), then linear
    assert np.allclose(cur.displacement(2.0), [0.5, -0.25])
    assert np.allclose(cur.displacement(4.0), [2.0 + 2.0, -1.0 - 1.0])
    assert np.array_equal(Current.steady_at(0.3, -0.1).displacement(2.0), [0.6, -0.2])


def test_steady_current_prescribed_is_still_water_shifted():
    still = _plunge(1.0)
    moving = _plunge(1.0 - C[0], {"current": list(C)})   # 0.3 m/s less over the ground
    t = still["time"]
    assert _rel(moving["x"], still["x"] + C[0] * t) < 1e-9
    assert _rel(moving["u"], still["u"] + C[0]) < 1e-9
    assert _rel(moving["panel_x"], still["panel_x"] + C[0] * t[:, None]) < 1e-9
    assert _rel(moving["ambient_x"], still["ambient_x"] + C[0] * t[:, None]) < 1e-9
    for k in ("y", "v", "fx", "fy", "moment", "cp", "panel_y", "ambient_y"):
        assert _rel(moving[k], still[k]) < 1e-9, k


def _swim(flow=None):
    d = {"body": {"n_panels": 30},
         "gait": {"kind": "tail-beat", "frequency_hz": 1.5, "amplitude_deg": 15},
         "drag": {"model": "ittc57"}, "initial": {"speed": 0.5},
         "solver": {"t_end": 0.4}, "output": {"n_snapshots": 2}}
    if flow:
        d["flow"] = flow
    return run_free(parse_case(d))


def test_steady_current_free_swimmer_is_still_water_shifted():
    cv = np.array([0.2, -0.1])
    a, b = _swim(), _swim({"current": list(cv)})
    A, B = a.arrays(), b.arrays()
    t = A["time"]
    for k, s in (("x", cv[0] * t), ("y", cv[1] * t), ("te_x", cv[0] * t), ("u", cv[0]),
                 ("v", cv[1]), ("panel_x", cv[0] * t[:, None])):
        assert _rel(B[k], A[k] + s) < 1e-9, k
    for k in ("fx", "fy", "moment", "cp", "drag_x", "impulse_x", "theta"):
        assert _rel(B[k], A[k]) < 1e-9, k        # drag on the velocity relative to the water
    (ta, oa, wa), (tb, ob, wb) = a.snapshots[-1], b.snapshots[-1]
    assert ta == tb and _rel(ob, oa + cv * ta) < 1e-9
    assert _rel(wb[:, :2], wa[:, :2] + cv * ta) < 1e-9


def test_accelerating_stream_past_a_fixed_cylinder():
    """F = (rho pi a^2 + m_a) dC/dt = 2 rho pi a^2 dC/dt (Froude-Krylov + added mass)."""
    acc, r = np.array([0.5, 0.2]), 0.5
    for loads in ("pressure", "impulse"):
        case = parse_case({"body": {"shape": "cylinder", "n_panels": 80, "chord": 2 * r},
                           "motion": {"kind": "fixed"},
                           "solver": {"dt": 0.02, "t_end": 0.3, "u_ref": 1.0, "rho": 1.0,
                                      "loads": loads},
                           "flow": {"current_times": [0.0, 10.0],
                                    "current_values": [[0.0, 0.0], list(10 * acc)]}})
        a = run_case(case).arrays()
        f = np.column_stack([a["fx"], a["fy"]])[5:]
        ref = 2 * np.pi * r**2 * acc
        assert np.abs(f / ref - 1).max() < 1e-3, loads      # measured -5.2e-4 at 80 panels
        assert np.allclose(a["x"], 0.0) and np.allclose(a["u"], 0.0)   # it stays put


def test_neutral_vehicle_keeps_pace_with_accelerating_water():
    acc = np.array([0.4, 0.0])
    rec = run_free(parse_case({"body": {"n_panels": 30}, "initial": {"speed": 0.0},
                               "solver": {"t_end": 0.2}, "output": {"n_snapshots": 0},
                               "flow": {"current_times": [0.0, 10.0],
                                        "current_values": [[0.0, 0.0], list(10 * acc)]}}))
    a = rec.arrays()
    rel = np.column_stack([a["u"], a["v"]]) - np.outer(a["time"], acc)
    assert np.abs(rel).max() < 1e-12
    assert np.allclose(a["x"], 0.5 * acc[0] * a["time"] ** 2 + a["x"][0] - 0.5 * acc[0]
                       * a["time"][0] ** 2, rtol=0, atol=1e-12)


BAD = [({"current": [1.0]}, "flow.current"),
       ({"current": [1.0, 0.0, 2.0]}, "flow.current"),
       ({"current_times": [0.0, 1.0], "current_values": [[0.0, 0.0]]}, "flow.current_values"),
       ({"current_times": [0.0, 1.0], "current_values": [[0.0, 0.0], [1.0]]},
        "flow.current_values"),
       ({"current_times": [0.0, 0.0], "current_values": [[0.0, 0.0], [1.0, 0.0]]},
        "flow.current_times"),
       ({"current_times": [0.0, 1.0]}, "current_times"),
       ({"current": [0.1, 0.0], "current_times": [0.0], "current_values": [[0.0, 0.0]]},
        "current")]


@pytest.mark.parametrize("flow,key", BAD)
def test_bad_current_exit_2_one_line(tmp_path, flow, key):
    import json

    text = ("[body]\nshape = \"cylinder\"\nn_panels = 20\n[motion]\nkind = \"fixed\"\n"
            "[solver]\nu_ref = 1.0\nt_end = 0.04\n[flow]\n"
            + "".join(f"{k} = {json.dumps(v)}\n" for k, v in flow.items()))
    f = tmp_path / "case.toml"
    f.write_text(text)
    code, _, err = invoke("run", f, "-o", tmp_path / "out.nc")
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and key in lines[0], err
