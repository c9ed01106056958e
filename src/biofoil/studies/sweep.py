"""Training data: trailing-edge deflection-schedule sweeps (the paper's Figs. 7 and 9, Eqs. 9-12)
run on a local process pool or a Dask cluster (:mod:`biofoil.studies.batch`), resumable, one
file per finished case.

A case is three commanded angles (theta_TE,i-1, theta_TE,i, theta_TE,i+1) reached by linear
ramps at the command times t_{i-1}, t_i, t_{i+1} (Delta_T2 apart; from 0 one Delta_T2 before
the first), an initial speed, and the vehicle of the base case. The state is recorded at
t_{i-1}, t_i, t_{i+1} and t_i + Delta_T1. Features (Eqs. 10-12), all at t_i:

    dx_bar, dy_bar = (displacement from t_i to t_i + Delta_T1, in body axes at t_i) / (V Delta_T1)
    dtheta         = theta_i - theta_{i-1}                                  (Eq. 11)
    k              = (theta_TE,i - theta_TE,i-1) c / (V Delta_T2)           (Eq. 12)
    target         = theta_TE,i+1

Body axes here: x_b along the chord from the nose toward the tail, so a vehicle moving
forward has dx_bar near -1, as the paper's Fig. 9 shows.

Mirror symmetry: negating every angle of a case mirrors the motion about the initial path
(y -> -y, theta -> -theta), so each mirrored pair is simulated once and the other derived
(dy_bar, dtheta, k, target and the angles change sign). The (0, 0, 0) case is its own
mirror: the paper's 7^3 = 343 schedules leave (343 + 1) / 2 = 172 unique simulations.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from .. import __version__
from ..defaults import PAPER
from ..io import json_text
from . import batch

FORMAT = 1  # case-file format version


@dataclass(frozen=True)
class SweepSpec:
    """Everything shared by the cases of a sweep (the paper's values by default)."""

    t_cmd0: float = PAPER.t_cmd0  # t_{i-1} [s]
    dt2: float = PAPER.dt2        # Delta_T2 [s], spacing of the commands
    dt1: float = PAPER.dt1        # Delta_T1 [s], look-ahead of Eq. 10
    dt: float = PAPER.dt          # solver time step [s]
    n_panels: int = PAPER.n_panels
    chord: float = PAPER.chord
    base: dict = field(default_factory=dict)  # extra case-file sections ([vehicle], [solver]...)

    @property
    def times(self) -> tuple[float, float, float, float]:
        """(t_{i-1}, t_i, t_{i+1}, t_i + Delta_T1)."""
        t0 = self.t_cmd0
        return (t0, t0 + self.dt2, t0 + 2 * self.dt2, t0 + self.dt2 + self.dt1)

    def key(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class CaseSpec:
    prev_deg: float
    cur_deg: float
    next_deg: float
    speed: float = 1.0
    t_cmd0: float | None = None  # None: the sweep's

    @property
    def case_id(self) -> str:
        t = "" if self.t_cmd0 is None else f"_t{self.t_cmd0:.6g}"
        return (f"te{self.prev_deg:+.6g}_{self.cur_deg:+.6g}_{self.next_deg:+.6g}"
                f"_v{self.speed:.6g}{t}")

    def mirrored(self) -> CaseSpec:
        """All angles negated (a zero stays +0.0, so the case id is unique)."""
        return CaseSpec(_neg(self.prev_deg), _neg(self.cur_deg), _neg(self.next_deg),
                        self.speed, self.t_cmd0)

    def canonical(self) -> tuple[CaseSpec, bool]:
        """(the case of the mirrored pair that is simulated, whether self is its mirror).
        The canonical one has its first non-zero angle positive."""
        for a in (self.prev_deg, self.cur_deg, self.next_deg):
            if a != 0:
                return (self, False) if a > 0 else (self.mirrored(), True)
        return self, False


def _neg(a: float) -> float:
    return -a if a != 0 else 0.0


def paper_cases(step_deg: float = PAPER.sweep_step_deg,
                max_deg: float = PAPER.max_te_deg) -> list[CaseSpec]:
    """The paper's sweep: each angle in -30..30 deg by 10 -> 343 schedules."""
    a = np.arange(-max_deg, max_deg + 1e-9, step_deg)
    return [CaseSpec(float(p), float(c), float(n)) for p in a for c in a for n in a]


def random_cases(n: int, seed: int, max_deg: float = PAPER.max_te_deg, speeds=(0.5, 1.5),
                 t_cmd0=(0.35, 0.65)) -> list[CaseSpec]:
    """``n`` random schedules (angles uniform in +-max_deg, rounded to 0.01 deg), initial speeds
    uniform in ``speeds`` and first command times uniform in ``t_cmd0``; reproducible from
    ``seed`` (numpy PCG64)."""
    rng = np.random.default_rng(seed)
    ang = np.round(rng.uniform(-max_deg, max_deg, size=(n, 3)), 2)
    v = np.round(rng.uniform(*speeds, size=n), 4)
    t0 = np.round(rng.uniform(*t_cmd0, size=n), 4)
    return [CaseSpec(float(a), float(b), float(c), float(s), float(t))
            for (a, b, c), s, t in zip(ang, v, t0, strict=True)]


def setup(o) -> tuple[SweepSpec, list[CaseSpec]]:
    """``biofoil sweep``'s spec and cases from its options (a
    :class:`biofoil.options.SweepOptions`): --paper's or --random's schedules on the base
    case's tables. Every case to simulate is parsed as a case file now, so that a bad base
    or a case beyond the vehicle's limits fails before anything is written (one ConfigError
    naming the case, and --max-deg when it is beyond the vehicle's max_te_deg)."""
    from ..config import ConfigError, parse_case

    spec = SweepSpec(o.t_cmd0, o.dt2, o.dt1, o.dt, o.n_panels,
                     o.base_tables.get("body", {}).get("chord", PAPER.chord), o.base_tables)
    cases = paper_cases() if o.paper else random_cases(o.random, o.seed, max_deg=o.max_deg,
                                                       t_cmd0=o.t_cmd0_range)
    first = parse_case(case_dict(spec, cases[0]), f"{o.base}" if o.base else "sweep case")
    lim = first.vehicle.max_te_deg
    if not o.paper and o.max_deg > lim:
        raise ConfigError(f"--max-deg: {o.max_deg:g} deg is beyond the vehicle's "
                          f"vehicle.max_te_deg = {lim:g}" + ("" if o.base else
                                                            " (a --base case may raise it)"))
    for cid, c in plan(cases).canonical.items():
        parse_case(case_dict(spec, c), f"sweep case {cid}")
    return spec, cases


def provenance(o) -> dict:
    """The command line and version that made a sweep (kept in sweep.json and cases.nc)."""

    return {"command": "biofoil sweep " + ("--paper" if o.paper else f"--random {o.random} "
                                             f"--seed {o.seed}"), "biofoil_version": __version__}


# --------------------------------------------------------------------------------------------
# One case
# --------------------------------------------------------------------------------------------
def case_dict(spec: SweepSpec, case: CaseSpec) -> dict:
    """The free-swimming case file (as a dict) of one training case."""
    t0 = spec.t_cmd0 if case.t_cmd0 is None else case.t_cmd0
    times = [t0 - spec.dt2, t0, t0 + spec.dt2, t0 + 2 * spec.dt2]
    d = json.loads(json.dumps(spec.base))  # deep copy
    d.setdefault("body", {}).update({"n_panels": spec.n_panels, "chord": spec.chord})
    d.setdefault("initial", {})["speed"] = case.speed
    d["schedule"] = {"times": times, "theta_te_deg": [0.0, case.prev_deg, case.cur_deg,
                                                      case.next_deg]}
    sol = d.setdefault("solver", {})
    sol.update({"dt": spec.dt, "t_end": t0 + spec.dt2 + spec.dt1})
    d.setdefault("output", {})["n_snapshots"] = 0
    return d


def simulate(spec: SweepSpec, case: CaseSpec) -> dict:
    """Run one case; returns the record (states at the four times, features, status)."""
    from ..config import parse_case
    from ..sim.freeswim import run_free
    from ..sim.simulation import SimulationDiverged

    t0 = spec.t_cmd0 if case.t_cmd0 is None else case.t_cmd0
    times = (t0, t0 + spec.dt2, t0 + 2 * spec.dt2, t0 + spec.dt2 + spec.dt1)
    out = {"format": FORMAT, "case_id": case.case_id, "case": asdict(case), "status": "ok",
           "error": "", "mirrored_from": ""}
    start = time.perf_counter()
    try:
        rec = run_free(parse_case(case_dict(spec, case), case.case_id))
        out["wake_fallback_steps"] = int(np.sum(rec.wake_fallback))
        out["backend"] = rec.backend
    except SimulationDiverged as exc:
        out.update({"status": "failed", "error": str(exc)})
        out["wall_s"] = time.perf_counter() - start
        return out
    a = rec.arrays()
    states = {}
    for name, t in zip(("prev", "cur", "next", "end"), times, strict=True):
        # the nearest instant: its state is before the command given at t acts (docs/sweep.md)
        i = int(np.argmin(np.abs(a["time"] - t)))
        if abs(a["time"][i] - t) > 0.5 * spec.dt:
            raise RuntimeError(f"{case.case_id}: no record at t = {t}")
        states[name] = {k: float(a[k][i]) for k in ("time", "x", "y", "theta", "u", "v",
                                                    "omega", "theta_te")}
    out["states"] = states
    out["features"] = features(states, spec, case)
    out["wall_s"] = time.perf_counter() - start
    return out


def features(states: dict, spec: SweepSpec, case: CaseSpec) -> dict:
    """Eqs. 10-12 from the recorded states (see the module docstring)."""
    cur, end, prev = states["cur"], states["end"], states["prev"]
    V = float(np.hypot(cur["u"], cur["v"]))
    th = cur["theta"]
    d = np.array([end["x"] - cur["x"], end["y"] - cur["y"]])
    c, s = np.cos(th), np.sin(th)
    dxb, dyb = c * d[0] + s * d[1], -s * d[0] + c * d[1]   # body axes at t_i
    scale = V * spec.dt1
    return {"speed": V, "dx": float(dxb), "dy": float(dyb), "dx_bar": float(dxb / scale),
            "dy_bar": float(dyb / scale), "dtheta_deg": float(np.degrees(th - prev["theta"])),
            "k": float(np.radians(case.cur_deg - case.prev_deg) * spec.chord
                       / (V * spec.dt2)),
            "theta_te_prev_deg": case.prev_deg, "theta_te_deg": case.cur_deg,
            "theta_te_next_deg": case.next_deg}


def mirror_record(rec: dict, case: CaseSpec) -> dict:
    """The record of the mirrored case derived from a simulated one (y, theta, v, omega and
    every angle change sign; x, u and the speed do not)."""
    out = json.loads(json.dumps(rec))
    out["case_id"] = case.case_id
    out["case"] = asdict(case)
    out["mirrored_from"] = rec["case_id"]
    if rec["status"] != "ok":
        return out
    for st in out["states"].values():
        for k in ("y", "theta", "v", "omega", "theta_te"):
            st[k] = -st[k]
    f = out["features"]
    for k in ("dy", "dy_bar", "dtheta_deg", "k", "theta_te_prev_deg", "theta_te_deg",
              "theta_te_next_deg"):
        f[k] = -f[k] if f[k] != 0 else 0.0
    return out


# --------------------------------------------------------------------------------------------
# Files: one per simulated case, written atomically, checksummed (studies.batch job files)
# --------------------------------------------------------------------------------------------
def write_case_file(path: Path, rec: dict) -> None:
    """Atomic write (temporary file in the same folder, fsync, rename) with a checksum."""
    batch.write_record(path, rec)


def read_case_file(path: Path) -> dict | None:
    """The record, or None if missing, half-written, corrupted or of another format."""
    return batch.read_record(path, FORMAT)


# --------------------------------------------------------------------------------------------
# The sweep
# --------------------------------------------------------------------------------------------
def case_record(spec: SweepSpec, case: CaseSpec) -> dict:
    """The record of one canonical case, a failing case recorded as failed (the batch's job)."""
    try:
        rec = simulate(spec, case)
    except Exception as exc:  # a failing case is recorded, the others go on
        rec = {"format": FORMAT, "case_id": case.case_id, "case": asdict(case),
               "status": "failed", "error": f"{exc.__class__.__name__}: {exc}",
               "mirrored_from": ""}
    rec["key"] = case_key(spec, case)
    return rec


def case_key(spec: SweepSpec, case: CaseSpec) -> dict:
    """Everything that makes a case's record: the sweep's spec (its base case file's tables
    included), the case and the biofoil version. A record with another key is run again."""
    return json.loads(json_text({"spec": spec.key(), "case": asdict(case),
                                 "biofoil_version": __version__}))


def finished_test(spec: SweepSpec, p: Plan):
    """The test of a case file that may be reused: status ok and made from the same key."""
    keys = {case_path(Path(), cid).name: case_key(spec, c) for cid, c in p.canonical.items()}

    def finished(path: Path) -> bool:
        rec = read_case_file(path)
        return (rec is not None and rec["status"] == "ok"
                and rec.get("key") == keys.get(Path(path).name))

    return finished



@dataclass
class Plan:
    """Which canonical cases a sweep simulates and which table rows derive from them."""

    cases: list[CaseSpec]                       # every requested case (table rows)
    canonical: dict[str, CaseSpec]              # case_id -> simulated case
    source: dict[str, tuple[str, bool]]         # row case_id -> (canonical id, mirrored)


def plan(cases: list[CaseSpec]) -> Plan:
    canon: dict[str, CaseSpec] = {}
    src: dict[str, tuple[str, bool]] = {}
    for c in cases:
        cc, mirrored = c.canonical()
        canon.setdefault(cc.case_id, cc)
        src[c.case_id] = (cc.case_id, mirrored)
    return Plan(cases, canon, src)


def case_path(out_dir: Path, case_id: str) -> Path:
    return Path(out_dir) / "cases" / f"{case_id}.json"


def status(out_dir: Path, cases: list[CaseSpec] | None = None) -> dict:
    """done / failed / left of a sweep directory (the plan is read from its sweep.json)."""
    out_dir = Path(out_dir)
    if cases is None:
        meta = json.loads((out_dir / "sweep.json").read_text())
        cases = [CaseSpec(**c) for c in meta["cases"]]
    p = plan(cases)
    done = failed = left = 0
    for cid in p.canonical:
        rec = read_case_file(case_path(out_dir, cid))
        if rec is None:
            left += 1
        elif rec["status"] == "ok":
            done += 1
        else:
            failed += 1
    return {"simulations": len(p.canonical), "done": done, "failed": failed, "left": left,
            "table_rows": len(cases)}


def read_status(out_dir: Path) -> dict:
    """:func:`status` of a sweep directory; a ConfigError when it is none or its sweep.json is
    corrupt (``biofoil sweep --status``)."""
    from ..config import ConfigError

    out_dir = Path(out_dir)
    if not (out_dir / "sweep.json").is_file():
        raise ConfigError(f"{out_dir}: not a sweep directory (no sweep.json)")
    try:
        return status(out_dir)
    except (ValueError, KeyError, TypeError) as exc:
        raise ConfigError(f"{out_dir / 'sweep.json'}: corrupt sweep file "
                          f"({exc.__class__.__name__}: {exc})") from None


def failures(out_dir: Path, cases: list[CaseSpec]) -> list[tuple[str, str]]:
    """(case id, error) of each simulation of ``cases`` that ran and failed."""
    out = []
    for cid in plan(cases).canonical:
        rec = read_case_file(case_path(out_dir, cid))
        if rec is not None and rec.get("status") != "ok":
            out.append((cid, rec.get("error", "")))
    return out


def run_sweep(cases: list[CaseSpec], spec: SweepSpec, out_dir: Path, workers: int | None = None,
              scheduler: str | None = None, progress=None, provenance: dict | None = None) -> dict:
    """Simulate the canonical cases not yet finished (failed ones are retried), then build the
    table. ``workers`` = 0 runs serially in this process; ``scheduler`` ('tcp://host:port' or
    a dask Client) runs on a Dask cluster."""
    batch.check_scheduler(scheduler)  # before any file is written
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    p = plan(cases)
    meta = {"spec": spec.key(), "cases": [asdict(c) for c in cases],
            "provenance": provenance or {}}
    meta_path = out_dir / "sweep.json"
    if meta_path.exists():
        old = json.loads(meta_path.read_text())
        if old.get("spec") != meta["spec"] or old.get("cases") != meta["cases"]:
            raise ValueError(f"{out_dir}: holds a different sweep (spec or cases differ); "
                             "use another output directory")
    else:
        _write_json_atomic(meta_path, meta)
    jobs = [batch.Job((spec, c), case_path(out_dir, cid)) for cid, c in p.canonical.items()]
    finished = finished_test(spec, p)
    reused = sum(finished(case_path(out_dir, cid)) for cid in p.canonical)
    try:
        batch.run_batch(case_record, jobs, workers, scheduler, progress, finished=finished)
    except KeyboardInterrupt:  # Ctrl-C or SIGTERM: the table of what finished, then stop
        build_table(out_dir, p, spec, provenance or {})
        raise
    return {**build_table(out_dir, p, spec, provenance or {}), "reused": reused}


def _write_json_atomic(path: Path, obj) -> None:
    from ..io import write_text_atomic

    write_text_atomic(path, json_text(obj, indent=1), suffix=".json")


COLUMNS = ["case_id", "theta_te_prev_deg", "theta_te_deg", "theta_te_next_deg", "speed",
           "initial_speed", "t_cmd0", "dx_bar", "dy_bar", "dx", "dy", "dtheta_deg", "k",
           "status", "mirrored_from", "error"]


def build_table(out_dir: Path, p: Plan, spec: SweepSpec, provenance: dict) -> dict:
    """cases.nc and cases.csv: one row per requested case (mirrored ones derived) whose case
    file is current (:func:`case_key`: a stale one counts as not run)."""

    import xarray as xr

    rows, backends = [], set()
    for c in p.cases:
        cid, mirrored = p.source[c.case_id]
        rec = read_case_file(case_path(out_dir, cid))
        if rec is None or rec.get("key") != case_key(spec, p.canonical[cid]):
            continue
        backends.add(rec.get("backend", "numba"))
        if mirrored:
            rec = mirror_record(rec, c)
        f = rec.get("features", {})
        rows.append({
            "case_id": c.case_id, "theta_te_prev_deg": c.prev_deg, "theta_te_deg": c.cur_deg,
            "theta_te_next_deg": c.next_deg, "speed": f.get("speed", np.nan),
            "initial_speed": c.speed,
            "t_cmd0": spec.t_cmd0 if c.t_cmd0 is None else c.t_cmd0,
            "dx_bar": f.get("dx_bar", np.nan), "dy_bar": f.get("dy_bar", np.nan),
            "dx": f.get("dx", np.nan), "dy": f.get("dy", np.nan),
            "dtheta_deg": f.get("dtheta_deg", np.nan), "k": f.get("k", np.nan),
            "status": rec["status"], "mirrored_from": rec.get("mirrored_from", ""),
            "error": rec.get("error", "")})
    from ..io import write_csv_atomic

    write_csv_atomic(out_dir / "cases.csv", COLUMNS, rows)
    units = {"theta_te_prev_deg": "deg", "theta_te_deg": "deg", "theta_te_next_deg": "deg",
             "speed": "m s-1", "initial_speed": "m s-1", "t_cmd0": "s", "dx_bar": "1",
             "dy_bar": "1", "dx": "m", "dy": "m", "dtheta_deg": "deg", "k": "1"}
    longs = {"speed": "vehicle speed V at t_i", "dx_bar": "Eq. 10a, body axes at t_i",
             "dy_bar": "Eq. 10b, body axes at t_i", "dtheta_deg": "Eq. 11, theta_i - theta_i-1",
             "k": "Eq. 12, (theta_TE,i - theta_TE,i-1) c / (V Delta_T2)",
             "theta_te_next_deg": "target theta_TE,i+1"}
    ds = xr.Dataset()
    for col in COLUMNS:
        vals = [r[col] for r in rows]
        if col in units:
            ds[col] = ("case", np.asarray(vals, dtype=float),
                       {"units": units[col], "long_name": longs.get(col, col)})
        else:
            ds[col] = ("case", np.asarray(vals, dtype=str), {"long_name": col})
    from ..io import git_hash

    ds.attrs.update({"title": "biofoil training sweep", "spec": json.dumps(spec.key()),
                     "biofoil_version": __version__, "git_hash": git_hash(),
                     "provenance": json.dumps(provenance),
                     "backend": ",".join(sorted(backends))})
    from ..io import write_atomic_netcdf

    write_atomic_netcdf(ds, out_dir / "cases.nc")
    st = status(out_dir, p.cases)
    return {**st, "rows": len(rows), "backend": ",".join(sorted(backends))}
