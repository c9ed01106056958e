"""The command line: outputs, schema, bad input (exit 2), divergence (exit 3)."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def biofoil(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "biofoil", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, timeout=600)


def _case(tmp_path, text, name="case.toml"):
    f = tmp_path / name
    f.write_text(text)
    return f


GOOD = """
[body]
shape = "naca0012"
n_panels = 24
[motion]
kind = "plunge"
speed = 1.0
amplitude_c = 0.05
reduced_frequency = 1.0
[solver]
dt = 0.05
t_end = 1.0
"""


def test_run_writes_netcdf_with_schema(tmp_path):
    out = tmp_path / "out.nc"
    p = biofoil("run", _case(tmp_path, GOOD), "-o", out, "--json")
    assert p.returncode == 0, p.stderr
    summary = json.loads(p.stdout)
    assert summary["status"] == "completed"
    ds = xr.open_dataset(out, engine="h5netcdf")
    for v in ["x", "y", "theta", "cx", "cy", "cm", "gamma_bound", "gamma_wake", "cp",
              "panel_x", "panel_y"]:
        assert v in ds, v
        assert "units" in ds[v].attrs and "long_name" in ds[v].attrs
    for a in ("u_ref", "l_ref", "moment_point"):
        assert a in ds["cy"].attrs
    assert ds["cp"].dims == ("time", "panel")
    assert ds.sizes["time"] == 20 and ds.sizes["panel"] == 24
    assert json.loads(ds.attrs["config"])["body"]["n_panels"] == 24
    np.testing.assert_allclose(ds["y"].values, 0.05 * np.cos(2.0 * ds["time"].values))


@pytest.mark.parametrize("name", ["cylinder.toml", "impulsive.toml", "dat_impulsive.toml"])
def test_examples_run(tmp_path, name):
    text = (EXAMPLES / name).read_text()
    # shorten: keep the example's physics, run a few steps
    f = tmp_path / name
    f.write_text(text)
    import tomllib

    d = tomllib.loads(text)
    n_steps = 10
    t_end = d["solver"]["dt"] * n_steps
    f.write_text(text.replace(f"t_end = {d['solver']['t_end']}", f"t_end = {t_end!r}")
                 .replace('shape = "selig_naca0012.dat"',
                          f'shape = "{EXAMPLES / "selig_naca0012.dat"}"'))
    p = biofoil("run", f, "-o", tmp_path / "o.nc", "--json")
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["steps_recorded"] == n_steps


BAD = [
    ("[body]\nn_panels = 7\n", "body.n_panels"),
    ("[body]\nn_panels = 6\n", "body.n_panels"),
    ("[body]\nchord = -1\n", "body.chord"),
    ("[body]\nwingspan = 3\n", "body.wingspan: unknown key"),
    ("[solver]\ndt = 0\n", "solver.dt"),
    ("[solver]\nt_end = -1\n", "solver.t_end"),
    ("[solver]\ndt = 'fast'\n", "solver.dt"),
    ("[motion]\nkind = 'plunge'\namplitude_c = -0.1\n", "motion.amplitude_c"),
    ("[motion]\nkind = 'plunge'\nalpha_deg = 3\n", "motion.alpha_deg: unknown key"),
    ("[motion]\nkind = 'wiggle'\n", "motion"),
    ("[body]\nshape = 'banana'\n", "body.shape"),
    ("[body\nshape = 1\n", "malformed TOML"),
]


@pytest.mark.parametrize("text,needle", BAD)
def test_bad_input_exit_2_one_line(tmp_path, text, needle):
    out = tmp_path / "o.nc"
    p = biofoil("run", _case(tmp_path, text), "-o", out)
    assert p.returncode == 2, (p.stdout, p.stderr)
    assert needle in p.stderr
    assert "Traceback" not in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_missing_file_and_bad_dat(tmp_path):
    p = biofoil("run", tmp_path / "nope.toml", "-o", tmp_path / "o.nc")
    assert p.returncode == 2 and "file not found" in p.stderr
    dat = tmp_path / "bad.dat"
    dat.write_text("title\n1 0\n0.5 x\n")
    case = _case(tmp_path, f"[body]\nshape = '{dat}'\n")
    p = biofoil("run", case, "-o", tmp_path / "o.nc")
    assert p.returncode == 2 and "bad.dat" in p.stderr and "Traceback" not in p.stderr


def test_divergence_exit_3_keeps_partial_results(tmp_path):
    # a wake-panel iteration capped at 2 iterations cannot converge: the run must stop
    # with the step and time, exit 3, and still write its NetCDF
    text = GOOD.replace("t_end = 1.0", "t_end = 1.0\nmax_iter = 2")
    out = tmp_path / "o.nc"
    p = biofoil("run", _case(tmp_path, text), "-o", out)
    assert p.returncode == 3
    assert "step 1" in p.stderr and "t = 0.05" in p.stderr and "Traceback" not in p.stderr
    ds = xr.open_dataset(out, engine="h5netcdf")
    assert ds.attrs["status"] == "diverged"


def test_validate_unknown_case():
    p = biofoil("validate", "nosuch")
    assert p.returncode == 2 and "nosuch" in p.stderr


def test_validate_json_cylinder():
    p = biofoil("validate", "cylinder", "--quick", "--json")
    assert p.returncode == 0, p.stderr
    rep = json.loads(p.stdout)
    chk = rep["cases"][0]["checks"][0]
    assert chk["passed"] and chk["deviation"] < 0.01


def test_version():
    p = biofoil("--version")
    assert p.returncode == 0 and p.stdout.startswith("biofoil ")


def test_validate_full_passes_and_reports_deviations(tmp_path):
    """The issue's acceptance: `biofoil validate --json` passes every gating check at full
    resolution and reports each measured deviation."""
    p = biofoil("validate", "--json", "--plots", tmp_path)
    rep = json.loads(p.stdout)
    failed = [(c["name"], k["quantity"], k["deviation"]) for c in rep["cases"]
              for k in c["checks"] if k["gating"] and not k["passed"]]
    assert p.returncode == 0 and not failed, failed
    assert {c["name"] for c in rep["cases"]} == {"cylinder", "plunge", "wagner", "theodorsen",
                                                 "steady", "kelvin"}
    assert all("deviation" in k for c in rep["cases"] for k in c["checks"])
    assert (tmp_path / "cylinder.png").exists() and (tmp_path / "plunge_convergence.csv").exists()


FREE = (EXAMPLES / "training_case.toml").read_text().replace("t_end = 1.75", "t_end = 0.4")


def test_free_swimming_run_and_plot(tmp_path):
    out = tmp_path / "train.nc"
    p = biofoil("run", _case(tmp_path, FREE), "-o", out, "--json")
    assert p.returncode == 0, p.stderr
    s = json.loads(p.stdout)
    assert s["status"] == "completed" and s["steps_recorded"] == 160
    ds = xr.open_dataset(out, engine="h5netcdf")
    for v in ["u", "v", "omega", "theta_te", "fx", "fy", "moment", "outline_x", "outline_y",
              "snapshot_wake_x", "snapshot_time"]:
        assert v in ds and "units" in ds[v].attrs, v
    assert ds["fx"].attrs["units"] == "N"
    assert ds.sizes["snapshot"] == 8 and ds.sizes["node"] == 41
    np.testing.assert_allclose(np.degrees(ds["theta_te"].values[-1]), 10.0 * (0.4 - 0.25) / 0.25)
    png = tmp_path / "train.png"
    p = biofoil("plot", out, "-o", png)
    assert p.returncode == 0 and png.stat().st_size > 10_000


BAD_FREE = [
    ("[vehicle]\nmass = -1\n", "vehicle.mass"),
    ("[vehicle]\ncg_c = 1.5\n", "vehicle.cg_c"),
    ("[vehicle]\nx1_c = 0.8\nx2_c = 0.5\n", "x2_c"),
    ("[vehicle]\ncoupling = 'magic'\n", "vehicle.coupling"),
    ("[vehicle]\nwings = 2\n", "vehicle.wings: unknown key"),
    ("[initial]\nspeed = -1\n", "initial.speed"),
    ("[schedule]\ntimes = [0, 0.1]\ntheta_te_deg = [0, 30]\n", "max_te_rate_deg_s"),
    ("[schedule]\ntimes = [0, 1]\ntheta_te_deg = [0, 45]\n", "max_te_deg"),
    ("[schedule]\ntimes = [0, 1]\ntheta_te_deg = [0]\n", "same non-zero length"),
    ("[schedule]\ntimes = [1, 0]\ntheta_te_deg = [0, 1]\n", "strictly increasing"),
    ("[vehicle]\nmass = 1\n[motion]\nkind = 'surge'\n", "takes no [motion]"),
]


@pytest.mark.parametrize("text,needle", BAD_FREE)
def test_bad_free_input_exit_2(tmp_path, text, needle):
    out = tmp_path / "o.nc"
    p = biofoil("run", _case(tmp_path, text), "-o", out)
    assert p.returncode == 2, (p.stdout, p.stderr)
    assert needle in p.stderr and "Traceback" not in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_free_divergence_exit_3_keeps_partial(tmp_path):
    text = FREE.replace('coupling = "added-mass"', 'coupling = "explicit"')
    out = tmp_path / "o.nc"
    p = biofoil("run", _case(tmp_path, text), "-o", out)
    assert p.returncode == 3
    assert "diverged at step" in p.stderr and "Traceback" not in p.stderr
    ds = xr.open_dataset(out, engine="h5netcdf")
    assert ds.attrs["status"] == "diverged" and ds.sizes["time"] > 5


def test_demo_quick_produces_the_page(tmp_path):
    out = tmp_path / "demo"
    p = biofoil("demo", "--quick", "-o", out)
    assert p.returncode == 0, p.stderr
    assert "index.html" in p.stdout
    page = (out / "index.html").read_text()
    for f in ("trajectory.png", "error.png", "wake.png", "animation.gif", "navigation.nc",
              "summary.json", "validation.json"):
        assert (out / f).stat().st_size > 100, f
        assert f in page
    import re

    refs = re.findall(r'(?:src|href)="([^"]+)"', page)  # everything the page links to exists
    assert len(refs) >= 7 and all((out / r).is_file() for r in refs), refs
    assert json.loads((out / "summary.json").read_text())["completed"] is True


def test_errormap_bad_scheduler_exit_2_before_any_file(tmp_path):
    out = tmp_path / "em"
    p = biofoil("errormap", "-o", out, "--scheduler", "localhost:1")
    assert p.returncode == 2, p.stderr
    assert p.stderr.startswith("error: --scheduler:") and "tcp://HOST:PORT" in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr
    assert not out.exists() and p.stdout == ""
