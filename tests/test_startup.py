"""Start-up of a one-step run (issue [rl] 3): what `biofoil run` leaves out (xarray, pandas,
Dask, scipy.interpolate, scipy's LAPACK wrappers of the reference) and the spline operators
that replace scipy.interpolate on the vehicle's skin. No timings (bench measures them)."""

import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from biofoil.body.vehicle import spline_operators
from biofoil.studies.bench_load import STARTUP_CASE


@pytest.mark.parametrize("nv", [2, 3, 4, 10, 20, 37])
def test_spline_operators_are_cubicsplines(nv):
    x = np.linspace(0.0, 1.0, nv + 1)
    s = np.concatenate([0.5 * (1 - np.cos(np.linspace(0, np.pi, 31))), x])
    sp = CubicSpline(x, np.eye(nv + 1))
    val, der = spline_operators(x, s)
    np.testing.assert_allclose(val, sp(s), rtol=0, atol=1e-14)
    np.testing.assert_allclose(der, sp(s, 1), rtol=0, atol=1e-13 * nv)


HEAVY = ("('xarray', 'pandas', 'dask', 'matplotlib', 'sklearn')",
         "('scipy.interpolate', 'scipy.optimize')")


def _heavy_imports(case, out, code_ok: str) -> tuple[list, str]:
    """`biofoil run CASE -o OUT -q` in a fresh interpreter: the heavy modules it imported
    and its stderr; ``code_ok`` the assertion on its exit code ``e.code``."""
    code = ("import sys, json\nfrom biofoil.apps.cli import main\ntry:\n"
            f"    main(['run', {str(case)!r}, '-o', {str(out)!r}, '-q'])\n"
            f"except SystemExit as e:\n    assert {code_ok}, e.code\n"
            "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in "
            f"{HEAVY[0]} or m in {HEAVY[1]})))")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=600)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout.strip().splitlines()[-1]), p.stderr


def test_one_step_run_imports_no_heavy_package(tmp_path):
    case = tmp_path / "one.toml"
    case.write_text(STARTUP_CASE)
    assert _heavy_imports(case, tmp_path / "o.nc", "not e.code")[0] == []
    import xarray as xr

    with xr.open_dataset(tmp_path / "o.nc", engine="h5netcdf") as ds:
        assert ds.sizes["time"] == 1 and ds.attrs["status"] == "completed"


def test_a_bad_case_is_refused_without_the_heavy_imports(tmp_path):
    """The one-line error of a bad case (exit 2) loads neither scipy.interpolate (the path's
    spline, now imported where a path is built) nor the other heavy packages."""
    case = tmp_path / "bad.toml"
    case.write_text("[solver]\nt_end = 0.001\n")          # shorter than the default dt
    mods, err = _heavy_imports(case, tmp_path / "o.nc", "e.code == 2")
    assert "dt" in err and mods == []
    assert not (tmp_path / "o.nc").exists()
