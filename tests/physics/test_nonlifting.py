"""Non-lifting flow only where it is right (issue [fidelity] 4): a sharp trailing edge with
``lifting = false`` is refused with one line naming the key; smooth bodies keep it."""

import subprocess
import sys

import numpy as np
import pytest

from biofoil.body.geometry import (
    SHARP_EDGE_DEG,
    GeometryError,
    cylinder,
    ellipse,
    make_contour,
    naca4,
    trailing_edge_angle,
)
from biofoil.config import parse_case
from biofoil.sim.freeswim import make_vehicle
from biofoil.sim.simulation import make_flow


def test_trailing_edge_angle_against_the_naca_wedge():
    """NACA 4-digit (closed TE): dy_t/dx at x = 1 is 5 t (0.2969/2 - 0.1260 - 2 (0.3516)
    + 3 (0.2843) - 4 (0.1036)), so the wedge is 2 atan of it (16.54 deg for t = 0.12); the
    40-panel polygon's angle at node 0 is its chord-wise secant, within 0.5 deg."""
    slope = 5 * 0.12 * (0.2969 / 2 - 0.1260 - 2 * 0.3516 + 3 * 0.2843 - 4 * 0.1036)
    wedge = np.degrees(2 * np.arctan(abs(slope)))
    assert abs(np.degrees(trailing_edge_angle(naca4("0012", 160))) - wedge) < 0.5
    # a regular N-gon's interior angle is 180 (1 - 2 / N) deg
    assert np.degrees(trailing_edge_angle(cylinder(40))) == pytest.approx(171.0, abs=1e-9)
    assert np.degrees(trailing_edge_angle(ellipse(80, 1.0, 0.25))) > SHARP_EDGE_DEG


def _prescribed(shape, lifting):
    return parse_case({"body": {"shape": shape, "n_panels": 40, "lifting": lifting},
                       "motion": {"kind": "surge", "speed": 1.0},
                       "solver": {"dt": 0.01, "t_end": 0.05}})


@pytest.mark.parametrize("shape", ["naca0012", "naca2412", "naca0002"])
def test_sharp_edge_without_lifting_is_refused(shape):
    with pytest.raises(GeometryError, match=r"^body\.lifting: false needs a smooth body"):
        make_flow(_prescribed(shape, False))
    make_flow(_prescribed(shape, True))          # lifting: fine


def test_smooth_bodies_keep_non_lifting_flow():
    flow = make_flow(_prescribed("cylinder", False))
    assert not flow.lifting
    assert make_contour("cylinder", 8, 1.0) is not None


def test_vehicle_without_lifting_is_refused():
    case = parse_case({"vehicle": {}, "body": {"lifting": False}})
    with pytest.raises(GeometryError, match=r"^body\.lifting"):
        make_vehicle(case)


def test_cli_refuses_it_in_one_line_and_writes_nothing(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('[body]\nshape = "naca0012"\nlifting = false\n[motion]\nkind = "surge"\n'
                 'speed = 1.0\n[solver]\ndt = 0.01\nt_end = 0.05\n')
    r = subprocess.run([sys.executable, "-m", "biofoil", "run", str(f), "-o",
                        str(tmp_path / "o.nc")], capture_output=True, text=True)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: body.lifting: false needs"), lines
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.toml"]


@pytest.mark.parametrize("n", [40, 200, 400])
def test_sharp_dat_edge_is_refused_at_any_panel_count(n):
    """The .dat is measured as given: resampling it with a spline rounds its trailing edge
    (91 deg at 200 panels, 152 at 400), which must not let it through."""
    from pathlib import Path

    dat = Path(__file__).resolve().parents[2] / "examples" / "selig_naca0012.dat"
    case = parse_case({"body": {"shape": str(dat), "n_panels": n, "lifting": False},
                       "motion": {"kind": "surge", "speed": 1.0},
                       "solver": {"dt": 0.01, "t_end": 0.05}})
    with pytest.raises(GeometryError, match=r"^body\.lifting"):
        make_flow(case)
