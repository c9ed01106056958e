"""NetCDF output (xarray + h5netcdf) with provenance. Schema: docs/data-formats.md."""

from __future__ import annotations

import errno
import json
import os
import subprocess
import tempfile
from contextlib import contextmanager, suppress
from functools import cache
from pathlib import Path

import numpy as np

from . import __version__
from .schema import ENERGY_VARS, FIELD_VARS, FLOW_VARS, STEP_VARS, SWIM_VARS


@cache
def git_hash() -> str:
    """The package's git commit if it runs from a checkout, else "unknown" (asked once)."""
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, timeout=5, cwd=Path(__file__).resolve().parent)
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def record_dataset(rec, case_dict: dict, status: str = "completed", message: str = ""):
    """An xarray.Dataset of a :class:`biofoil.sim.simulation.Record`."""
    return record_sheet(rec, case_dict, status, message).to_xarray()


def record_sheet(rec, case_dict: dict, status: str = "completed", message: str = ""):
    """The same as a :class:`biofoil.netcdf.Sheet`, which :func:`write_atomic_netcdf` writes
    as the same file without importing xarray."""
    from .netcdf import Sheet

    a = rec.arrays()
    ds = Sheet({"time": ("time", a["time"], {"units": "s", "long_name": "time"})})
    for k, (units, long) in STEP_VARS.items():
        ds[k] = ("time", a[k], {"units": units, "long_name": long})
    coef = rec.coefficients()
    mp = f"reference point at x/c = {rec.moment_point_c:g} on the chord line"
    common = {"u_ref": rec.u_ref, "l_ref": rec.chord, "rho": rec.rho}
    ds["cx"] = ("time", coef["cx"], {"units": "1", "long_name":
                "force coefficient, inertial x, Fx / (rho u_ref^2 l_ref / 2)", **common})
    ds["cy"] = ("time", coef["cy"], {"units": "1", "long_name":
                "force coefficient, inertial y, Fy / (rho u_ref^2 l_ref / 2)", **common})
    ds["cm"] = ("time", coef["cm"], {"units": "1", "long_name":
                "moment coefficient, M / (rho u_ref^2 l_ref^2 / 2), CCW positive", **common,
                "moment_point": mp})
    for v in ("cx", "cy"):
        ds[v].attrs["moment_point"] = mp
    if len(a["time"]):
        ds["cp"] = (("time", "panel"), np.asarray(rec.cp),
                    {"units": "1", "long_name": "pressure coefficient at panel centres (Eq. 5), "
                     "(p - p_inf) / (rho u_ref^2 / 2)", "u_ref": rec.u_ref})
        ds["panel_x"] = (("time", "panel"), np.asarray(rec.panel_x),
                         {"units": "m", "long_name": "inertial x of panel centres"})
        ds["panel_y"] = (("time", "panel"), np.asarray(rec.panel_y),
                         {"units": "m", "long_name": "inertial y of panel centres"})
    if hasattr(rec, "theta_te"):  # free-swimming vehicle
        _vehicle_variables(ds, rec)
    _flow_variables(ds, rec)
    _snapshot_variables(ds, rec)
    if rec.final_wake is not None:
        w = np.asarray(rec.final_wake).reshape(-1, 3)
        ds["wake_x"] = ("vortex", w[:, 0], {"units": "m", "long_name":
                        "shed vortex x at the end of the run"})
        ds["wake_y"] = ("vortex", w[:, 1], {"units": "m", "long_name":
                        "shed vortex y at the end of the run"})
        ds["wake_gamma"] = ("vortex", w[:, 2], {"units": "m2 s-1", "long_name":
                            "shed vortex circulation (CCW positive)"})
    ds.attrs.update({"title": "biofoil unsteady panel-method run", "status": status,
                     "message": message, "biofoil_version": __version__,
                     "git_hash": git_hash(), "config": json.dumps(case_dict),
                     "conventions": "docs/conventions.md (inertial x right, y up, CCW +)",
                     "vortices_moved_out_of_body": int(rec.vortices_moved),
                     "backend": rec.backend})
    return ds


def _flow_variables(ds, rec) -> None:
    """[flow]: the ambient vortices' tracks (time, ambient_vortex); [sensors]: the lateral
    line's sensor_p (time, sensor) with the sensors' side and station; nothing without."""
    nt, n = ds.sizes["time"], getattr(rec, "n_ambient", 0)
    for k in ("ambient_x", "ambient_y", "ambient_gamma") if n else ():
        ds[k] = (("time", "ambient_vortex"), np.asarray(getattr(rec, k), float).reshape(nt, n),
                 {"units": FLOW_VARS[k][0], "long_name": FLOW_VARS[k][1]})
    side = getattr(rec, "sensor_side", ())
    if side:
        ds.coords["sensor_side"] = ("sensor", np.array(side, dtype=object),
                                    {"long_name": "side of the body: upper or lower"})
        ds.coords["sensor_x_c"] = ("sensor", np.asarray(rec.sensor_x_c, float),
                                   {"units": "1", "long_name": "chordwise station x / c"})
        ds["sensor_p"] = (("time", "sensor"), np.asarray(rec.sensor_p, float).reshape(
            nt, len(side)), {"units": "Pa", "long_name": FLOW_VARS["sensor_p"][1]})
    ds.attrs.update(getattr(rec, "flow_attrs", {}))


def _vehicle_variables(ds, rec) -> None:
    """theta_te, the whole-vehicle loads, energies and the gait."""
    ds["theta_te"] = ("time", np.asarray(rec.theta_te, dtype=float),
                      {"units": "rad", "long_name": "trailing-edge deflection, + toward +y_body"})
    for k in ("impulse_x", "impulse_y"):
        ds[k] = ("time", np.asarray(getattr(rec, k), dtype=float),
                 {"units": "N s", "long_name": f"total impulse of body plus fluid (wake "
                  f"included), inertial {k[-1]} axis, in the frame where the water is at rest; "
                  "conserved for a free body"})
    ds["power"].attrs.update({"units": "W", "span": rec.span})
    for k, long in ENERGY_VARS.items():
        ds[k] = ("time", np.asarray(getattr(rec, k), dtype=float), {"units": "J",
                 "long_name": long})
    for k, (units, long) in SWIM_VARS.items():
        ds[k] = ("time", np.asarray(getattr(rec, k), dtype=float), {"units": units,
                 "long_name": long})
    span = rec.span
    for k, long in (("fx", "pressure force on the vehicle, inertial x (per-span force x span)"),
                    ("fy", "pressure force on the vehicle, inertial y (per-span force x span)")):
        ds[k].attrs.update({"units": "N", "long_name": long, "span": span})
    ds["moment"].attrs.update({"units": "N m", "long_name": "pressure moment on the vehicle "
                               "about its centre of mass, CCW positive", "span": span})
    for k in ("cx", "cy", "cm"):
        ds[k].attrs["span"] = span
    ds.attrs["span_m"] = span
    if rec.added_mass_body is not None:
        ds.attrs["added_mass_body"] = json.dumps(np.asarray(rec.added_mass_body).tolist())


def _snapshot_variables(ds, rec) -> None:
    """The body outline and shed wake at the snapshot times (snapshot, node | wake_slot), and
    [output] field_grid's velocity field (field_time, field_y, field_x); nothing without."""
    snaps = getattr(rec, "snapshots", [])
    if snaps:
        ts = np.array([t for t, _, _ in snaps])
        outl = np.stack([o for _, o, _ in snaps])
        wk = np.full((len(ts), max(max(len(w) for _, _, w in snaps), 1), 3), np.nan)
        for i, (_, _, w) in enumerate(snaps):
            wk[i, : len(w)] = w
        for k, a, long in (("outline_x", outl[..., 0], "body outline nodes, inertial x"),
                           ("outline_y", outl[..., 1], "body outline nodes, inertial y")):
            ds[k] = (("snapshot", "node"), a, {"units": "m", "long_name": long})
        for k, a, long in (("x", wk[..., 0], "shed vortex x (NaN: unused slot)"),
                           ("y", wk[..., 1], "shed vortex y (NaN: unused slot)"),
                           ("gamma", wk[..., 2], "shed vortex circulation")):
            ds[f"snapshot_wake_{k}"] = (("snapshot", "wake_slot"), a, {
                "units": "m2 s-1" if k == "gamma" else "m", "long_name": long})
        ds.coords["snapshot_time"] = ("snapshot", ts, {"units": "s",
                                      "long_name": "time of the snapshot"})
    fields = getattr(rec, "fields", [])
    if fields:
        xs, ys = rec.field_axes
        ds.coords["field_time"] = ("field_time", np.array([f[0] for f in fields]),
                                   {"units": "s", "long_name": FIELD_VARS["field_time"][1]})
        for k, a in (("field_x", xs), ("field_y", ys)):
            ds.coords[k] = (k, np.asarray(a, float), {"units": "m",
                            "long_name": FIELD_VARS[k][1]})
        for i, k in ((1, "field_u"), (2, "field_v")):
            ds[k] = (("field_time", "field_y", "field_x"), np.stack([f[i] for f in fields]),
                     {"units": "m s-1", "long_name": FIELD_VARS[k][1]})


WRITE_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EIO, errno.EFBIG, errno.EROFS})
"""The errors of a write that the disk refused (full, over quota, read-only, failing)."""

TMP_PREFIX = ".tmp-"
"""Temporaries of the atomic writes are ``.tmp-<pid>-<random><suffix>``: the writer's process
id in the name tells a live run's temporary from one a killed run left
(:func:`remove_stale`)."""


class WriteError(OSError):
    """An output the disk refused (:data:`WRITE_ERRNOS`): ``filename`` is the output's final
    name, ``strerror`` the cause. The command line reports it in one line (no traceback)."""

    def __str__(self) -> str:
        return f"{self.filename}: cannot write: {self.strerror}"


def is_write_error(exc: BaseException) -> bool:
    """Whether ``exc`` is a write the disk refused (full disk, I/O error...)."""
    return isinstance(exc, WriteError) or (isinstance(exc, OSError)
                                           and exc.errno in WRITE_ERRNOS)


def write_error(exc: OSError, path) -> WriteError:
    """``exc`` as a :class:`WriteError` naming ``path``."""
    if isinstance(exc, WriteError):
        return exc
    code = exc.errno or errno.EIO
    return WriteError(code, exc.strerror or os.strerror(code), str(path))


@contextmanager
def atomic_path(path: str | Path, suffix: str = ""):
    """A temporary path in ``path``'s folder to write to; on leaving the block without an
    exception it becomes ``path`` (mode 0644) by one rename, so a crash never leaves a
    half-written file under the final name. The temporary never outlives the block. A write
    the disk refuses (full, I/O error: :data:`WRITE_ERRNOS`) is raised as a
    :class:`WriteError` naming ``path``; ``path`` is then untouched."""
    path = Path(path)
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f"{TMP_PREFIX}{os.getpid()}-", suffix=suffix,
                                   dir=path.parent)
        os.close(fd)
        yield Path(tmp)
        os.chmod(tmp, 0o644)  # mkstemp creates 0600
        os.replace(tmp, path)
    except OSError as exc:
        if is_write_error(exc):
            raise write_error(exc, path) from exc
        raise
    finally:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)


LOCK_NAME = ".biofoil.lock"
"""The lock file of an output directory (:func:`directory_lock`)."""


@contextmanager
def directory_lock(folder: str | Path, command: str = "biofoil"):
    """Hold ``folder``'s lock (created with the folder if missing) for the block: one run at
    a time writes into an output directory. A second one raises a ConfigError naming the
    holder's process id. The lock is an ``flock`` on ``folder/.biofoil.lock``: the kernel
    drops it when its holder dies (even by SIGKILL), so a killed run never leaves it
    stale; the file is removed on release, and a folder made for the lock is removed
    again if it is left empty. Holding it, the temporaries of dead writers there are removed
    (:func:`remove_stale`). A lock the disk refuses (full) is a :class:`WriteError` naming
    it."""
    import shutil

    folder = Path(folder)
    lock = folder / LOCK_NAME
    created = not folder.exists()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd = _lock_fd(lock, command)
    except OSError as exc:  # a full disk refused the lock: nothing of this run stays
        if created:
            shutil.rmtree(folder, ignore_errors=True)
        raise write_error(exc, lock) if is_write_error(exc) else exc from None
    try:
        remove_stale(folder)  # a killed run's temporaries, now that no live run can own them
        yield lock
    finally:
        try:
            os.unlink(lock)
        except FileNotFoundError:
            pass
        os.close(fd)  # releases the flock
        if created:  # a folder made for the lock and left empty (the run wrote nothing)
            with suppress(OSError):
                folder.rmdir()


def _lock_fd(lock: Path, command: str) -> int:
    """An open descriptor holding the flock on ``lock``, with this process's id written in
    it (:func:`directory_lock`)."""
    import fcntl

    from .config import ConfigError

    while True:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.read(fd, 200).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise ConfigError(f"{lock.parent}: in use by another run (process {holder}, lock "
                              f"{lock}); wait for it to finish or choose another output "
                              "directory") from None
        try:  # the file may have been removed by its last holder between open and flock
            same = os.fstat(fd).st_ino == os.stat(lock).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()} ({command})\n".encode())
    except OSError:
        os.unlink(lock)
        os.close(fd)
        raise
    return fd


def tmp_owner(name: str) -> int | None:
    """The process id in a temporary's name ``.tmp-<pid>-...`` (None: none in it)."""
    rest = name[len(TMP_PREFIX):] if name.startswith(TMP_PREFIX) else ""
    pid, sep, _ = rest.partition("-")
    return int(pid) if sep and pid.isdigit() else None


def remove_stale(folder: str | Path) -> list[Path]:
    """Remove the temporaries (``.tmp-*``) a killed run's atomic writes left in ``folder``
    and return them: only those provably stale, whose writer (the process id in the name,
    :func:`tmp_owner`) is gone; a live process's are left alone. A temporary
    without a process id in its name (an older biofoil's) counts as stale."""
    gone = []
    for stale in Path(folder).glob(".tmp-*"):
        pid = tmp_owner(stale.name)
        if pid is None or not pid_alive(pid):
            stale.unlink(missing_ok=True)
            gone.append(stale)
    return gone


def pid_alive(pid: int) -> bool:
    """Whether process ``pid`` still exists and is not a zombie. (A pool worker the
    executor's own thread has already reaped stays "alive" to its multiprocessing.Process
    object, whose waitpid then fails: ask the OS instead.)"""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:  # a zombie (dead, not yet reaped: a killed run's worker whose reaper is slow) is gone
        stat = Path(f"/proc/{pid}/stat").read_text()
        return stat.rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return True


def write_bytes_atomic(path: str | Path, data, suffix: str = "", fsync: bool = False) -> Path:
    """Write ``data`` (bytes) to ``path`` atomically (:func:`atomic_path`)."""
    with atomic_path(path, suffix) as tmp, tmp.open("wb") as fh:
        fh.write(data)
        if fsync:
            fh.flush()
            os.fsync(fh.fileno())
    return Path(path)


def write_text_atomic(path: str | Path, text: str, suffix: str = "", fsync: bool = False) -> Path:
    """Write ``text`` to ``path`` atomically (:func:`atomic_path`); ``fsync`` also flushes it
    to disk before the rename."""
    return write_bytes_atomic(path, text.encode(), suffix, fsync)


def write_csv_atomic(path: str | Path, fieldnames, rows, **writer_options) -> Path:
    """Write dict ``rows`` as CSV with a header atomically (:func:`atomic_path`)."""
    import csv
    import io

    buf = io.StringIO(newline="")
    w = csv.DictWriter(buf, fieldnames=fieldnames, **writer_options)
    w.writeheader()
    w.writerows(rows)
    return write_bytes_atomic(path, buf.getvalue().encode(), ".csv")


def write_atomic_netcdf(ds, path: str | Path) -> Path:
    """Write ``ds`` (an xarray.Dataset or a :class:`biofoil.netcdf.Sheet`) to ``path`` as
    NetCDF (h5netcdf) atomically (:func:`atomic_path`). The
    file is made in memory and written by plain file calls: HDF5 never writes to the disk
    itself, so a full disk is one :class:`WriteError` (HDF5 failing mid-file used to crash
    the interpreter at exit)."""
    from .netcdf import Sheet, netcdf_bytes

    data = ds.to_bytes() if isinstance(ds, Sheet) else netcdf_bytes(ds)
    return write_bytes_atomic(path, data, ".nc")


def save_figure(fig, path: str | Path, **savefig_options) -> Path:
    """``fig.savefig`` to ``path`` atomically (:func:`atomic_path`; the temporary keeps the
    suffix, which names the format). The caller closes the figure."""
    path = Path(path)
    with atomic_path(path, path.suffix or ".png") as tmp:
        fig.savefig(tmp, **savefig_options)
    return path


def summary(rec, status: str = "completed", message: str = "") -> dict:
    """A one-object JSON summary of a run."""
    a = rec.arrays()
    c = rec.coefficients()
    n = len(a["time"])
    out = {"status": status, "message": message, "steps_recorded": n,
           "biofoil_version": __version__, "git_hash": git_hash(), "backend": rec.backend}
    if n:
        out.update({
            "t_end": float(a["time"][-1]), "x_end": float(a["x"][-1]),
            "y_end": float(a["y"][-1]), "theta_end": float(a["theta"][-1]),
            "cx_mean": float(c["cx"].mean()), "cy_mean": float(c["cy"].mean()),
            "cm_mean": float(c["cm"].mean()),
            "cy_max": float(c["cy"].max()), "cy_min": float(c["cy"].min()),
            "gamma_bound_end": float(a["gamma_bound"][-1]),
            "kelvin_max_abs": float(np.abs(a["gamma_bound"] + a["gamma_wake"]).max()),
            "max_iterations": int(a["iterations"].max()),
            "max_residual_normal": float(a["residual_normal"].max()),
            "max_residual_kutta": float(a["residual_kutta"].max()),
            "n_vortices": int(a["n_vortices"][-1]) + 1,
            "vortices_moved_out_of_body": int(rec.vortices_moved),
            "wake_fallback_steps": int(a["wake_fallback"].sum()),
            "vortices_merged": int(rec.vortices_merged),
        })
        if getattr(rec, "n_ambient", 0):  # [flow] (sim.ambient)
            out["ambient_vortices"] = int(rec.n_ambient)
        out.update(getattr(rec, "flow_attrs", {}))
        if "theta_te" in a:
            out.update({"speed_end": float(np.hypot(a["u"][-1], a["v"][-1])),
                        "heading_end_deg": float(np.degrees(np.arctan2(a["v"][-1],
                                                                       a["u"][-1]))),
                        "span": float(rec.span)})
            out.update(rec.swimming())
    return out


def strict(obj):
    """``obj`` with every non-finite number replaced by None (JSON null) and NumPy scalars and
    arrays made plain Python, so that it serialises as strict JSON (RFC 8259 has no NaN)."""
    if isinstance(obj, dict):
        return {k: strict(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple | np.ndarray):
        return [strict(v) for v in obj]
    if isinstance(obj, bool | np.bool_):
        return bool(obj)
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        return float(obj) if np.isfinite(obj) else None
    return obj


def json_text(obj, indent: int | None = None) -> str:
    """Strict JSON of ``obj`` (:func:`strict`: a missing or non-finite number is null)."""
    return json.dumps(strict(obj), indent=indent, allow_nan=False)
