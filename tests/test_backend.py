"""The backend is chosen once (``backend=`` or BIOFOIL_BACKEND) and recorded in every output."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from biofoil.config import parse_case
from biofoil.flow.singularities import BackendError, resolve_backend
from biofoil.io import record_dataset, summary
from biofoil.sim.freeswim import run_free
from biofoil.sim.simulation import run_case

PLUNGE = {"body": {"shape": "naca0012", "n_panels": 24, "chord": 1.0},
          "motion": {"kind": "plunge", "speed": 1.0, "amplitude_c": 0.1,
                     "reduced_frequency": 1.5},
          "solver": {"dt": 0.02, "t_end": 0.2}}


def test_resolve_backend(monkeypatch):
    monkeypatch.delenv("BIOFOIL_BACKEND", raising=False)
    assert resolve_backend() == "numba"
    monkeypatch.setenv("BIOFOIL_BACKEND", "NumPy ")
    assert resolve_backend() == "numpy"
    assert resolve_backend("numba") == "numba"      # the argument wins over the variable
    with pytest.raises(BackendError, match="backend: 'fortran'"):
        resolve_backend("fortran")
    monkeypatch.setenv("BIOFOIL_BACKEND", "cuda")
    with pytest.raises(BackendError, match="BIOFOIL_BACKEND: 'cuda'"):
        resolve_backend()


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_backend_recorded_in_record_summary_and_netcdf(backend):
    case = parse_case(PLUNGE)
    rec = run_case(case, backend=backend)
    assert rec.backend == backend
    assert summary(rec)["backend"] == backend
    assert record_dataset(rec, PLUNGE).attrs["backend"] == backend
    free = run_free(parse_case({"vehicle": {}, "solver": {"t_end": 0.01},
                                "output": {"n_snapshots": 0}}),
                    backend=backend)
    assert free.backend == backend


def test_backends_agree_on_a_prescribed_run():
    a = run_case(parse_case(PLUNGE), backend="numba").arrays()
    b = run_case(parse_case(PLUNGE), backend="numpy").arrays()
    for k in ("fx", "fy", "moment", "gamma_bound"):
        assert abs(a[k] - b[k]).max() <= 1e-9 * max(abs(b[k]).max(), 1e-12), k


def _cli(args, env_extra, cwd):
    env = {**os.environ, **env_extra}
    return subprocess.run([sys.executable, "-m", "biofoil", *args], capture_output=True,
                          text=True, env=env, cwd=cwd)


def test_cli_json_names_the_backend_and_refuses_an_unknown_one(tmp_path: Path):
    case = tmp_path / "p.toml"
    case.write_text('[body]\nshape = "naca0012"\nn_panels = 24\n[motion]\nkind = "plunge"\n'
                    'speed = 1.0\namplitude_c = 0.1\nreduced_frequency = 1.5\n'
                    '[solver]\ndt = 0.02\nt_end = 0.1\n')
    r = _cli(["run", str(case), "-o", str(tmp_path / "p.nc"), "--json"],
             {"BIOFOIL_BACKEND": "numpy"}, tmp_path)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["backend"] == "numpy"
    before = sorted(p.name for p in tmp_path.iterdir())
    r = _cli(["run", str(case), "-o", str(tmp_path / "q.nc")], {"BIOFOIL_BACKEND": "cuda"},
             tmp_path)
    assert r.returncode == 2
    assert r.stderr.strip().splitlines() == [
        "error: BIOFOIL_BACKEND: 'cuda' is not one of numba, numpy"]
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_numpy_backend_runs_the_numpy_reference(monkeypatch):
    """Spies on the NumPy references: a numpy-backend free swim calls every one of them and
    the compiled backend none (so "numpy" cannot silently fall back to compiled kernels)."""
    from biofoil.body import vehicle
    from biofoil.flow import panel, singularities, wake
    from biofoil.sim import model

    calls: dict[str, int] = {}

    def spy(mod, name):
        real = getattr(mod, name)

        def wrapped(*a, **k):
            calls[name] = calls.get(name, 0) + 1
            return real(*a, **k)

        monkeypatch.setattr(mod, name, wrapped)

    spy(singularities, "blob_velocity_np")
    spy(singularities, "panels_velocity_np")
    spy(panel, "unwrap_angles")                    # only the reference loop unwraps in Python
    spy(model, "pressure_coefficient")
    spy(wake, "amalgamate_np")
    spy(vehicle.VertebraBody, "_contour_np")
    case = parse_case({"vehicle": {}, "schedule": {"times": [0.0, 0.05],
                                                   "theta_te_deg": [0.0, 5.0]},
                       "solver": {"t_end": 0.05, "amalgamate_far_c": 0.01},
                       "output": {"n_snapshots": 0}})
    run_free(case, backend="numba")
    # (amalgamation with a single vortex, after the first step, is the NumPy rule on both)
    assert set(calls) <= {"amalgamate_np"} and calls.get("amalgamate_np", 0) <= 1, calls
    calls.clear()
    run_free(case, backend="numpy")
    assert set(calls) == {"blob_velocity_np", "panels_velocity_np", "unwrap_angles",
                          "pressure_coefficient", "amalgamate_np", "_contour_np"}, calls
    assert calls["amalgamate_np"] == 20           # every step
