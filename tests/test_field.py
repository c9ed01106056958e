"""Seeing the flow (issue [flow] part 4): [output] field_grid, NetCDF field_u / field_v,
`biofoil plot --field` (docs/flow.md, "Seeing the flow")."""

import numpy as np
import pytest
import xarray as xr

from biofoil.config import parse_case
from biofoil.sim.field import inside_polygon
from biofoil.sim.freeswim import run_free
from biofoil.sim.simulation import run_case
from conftest import invoke

FAR = """
[body]
shape = "cylinder"
n_panels = 40
chord = 0.2
[motion]
kind = "fixed"
[solver]
u_ref = 1.0
dt = 0.05
t_end = 0.3
[flow]
current = [0.3, -0.1]
[output]
n_snapshots = 2
field_grid = {x = [6.0, 8.0], y = [5.0, 6.0], nx = 9, ny = 5}
"""

VORTEX = """
[body]
shape = "cylinder"
n_panels = 40
chord = 0.1
[motion]
kind = "fixed"
x = -50.0
[solver]
u_ref = 1.0
dt = 0.01
t_end = 0.02
[flow]
vortices = [[0.0, 0.0, 1.5]]
[output]
snapshot_times = [0.0]
field_grid = {x = [-0.3, 0.3], y = [-0.2, 0.2], nx = 13, ny = 9}
"""


def _case(tmp_path, text, name="case.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_a_far_body_in_a_steady_current_shows_the_current(tmp_path):
    """The grid 30 radii from a fixed cylinder in C = (0.3, -0.1) m/s reads C (the dipole's
    (a / r)^2 U ~ 3e-5 m/s is all that is left), and the grid is inertial."""
    out = tmp_path / "far.nc"
    code, _, err = invoke("run", _case(tmp_path, FAR), "-o", out)
    assert code == 0, err
    ds = xr.open_dataset(out, engine="h5netcdf")
    assert ds["field_u"].dims == ("field_time", "field_y", "field_x")
    assert ds["field_u"].shape == (2, 5, 9) and ds["field_v"].shape == (2, 5, 9)
    assert ds["field_u"].attrs["units"] == "m s-1" and ds["field_x"].attrs["units"] == "m"
    np.testing.assert_allclose(ds["field_x"].values, np.linspace(6.0, 8.0, 9))
    np.testing.assert_allclose(ds["field_y"].values, np.linspace(5.0, 6.0, 5))
    np.testing.assert_allclose(ds["field_time"].values, [0.05, 0.3])
    assert np.abs(ds["field_u"].values - 0.3).max() < 1e-3
    assert np.abs(ds["field_v"].values + 0.1).max() < 1e-3
    # a prescribed case with snapshot times records the outline and the shed wake too
    assert ds["outline_x"].shape[0] == 2 and "snapshot_time" in ds.coords


def test_a_lone_ambient_vortex_matches_the_krasny_blob():
    case = parse_case(__import__("tomllib").loads(VORTEX))
    rec = run_case(case)
    xs, ys = rec.field_axes
    t, u, v = rec.fields[0]
    assert t == pytest.approx(0.01)
    gx, gy = np.meshgrid(xs, ys)
    x0, y0 = rec.ambient_x[0][0], rec.ambient_y[0][0]
    dx, dy = gx - x0, gy - y0
    delta = case.solver.core_c * case.body.chord
    k = 1.5 / (2 * np.pi) / (dx**2 + dy**2 + delta**2)
    # the cylinder 50 m away adds (Gamma / 2 pi r) (a / r)^2 ~ 1e-8
    np.testing.assert_allclose(u, -k * dy, atol=1e-6)
    np.testing.assert_allclose(v, k * dx, atol=1e-6)


def test_points_inside_the_body_are_nan():
    case = parse_case({"body": {"n_panels": 40},
                       "motion": {"kind": "impulsive", "speed": 1.0, "alpha_deg": 5.0},
                       "solver": {"dt": 0.05, "t_end": 0.1},
                       "output": {"snapshot_times": [0.1], "field_grid": {
                           "x": [-0.5, 1.0], "y": [-0.1, 0.1], "nx": 61, "ny": 9}}})
    rec = run_case(case)
    xs, ys = rec.field_axes
    _, u, v = rec.fields[0]
    nodes = rec.snapshots[0][1]
    gx, gy = np.meshgrid(xs, ys)
    inside = inside_polygon(np.column_stack([gx.ravel(), gy.ravel()]), nodes).reshape(gx.shape)
    assert inside.sum() > 10
    assert np.isnan(u[inside]).all() and np.isnan(v[inside]).all()
    assert np.isfinite(u[~inside]).all() and np.isfinite(v[~inside]).all()


def test_inside_polygon_on_a_square():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]], float)
    pts = np.array([[0.5, 0.5], [1.5, 0.5], [-0.1, 0.2], [0.9, 0.99]])
    assert inside_polygon(pts, sq).tolist() == [True, False, False, True]


def test_free_vehicle_field_at_its_snapshots():
    case = parse_case({"initial": {"speed": 0.5}, "solver": {"t_end": 0.05},
                       "output": {"n_snapshots": 2, "field_grid": {
                           "x": [-1.0, 1.0], "y": [-0.5, 0.5], "nx": 11, "ny": 6}}})
    rec = run_free(case)
    assert [f[0] for f in rec.fields] == [s[0] for s in rec.snapshots]
    assert rec.fields[0][1].shape == (6, 11)


def test_plot_field_writes_a_png(tmp_path):
    out = tmp_path / "far.nc"
    assert invoke("run", _case(tmp_path, FAR), "-o", out)[0] == 0
    code, _, err = invoke("plot", out, "--field")
    assert code == 0, err
    png = tmp_path / "far_field.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plot_field_without_a_field_is_one_line(tmp_path):
    out = tmp_path / "plain.nc"
    text = FAR.split("[output]")[0]
    assert invoke("run", _case(tmp_path, text), "-o", out)[0] == 0
    code, _, err = invoke("plot", out, "--field")
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "field_grid" in err


@pytest.mark.parametrize("grid, key", [
    ("{x = [1.0, 0.0], y = [0.0, 1.0]}", "output.field_grid: x: the range must increase"),
    ("{x = [0.0, 1.0], y = [0.0, 1.0], nx = 1}", "output.field_grid.nx"),
    ("{x = [0.0, 1.0], y = [0.0, 1.0], nx = 400, ny = 400}", "output.field_grid: nx x ny"),
    ("{x = [0.0], y = [0.0, 1.0]}", "output.field_grid: x: expected [x0, x1]"),
    ("{x = [0.0, 1.0], y = [0.0, 1.0], n = 3}", "output.field_grid.n: unknown key"),
])
def test_bad_field_grid_exits_2_naming_the_key(tmp_path, grid, key):
    text = FAR.split("field_grid")[0] + f"field_grid = {grid}\n"
    code, _, err = invoke("run", _case(tmp_path, text), "-o", tmp_path / "x.nc")
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and key in err, err


def test_plain_plot_draws_the_ambient_vortices_and_the_current(tmp_path):
    """`biofoil plot` without --field (apps.plotting.plot_run): the ambient vortex's track
    and last position in chords, and the steady current's arrow and speed."""
    from biofoil.apps.plotting import _ambient_and_current, pyplot

    out = tmp_path / "v.nc"
    text = VORTEX.replace("[flow]\n", "[flow]\ncurrent = [0.3, 0.4]\n").replace(
        "vortices = [[0.0, 0.0, 1.5]]", "vortices = [[0.0, 0.0, 1.5], [0.0, 0.1, -1.5]]")
    assert invoke("run", _case(tmp_path, text), "-o", out)[0] == 0
    fig, ax = pyplot().subplots()
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        _ambient_and_current(ax, ds, 0.1)
        last = np.column_stack([ds["ambient_x"].values[-1], ds["ambient_y"].values[-1]]) / 0.1
    dots = [c for c in ax.collections if c.get_label().startswith("ambient")]
    assert len(dots) == 1 and np.allclose(dots[0].get_offsets(), last)
    assert len(ax.lines) == 2                 # one track per vortex
    assert [t.get_text() for t in ax.texts if t.get_text()] == ["current 0.5 m/s"]
    assert invoke("plot", out)[0] == 0
    assert (tmp_path / "v.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
