"""The NetCDF files of :mod:`biofoil.io` without xarray (issue [rl] 3: importing xarray, with
the pandas and Dask it brings, took most of a one-step ``biofoil run``).

:class:`Sheet` takes the few ``xarray.Dataset`` calls :func:`biofoil.io.record_dataset` makes
(``ds[k] = (dims, data, attrs)``, ``ds.coords[k] = ...``, ``ds[k].attrs``, ``ds.sizes``,
``ds.attrs``) and writes them with h5netcdf the way xarray's h5netcdf engine does: the same
global attributes, dimensions in the order of first use, float variables with a NaN
``_FillValue``, booleans as int8 with ``dtype = "bool"``, strings variable-length, each
variable's non-dimension coordinates in its ``coordinates`` attribute (sorted), the rest in a
global one. The file is the one ``Dataset.to_netcdf(engine="h5netcdf")`` writes (tested
object by object, attribute by attribute); :meth:`Sheet.to_xarray` gives that Dataset.

Base level, beside :mod:`biofoil.io`.
"""

from __future__ import annotations

import io

import numpy as np


class _Var:
    __slots__ = ("dims", "data", "attrs", "coord")

    def __init__(self, dims, data, attrs, coord: bool):
        self.dims = (dims,) if isinstance(dims, str) else tuple(dims)
        self.data = np.asarray(data)
        self.attrs = dict(attrs or {})
        self.coord = coord
        if self.data.ndim != len(self.dims):
            raise ValueError(f"{len(self.dims)} dimensions {self.dims} for data of shape "
                             f"{self.data.shape}")


class _Coords:
    def __init__(self, sheet):
        self._sheet = sheet

    def __setitem__(self, name, value):
        self._sheet.add(name, value, coord=True)

    def __contains__(self, name):
        v = self._sheet.variables.get(name)
        return v is not None and (v.coord or v.dims == (name,))


class Sheet:
    """Variables, coordinates and global attributes in the order they are set (see the
    module docstring); ``coords``: ``{name: (dims, data, attrs)}`` set first."""

    def __init__(self, coords: dict | None = None):
        self.variables: dict[str, _Var] = {}
        self.attrs: dict = {}
        self.coords = _Coords(self)
        for k, v in (coords or {}).items():
            self.add(k, v, coord=True)

    def add(self, name: str, value, coord: bool = False) -> None:
        dims, data, *attrs = value
        var = _Var(dims, data, attrs[0] if attrs else None, coord)
        for d, n in zip(var.dims, var.data.shape, strict=True):
            if self.sizes.get(d, n) != n:
                raise ValueError(f"{name}: dimension {d!r} of length {n}, not "
                                 f"{self.sizes[d]}")
        old = self.variables.get(name)
        self.variables[name] = var
        if old is not None and old.coord:
            var.coord = True

    __setitem__ = add

    def __getitem__(self, name) -> _Var:
        return self.variables[name]

    def __contains__(self, name) -> bool:
        return name in self.variables

    @property
    def sizes(self) -> dict:
        out = {}
        for v in self.variables.values():
            out.update(zip(v.dims, v.data.shape, strict=True))
        return out

    def to_xarray(self):
        """The same as an ``xarray.Dataset`` (built in the same order)."""
        import xarray as xr

        ds = xr.Dataset()
        for k, v in self.variables.items():
            item = (v.dims, v.data, v.attrs)
            if v.coord:
                ds.coords[k] = item
            else:
                ds[k] = item
        ds.attrs.update(self.attrs)
        return ds

    def _encoded(self):
        """(global attributes, {name: (dims, data, dtype, fill value, attrs)}) as xarray's
        CF encoding leaves them for h5netcdf."""
        attrs = dict(self.attrs)
        aux = [k for k, v in self.variables.items() if v.coord and v.dims != (k,)]
        placed: set = set()
        out = {}
        for k, v in self.variables.items():
            a = dict(v.attrs)
            data = v.data
            fill = None
            if data.dtype == object or data.dtype.kind == "U":
                dtype = "str"
                data = data.astype(str).astype(object) if data.dtype.kind == "U" else data
            elif data.dtype == bool:
                data, dtype = data.astype("i1"), np.dtype("i1")
                a["dtype"] = "bool"
            else:
                dtype = data.dtype
                if np.issubdtype(dtype, np.floating) and "_FillValue" not in a:
                    fill = dtype.type(np.nan)
            fill = a.pop("_FillValue", fill)
            mine = sorted(c for c in aux if k not in aux and k not in v.dims
                          and set(self.variables[c].dims) <= set(v.dims))
            if mine and "coordinates" not in a:
                a["coordinates"] = " ".join(mine)
            placed.update(a.get("coordinates", "").split())
            out[k] = (v.dims, data, dtype, fill, a)
        if set(aux) - placed:
            attrs["coordinates"] = " ".join(sorted(set(aux) - placed))
        return attrs, out

    def to_bytes(self) -> bytes:
        """The NetCDF-4 file (h5netcdf), made in memory."""
        import h5netcdf
        import h5py

        attrs, variables = self._encoded()
        buf = io.BytesIO()
        with h5netcdf.File(buf, mode="w", invalid_netcdf=None, decode_vlen_strings=True,
                           driver=None, format="NETCDF4") as f:
            for k, v in attrs.items():
                f.attrs[k] = v
            dims: dict = {}
            for d, data, *_ in variables.values():
                dims.update(zip(d, data.shape, strict=True))
            for d, n in dims.items():
                f.dimensions[d] = n
            for k, (d, data, dtype, fill, a) in variables.items():
                if dtype == "str":
                    dtype = h5py.special_dtype(vlen=str)
                var = f.create_variable(k, dtype=dtype, dimensions=d, fillvalue=fill)
                for ak, av in a.items():
                    var.attrs[ak] = av
                var[...] = data
        return buf.getvalue()


def netcdf_bytes(ds) -> bytes:
    """``ds`` as the bytes of a NetCDF-4 file (h5netcdf), made in memory. The store is opened
    with HDF5's own lock: ``ds.to_netcdf()`` to memory asks a running Dask client for a lock
    named after its buffer, which the scheduler does not know."""
    from xarray.backends import H5NetCDFStore
    from xarray.backends.locks import HDF5_LOCK

    buf = io.BytesIO()
    store = H5NetCDFStore.open(buf, mode="w", lock=HDF5_LOCK)
    try:
        ds.dump_to_store(store)
    finally:
        store.close()
    return buf.getvalue()
