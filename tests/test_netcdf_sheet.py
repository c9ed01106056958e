"""The xarray-free NetCDF path (issue [rl] 3; biofoil.netcdf.Sheet): the file it writes is the
one xarray's h5netcdf engine writes from the same Dataset, object by object and attribute by
attribute (names, order, dtypes, shapes, values, fill values, dimension scales)."""

import io

import h5py
import numpy as np
import pytest

from biofoil.config import parse_case
from biofoil.io import record_sheet
from biofoil.netcdf import Sheet, netcdf_bytes
from biofoil.sim.freeswim import run_free
from biofoil.sim.simulation import run_case

GRID = {"x": [-0.5, 1.0], "y": [-0.3, 0.3], "nx": 7, "ny": 5}
CASES = {
    "prescribed, snapshots and field": {
        "body": {"n_panels": 24}, "motion": {"kind": "impulsive", "speed": 1.0,
                                             "alpha_deg": 5.0},
        "solver": {"dt": 0.05, "t_end": 0.15},
        "output": {"snapshot_times": [0.1, 0.15], "field_grid": GRID}},
    "prescribed, ambient vortices and sensors": {
        "body": {"n_panels": 24}, "motion": {"kind": "impulsive", "speed": 1.0,
                                             "alpha_deg": 5.0},
        "solver": {"dt": 0.05, "t_end": 0.1}, "flow": {"vortices": [[-0.6, 0.4, 0.2]]},
        "sensors": {"stations_c": [0.2, 0.6]}},
    "free vehicle": {"initial": {"speed": 0.5}, "solver": {"t_end": 0.0125},
                     "output": {"n_snapshots": 2}},
    "free vehicle, one step, sensors": {
        "initial": {"speed": 1.0}, "solver": {"t_end": 0.0025},
        "sensors": {"stations_c": [0.5]}, "output": {"n_snapshots": 1}},
}


def _objects(data: bytes) -> dict:
    """Every attribute and dataset of a file as comparable Python values (dimension scale
    references by the names they point to)."""
    out = {}
    with h5py.File(io.BytesIO(data), "r") as f:
        def attrs(obj):
            res = []
            for k in obj.attrs:
                v = obj.attrs[k]
                if k == "DIMENSION_LIST":
                    v = [[f[r].name for r in refs] for refs in v]
                elif k == "REFERENCE_LIST":
                    v = sorted((f[r].name, int(i)) for r, i in v)
                elif isinstance(v, np.ndarray):
                    v = (v.dtype.str, v.tolist())
                elif isinstance(v, np.generic):
                    v = (v.dtype.str, v.item())
                elif k == "_NCProperties":
                    continue
                res.append((k, repr(v)))  # repr: NaN equals NaN
            return res

        out["/"] = attrs(f)

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                raw = obj[()]
                out[name] = (obj.dtype.str if obj.dtype.kind != "O" else
                             str(h5py.check_string_dtype(obj.dtype)), obj.shape, obj.chunks,
                             obj.compression, repr(obj.fillvalue), attrs(obj),
                             repr(raw.tolist()) if hasattr(raw, "tolist") else repr(raw))
        f.visititems(visit)
    return out


@pytest.mark.parametrize("name", CASES)
def test_sheet_file_is_xarrays(name):
    case = parse_case(CASES[name])
    free = hasattr(case, "vehicle")
    rec = run_free(case) if free else run_case(case)
    sheet = record_sheet(rec, case.model_dump(mode="json"), "completed", "")
    assert isinstance(sheet, Sheet)
    mine = _objects(sheet.to_bytes())
    ref = _objects(netcdf_bytes(sheet.to_xarray()))
    assert list(mine) == list(ref)
    for k in ref:
        assert mine[k] == ref[k], k


def test_sheet_dtypes_and_coordinates():
    s = Sheet({"t": ("t", np.arange(3.0), {"units": "s"})})
    s["flag"] = ("t", np.array([True, False, True]))
    s["n"] = ("t", np.arange(3))
    s.coords["label"] = ("k", np.array(["a", "bc"], dtype=object))
    s.coords["lonely"] = ("j", np.array([1.0]))
    s["p"] = (("t", "k"), np.zeros((3, 2)), {"units": "Pa"})
    s.attrs.update(title="x", count=3)
    assert s.sizes == {"t": 3, "k": 2, "j": 1} and "label" in s.coords and "p" in s
    mine = _objects(s.to_bytes())
    ref = _objects(netcdf_bytes(s.to_xarray()))
    assert mine == ref
    with pytest.raises(ValueError, match="dimension 't'"):
        s["bad"] = ("t", np.zeros(4))
