"""The point-to-point benchmark through a von Karman street (issue [flow] part 6), after
Gunnarson et al. 2021 (Nature Communications 12:7143): the self-propelled vehicle swims at
V = 0.8 U through water flowing at U along +x that carries a von Karman street, from a start
on one side of the street to a target on the other; an episode succeeds when the vehicle's
centre of mass comes within ``success_c`` chords of the target before the time limit --
``biofoil benchmark street``. docs/flow.md "Navigating through a vortex street" gives the
design and the results.

Every controller flies the same episodes: episode i's start, target and street phase are
drawn from ``numpy.random.default_rng(SeedSequence([seed, i]))``, so resume, the local pool
and Dask give the same episodes. Run like the other studies (:mod:`biofoil.studies.batch`):
one atomic checksummed record per (controller, episode), resumable; the table, summary and
figure by :mod:`biofoil.studies.street_report`.
"""

from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from .. import __version__
from ..config import ConfigError
from ..defaults import PAPER
from ..io import json_text
from . import batch

FORMAT = 1
MAX_EPISODES = 10_000
TRACK_DT = 0.05         # [s] between the track points kept in a record (the figures)


@dataclass(frozen=True)
class StreetSpec:
    """The benchmark's flow, vehicle and geometry (lengths in chords c = ``chord``).

    The water flows at U = ``speed`` / ``speed_ratio`` along +x (``current`` false: still
    water, the harness's check without a current; ``street`` false: no street, the control
    experiment). The street: von Karman, along +x, its
    spacing a = ``spacing_c`` c, row distance b = ``row_ratio`` a (Karman's stable 0.281),
    circulation set so that Lamb's drift relative to the water is ``drift_ratio`` U, ``count``
    vortices a row, centred on y = 0 and shifted along x by the episode's phase. The start
    and the target lie ``width_c`` apart across the street, the start->target direction
    ``angle_deg`` from +x (downstream), each drawn uniformly in a disc of ``disc_c``."""

    speed: float = 0.8            # V, through the water (the speed loop's target) [m/s]
    speed_ratio: float = 0.8      # V / U (Gunnarson's)
    current: bool = True
    street: bool = True           # false: the current alone (the control experiment)
    chord: float = PAPER.chord
    spacing_c: float = 8.5        # a / c
    row_ratio: float = 0.281      # b / a
    drift_ratio: float = 0.15     # Lamb's drift / U
    count: int = 8                # vortices a row
    width_c: float = 6.0          # start-target distance across the street / c
    angle_deg: float = 35.0       # start->target direction from +x
    disc_c: float = 1.0
    success_c: float = 1.0
    overshoot_c: float = 3.0      # the path goes on past the target (navigate ends there)
    limit_factor: float = 2.5     # time limit / (L / g), g the crabbing ground speed
    n_panels: int = PAPER.n_panels
    dt: float = 0.004
    core_c: float = PAPER.core_c  # the Krasny core of every free vortex, shed and ambient / c
    frequency_hz: float = 1.5     # the gait the speed loop retunes (examples/swim_tail_beat)
    amplitude_deg: float = 15.0
    sampling_s: float = PAPER.sampling_s
    lookahead_s: float = PAPER.lookahead_s

    @property
    def flow_speed(self) -> float:
        """U [m/s] (the street's strength is set by it, with or without the current)."""
        return self.speed / self.speed_ratio

    @property
    def circulation(self) -> float:
        """|Gamma| [m^2/s] whose infinite street drifts at drift_ratio U relative to the water:
        u = (Gamma / 2 a) tanh(pi b / a) (Lamb, Hydrodynamics, 1932, art. 156), inverted."""
        a = self.spacing_c * self.chord
        b = self.row_ratio * a
        return 2.0 * a * self.drift_ratio * self.flow_speed / math.tanh(math.pi * b / a)

    def ground_speed(self) -> float:
        """g [m/s]: the ground speed along the start->target direction beta of a swimmer
        crabbing at V through the current U (the velocity triangle of Zermelo's problem,
        Zermelo 1931, ZAMM 11:114): g = U cos beta + sqrt(V^2 - U^2 sin^2 beta); V without a
        current."""
        if not self.current:
            return self.speed
        U, V, b = self.flow_speed, self.speed, math.radians(self.angle_deg)
        return U * math.cos(b) + math.sqrt(V * V - (U * math.sin(b)) ** 2)


QUICK = {"n_panels": 20, "dt": 0.005, "width_c": 3.0, "disc_c": 0.5, "count": 6,
         "spacing_c": 6.0}


@dataclass(frozen=True)
class Episode:
    """One episode: its index, its own seed, the start and target [m], the street's phase
    (its shift along x in spacings, [0, 1)) and the side the start is on (-1: y < 0)."""

    index: int
    seed: int
    start: tuple[float, float]
    target: tuple[float, float]
    phase: float
    side: int

    @property
    def distance(self) -> float:
        return math.dist(self.start, self.target)


def episodes(spec: StreetSpec, seed: int, n: int) -> list[Episode]:
    """The first ``n`` episodes of ``seed``: episode i from default_rng(SeedSequence([seed,
    i])), so that it does not depend on how many are drawn. Start and target: the nominal
    points (0, side W / 2) and (W / tan beta, -side W / 2) plus a uniform draw in a disc of
    ``disc_c`` each (r = R sqrt(u)); the side is +-1 with equal odds (beta mirrored with it,
    so the target is always downstream)."""
    c, W = spec.chord, spec.width_c * spec.chord
    beta = math.radians(spec.angle_deg)
    out = []
    for i in range(n):
        ss = np.random.SeedSequence([seed, i])
        rng = np.random.default_rng(ss)
        side = 1 if rng.random() < 0.5 else -1
        phase = float(rng.random())
        offs = []
        for _ in range(2):
            r, t = spec.disc_c * c * math.sqrt(rng.random()), 2.0 * math.pi * rng.random()
            offs.append((r * math.cos(t), r * math.sin(t)))
        x0, x1 = 0.0, W / math.tan(beta)
        start = (x0 + offs[0][0], side * W / 2 + offs[0][1])
        target = (x1 + offs[1][0], -side * W / 2 + offs[1][1])
        out.append(Episode(i, int(ss.generate_state(1)[0]), start, target, phase, side))
    return out


def street_table(spec: StreetSpec, ep: Episode) -> dict:
    """The episode's [flow.street] (config.flow.Street)."""
    a = spec.spacing_c * spec.chord
    xm = 0.5 * (ep.start[0] + ep.target[0]) + (ep.phase - 0.5) * a
    return {"kind": "von-karman", "circulation": spec.circulation, "spacing": a,
            "row_distance": spec.row_ratio * a, "count": spec.count, "centre": [xm, 0.0],
            "direction_deg": 0.0}


def time_limit(spec: StreetSpec, ep: Episode) -> float:
    """``limit_factor`` x the straight distance / the crabbing ground speed [s]."""
    return spec.limit_factor * ep.distance / spec.ground_speed()


def waypoints(spec: StreetSpec, ep: Episode) -> list[list[float]]:
    """The path: the straight line start -> target continued ``overshoot_c`` past the target
    (three collinear waypoints, so the spline is that line). navigate() ends a run when the
    vehicle's projection reaches the path's end: ending at the target would stop a vehicle
    the moment it came abreast of it, still closing in (a pursuit in a current is closest
    downstream of the target), so the path goes on and the run ends that far past it."""
    d = np.subtract(ep.target, ep.start)
    end = np.asarray(ep.target) + spec.overshoot_c * spec.chord * d / np.hypot(*d)
    return [list(ep.start), list(ep.target), end.tolist()]


def case_dict(spec: StreetSpec, ep: Episode) -> dict:
    """The episode's navigation case: the path start -> target (:func:`waypoints`), the
    vehicle at the start heading for the target at V through the water, the tail-beat gait
    with ITTC-57 drag and the speed loop at V, the street (and the current)."""
    heading = math.degrees(math.atan2(ep.target[1] - ep.start[1], ep.target[0] - ep.start[0]))
    flow = {"street": street_table(spec, ep)} if spec.street else {}
    if spec.current:
        flow["current"] = [spec.flow_speed, 0.0]
    t_max = time_limit(spec, ep)
    return {"body": {"n_panels": spec.n_panels},
            "waypoints": {"points": waypoints(spec, ep)},
            "initial": {"x": ep.start[0], "y": ep.start[1], "speed": spec.speed,
                        "heading_deg": heading},
            "gait": {"kind": "tail-beat", "frequency_hz": spec.frequency_hz,
                     "amplitude_deg": spec.amplitude_deg},
            "drag": {"model": "ittc57"}, "flow": flow,
            "navigation": {"sampling_s": spec.sampling_s, "lookahead_s": spec.lookahead_s,
                           "max_time_s": t_max, "speed": spec.speed},
            "solver": {"dt": spec.dt, "core_c": spec.core_c,
                       "max_steps": int(math.ceil(t_max / spec.dt)) + 10},
            "output": {"n_snapshots": 0}}


def build_controller(case, name: str, target=None, key: str = "--controllers"):
    """``name`` built as control.navigation.case_controller builds a case's controller under
    a gait (its gait defaults, max_te the bias the gait leaves), without the case naming it;
    the naive one is given the ``target`` [m] to point at."""
    from ..control.protocol import ControllerContext, make_controller
    from ..control.speed import GAIT_OPTIONS, case_steering_limit

    ctx = replace(ControllerContext.from_case(case), max_te=case_steering_limit(case))
    opts = dict(GAIT_OPTIONS.get(name, {}))
    if name == "naive" and target is not None:
        opts.update(target_x=float(target[0]), target_y=float(target[1]))
    return make_controller(name, ctx, opts, key)


# --------------------------------------------------------------------------------------------
# One episode (the batch's job)
# --------------------------------------------------------------------------------------------
def outcome(spec: StreetSpec, ep: Episode, a: dict, limit: float) -> dict:
    """Success and times from a run's recorded arrays ``a`` (time, x, y): the first step
    within ``success_c`` of the target is the arrival; time_s is its time, else the time the
    run ended; final_distance_c the distance at the end."""
    t, x, y = a["time"], a["x"], a["y"]
    c = spec.chord
    if len(t) == 0:
        return {"success": False, "time_s": 0.0, "final_distance_c": ep.distance / c,
                "min_distance_c": ep.distance / c, "arrival_s": None, "duration_s": 0.0}
    d = np.hypot(x - ep.target[0], y - ep.target[1]) / c
    hit = np.flatnonzero(d <= spec.success_c)
    arrival = float(t[hit[0]]) if len(hit) else None
    return {"success": arrival is not None, "arrival_s": arrival,
            "time_s": arrival if arrival is not None else float(t[-1]),
            "final_distance_c": float(d[-1]), "min_distance_c": float(d.min()),
            "duration_s": float(t[-1]), "limit_s": limit}


def track(a: dict) -> dict:
    """The recorded centre of mass every TRACK_DT [s] (inertial m), for the figures."""
    t = a["time"]
    if len(t) == 0:
        return {"t": [], "x": [], "y": []}
    dt = float(t[1] - t[0]) if len(t) > 1 else TRACK_DT
    k = max(1, int(round(TRACK_DT / dt)))
    idx = np.unique(np.r_[np.arange(0, len(t), k), len(t) - 1])
    return {k_: np.round(a[s][idx], 4).tolist() for k_, s in (("t", "time"), ("x", "x"),
                                                               ("y", "y"))}


def simulate(spec: StreetSpec, ep: Episode, controller: str) -> dict:
    """Fly one episode; its record. A run that diverges (a vortex through the body, a solver
    failure) is a failed episode with the cause in ``note``; arrival before it still counts."""
    import time
    import warnings

    from ..config import parse_case
    from ..control.navigation import Path2D, navigate
    from ..sim.clock import SimulationDiverged

    case = parse_case(case_dict(spec, ep), f"street episode {ep.index}")
    ctrl = build_controller(case, controller, ep.target)
    nav = case.navigation
    limit = nav.max_time_s
    t0 = time.perf_counter()
    note, end = "", ""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = navigate(case, Path2D(case.waypoints.points), ctrl, nav.sampling_s,
                           nav.lookahead_s, limit)
        a = res.record.arrays()
        end = "past the target" if res.completed else "time limit"
    except SimulationDiverged as exc:
        a = exc.record.arrays() if exc.record is not None else {"time": np.zeros(0)}
        end, note = "diverged", f"diverged: {exc}"
    out = outcome(spec, ep, a, limit)
    if end == "diverged" and out["success"]:
        note += " (after the arrival)"
    return {"format": FORMAT, "status": "ok", "controller": controller, "episode": ep.index,
            **out, "end": end, "note": note, "limit_s": limit,
            "wall_s": time.perf_counter() - t0, "track": track(a) if len(a["time"]) else {}}


def episode_record(spec: StreetSpec, ep: Episode, controller: str, key: dict) -> dict:
    """The record of one episode, an error other than a divergence recorded as failed (run
    again on resume): the batch's job."""
    try:
        rec = simulate(spec, ep, controller)
    except Exception as exc:
        rec = {"format": FORMAT, "status": "failed", "controller": controller,
               "episode": ep.index, "error": f"{exc.__class__.__name__}: {exc}"}
    rec["key"] = key
    return rec


def fingerprint(controller: str) -> str:
    """SHA-256 of the files that set a controller's behaviour (studies.errormap's, and the
    naive controller's module)."""
    import hashlib

    from ..control import naive
    from .errormap import controller_fingerprint

    if controller == "naive":
        return hashlib.sha256(b"naive" + Path(naive.__file__).read_bytes()).hexdigest()
    return controller_fingerprint(controller)


# fields added after records were made, left out of the keys at these values (what those
# records were made with), so that the records stay current
LATE_DEFAULTS = {"street": True}


def spec_dict(spec: StreetSpec) -> dict:
    """The spec as it enters the keys and DIR/options.json (LATE_DEFAULTS left out)."""
    return {k: v for k, v in asdict(spec).items()
            if not (k in LATE_DEFAULTS and v == LATE_DEFAULTS[k])}


def episode_key(spec: StreetSpec, ep: Episode, controller: str, prints: dict) -> dict:
    """What makes an episode's record (code: batch.code_fingerprint); another key flies again."""
    import json

    return json.loads(json_text({"spec": spec_dict(spec), "episode": asdict(ep),
                                 "controller": controller, "controller_sha256":
                                 prints[controller], "code_sha256": batch.code_fingerprint(),
                                 "biofoil_version": __version__}))


# --------------------------------------------------------------------------------------------
# Options and the benchmark
# --------------------------------------------------------------------------------------------
def _safe(name: str) -> str:
    return re.sub(r"[^\w.-]", "_", name)


def check_options(controllers: str, episodes_n: int, seed: int, quick: bool = False,
                  workers: int | None = None, scheduler: str | None = None,
                  current: bool = True, street: bool = True) -> tuple[StreetSpec, list[str]]:
    """The spec and controllers from ``biofoil benchmark street``'s options, or a one-line
    ConfigError naming the option (before anything is written); every controller is built
    once on a first episode's case."""
    from ..config import parse_case
    from ..control.protocol import check_name

    names = [s.strip() for s in (controllers or "").split(",")]
    if not names or any(not s for s in names):
        raise ConfigError(f"--controllers: expected comma-separated names, got {controllers!r}")
    if len(set(names)) != len(names):
        raise ConfigError(f"--controllers: a controller is given twice ({controllers!r})")
    for s in names:
        check_name(s, "--controllers")
    if not 1 <= episodes_n <= MAX_EPISODES:
        raise ConfigError(f"--episodes: must be in 1..{MAX_EPISODES} (got {episodes_n})")
    if not 0 <= seed < 2**63:
        raise ConfigError(f"--seed: must be an integer in 0..2^63-1 (got {seed})")
    if workers is not None and workers < 0:
        raise ConfigError(f"--workers: must be >= 0 (got {workers})")
    try:
        batch.check_scheduler(scheduler)
    except ValueError as exc:  # a bad address, Dask missing
        raise ConfigError(str(exc)) from None
    if not (current or street):
        raise ConfigError("--still-water and --no-street: nothing would move the water; "
                          "give one of them at most")
    spec = StreetSpec(current=current, street=street, **(QUICK if quick else {}))
    ep = episodes(spec, seed, 1)[0]
    case = parse_case(case_dict(spec, ep), "street episode 0")
    for s in names:
        build_controller(case, s, ep.target)
    return spec, names


def episode_path(out_dir: Path, controller: str, i: int) -> Path:
    return Path(out_dir) / "episodes" / f"{_safe(controller)}_{i:05d}.json"


def plan(spec: StreetSpec, controllers: list[str], seed: int, n: int):
    """[(controller, episode, key)] of the benchmark, controller by controller."""
    eps = episodes(spec, seed, n)
    prints = {c: fingerprint(c) for c in controllers}
    return [(c, ep, episode_key(spec, ep, c, prints)) for c in controllers for ep in eps]


def finished_test(jobs: list):
    """An episode file that may be reused: status ok and made from the same key."""
    keys = {episode_path(Path("."), c, ep.index).name: k for c, ep, k in jobs}

    def finished(path: Path) -> bool:
        rec = batch.read_record(path, FORMAT)
        return (rec is not None and rec.get("status") == "ok"
                and rec.get("key") == keys.get(Path(path).name))

    return finished


def options_record(spec: StreetSpec, controllers: list[str], n: int, seed: int) -> dict:
    import json

    return json.loads(json_text({"controllers": controllers, "episodes": n, "seed": seed,
                                 "spec": spec_dict(spec)}))


def check_directory(out_dir: Path, opts: dict) -> None:
    """A ConfigError naming -o if ``out_dir`` holds a benchmark made with other options."""
    import json

    p = Path(out_dir) / "options.json"
    if not p.is_file():
        return
    try:
        old = json.loads(p.read_text())
    except (OSError, ValueError):
        raise ConfigError(f"-o: {out_dir}/options.json is not readable; use another "
                          "directory") from None
    for k, opt in (("current", "--still-water"), ("street", "--no-street")):  # True: left out
        was = (old["spec"] if isinstance(old.get("spec"), dict) else opts["spec"]).get(k, True)
        if was != opts["spec"].get(k, True):  # without the option: True
            raise ConfigError(f"-o: {out_dir} holds a street benchmark made with{'out' * was} "
                              f"{opt}; rerun it with the same options or use another directory")
    for k in ("controllers", "episodes", "seed", "spec"):
        if old.get(k) != opts[k]:
            what = "the configuration (--quick)" if k == "spec" else f"--{k}"
            raise ConfigError(f"-o: {out_dir} holds a street benchmark made with other "
                              f"options ({what}: {old.get(k) if k != 'spec' else '...'}); "
                              "rerun it with the same options or use another directory")


def reusable(jobs: list, out_dir: Path) -> int:
    test = finished_test(jobs)
    return sum(test(episode_path(out_dir, c, ep.index)) for c, ep, _ in jobs)


def run_benchmark(spec: StreetSpec, controllers: list[str], n: int, seed: int, out_dir: Path,
                  workers: int | None = None, scheduler=None, progress=None,
                  provenance: dict | None = None, figures: bool = True) -> dict:
    """Fly the episodes not yet finished (local pool, serial with ``workers`` 0, or Dask at
    ``scheduler``), then write benchmark.csv, summary.json, summary.md and benchmark.png;
    returns the summary. On an interrupt or a killed worker the tables of what finished are
    written before it is raised again."""
    from concurrent.futures.process import BrokenProcessPool

    from ..io import write_text_atomic
    from .street_report import write_outputs

    out_dir = Path(out_dir)
    opts = options_record(spec, controllers, n, seed)
    check_directory(out_dir, opts)
    jobs = plan(spec, controllers, seed, n)
    (out_dir / "episodes").mkdir(parents=True, exist_ok=True)
    if not (out_dir / "options.json").is_file():
        write_text_atomic(out_dir / "options.json", json_text(opts, indent=1))
    bjobs = [batch.Job((spec, ep, c, k), episode_path(out_dir, c, ep.index))
             for c, ep, k in jobs]
    finished = finished_test(jobs)
    reused = sum(finished(j.path) for j in bjobs)
    try:
        batch.run_batch(episode_record, bjobs, workers, scheduler, progress, finished=finished)
    except (KeyboardInterrupt, BrokenProcessPool):
        write_outputs(spec, jobs, out_dir, opts, provenance, reused, figures=False)
        raise
    return write_outputs(spec, jobs, out_dir, opts, provenance, reused,
                         figures and reused < len(bjobs))
