"""Command-line options (``biofoil sweep`` / ``errormap`` / ``tune``) as pydantic models, and
the output-path check of every command: the checks behind their exit-2 lines, so that the
command layer only parses and reports.

Base level, beside :mod:`biofoil.config` (case files), which it builds on.
"""

from __future__ import annotations

import json
from pathlib import Path

from pydantic import BaseModel, ConfigDict, ValidationError, field_validator, model_validator

from .config import ConfigError, load_toml
from .defaults import PAPER


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


class _Options(BaseModel):
    """Options of one command; :meth:`check` builds it or raises a one-line ConfigError."""

    model_config = ConfigDict(extra="forbid")

    @classmethod
    def check(cls, **options):
        try:
            return cls(**options)
        except ValidationError as exc:
            raise ConfigError(exc.errors()[0]["msg"].removeprefix("Value error, ")) from None

    @staticmethod
    def positive(v: float, name: str) -> float:
        import math

        if not (v > 0 and math.isfinite(v)):
            raise ValueError(f"{_flag(name)}: must be a finite number > 0 (got {v})")
        return v



def _workers(cls, v: int | None) -> int | None:
    if v is not None and v < 0:
        raise ValueError(f"--workers: must be >= 0 (got {v})")
    return v


CASE_SECTIONS = ("body", "vehicle", "solver", "initial", "schedule", "output", "waypoints",
                 "navigation")


SYSTEM_DIRS = (Path("/proc"), Path("/sys"), Path("/dev"))


def check_writable(path: Path, directory: bool = False, inputs=()) -> None:
    """A ConfigError (exit 2) before any work when ``path`` cannot be written: as a file, or
    as a directory (created if missing) when ``directory``. Checks the nearest existing
    ancestor: it must be a writable directory, not under /proc, /sys or /dev; and ``path``
    must not be one of the command's ``inputs`` (nothing overwrites an input)."""
    import os

    here = path.absolute().resolve()
    for p in inputs:
        if p is not None and Path(p).absolute().resolve() == here:
            raise ConfigError(f"{path}: is an input of this command; choose another output")
    if any(here == d or d in here.parents for d in SYSTEM_DIRS):
        raise ConfigError(f"{path}: output under {here.parts[0]}{here.parts[1]} is not a "
                          "place for results")
    if directory and path.exists() and not path.is_dir():
        raise ConfigError(f"{path}: exists and is not a directory")
    if not directory and path.is_dir():
        raise ConfigError(f"{path}: is a directory, expected a file name")
    probe = path.absolute() if directory else path.absolute().parent
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if not probe.is_dir():
        raise ConfigError(f"{path}: cannot create it, {probe} is a file, not a directory")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise ConfigError(f"{path}: output location {probe} is not writable")


def check_cost(case, source, steps: int, steps_key: str, max_steps: int | None = None,
               max_panels: int | None = None) -> float:
    """The estimated wall time [s] of ``steps`` steps of ``case`` (:func:`estimate_seconds`),
    or a ConfigError (exit 2, before any heavy allocation) naming the key when the work is
    beyond the limits: ``body.n_panels`` above ``max_panels`` (default: MAX_PANELS), or
    ``steps`` (what ``steps_key`` gives) above ``max_steps`` (default: the case file's
    ``solver.max_steps`` when it sets one, else MAX_STEPS)."""
    from .defaults import MAX_PANELS, MAX_STEPS, duration_text, estimate_seconds

    n = case.body.n_panels
    free = hasattr(case, "vehicle")
    est = estimate_seconds(steps, n, free, case.solver.amalgamate_far_c > 0)
    lim = max_panels if max_panels is not None else MAX_PANELS
    if n > lim:
        raise ConfigError(f"{source}: body.n_panels: {n} panels is more than the limit of "
                          f"{lim} (matrices of {8 * 6 * n * n / 1e9:.1f} GB, estimated "
                          f"{duration_text(est)}); allow it with --max-panels {n}")
    lim = max_steps if max_steps is not None else (
        case.solver.max_steps if "max_steps" in case.solver.model_fields_set else MAX_STEPS)
    if steps > lim:
        raise ConfigError(f"{source}: {steps_key}: {steps} steps is more than the limit of "
                          f"{lim} (estimated {duration_text(est)}); allow it with "
                          f"--max-steps {steps} or solver.max_steps")
    return est


def limit(v: int | None, flag: str) -> int | None:
    """A ``--max-*`` option: None or >= 1 (a ConfigError otherwise)."""
    if v is not None and v < 1:
        raise ConfigError(f"{flag}: must be >= 1 (got {v})")
    return v


class SweepOptions(_Options):
    """``biofoil sweep``: --paper or --random N, the timing of the commands, an optional
    free-swimming base case whose [body]/[vehicle]/[solver] every case takes."""

    output: Path
    paper: bool = False
    random: int | None = None
    seed: int = 0
    max_deg: float = PAPER.max_te_deg
    workers: int | None = None
    dt: float = PAPER.dt
    dt2: float = PAPER.dt2
    dt1: float = PAPER.dt1
    t_cmd0: float = PAPER.t_cmd0
    n_panels: int = PAPER.n_panels
    base: Path | None = None
    _tables: dict = {}
    _workers = field_validator("workers")(_workers)

    @model_validator(mode="before")
    @classmethod
    def _which(cls, data):
        if data.get("output") is None:
            raise ValueError("--output DIR is required")
        if bool(data.get("paper")) == (data.get("random") is not None):
            raise ValueError("choose exactly one of --paper and --random N")
        return data

    @field_validator("random")
    @classmethod
    def _random(cls, v: int | None) -> int | None:
        from .defaults import MAX_SWEEP_CASES

        if v is not None and not 1 <= v <= MAX_SWEEP_CASES:
            raise ValueError(f"--random: must be in 1..{MAX_SWEEP_CASES} (got {v})")
        return v

    @field_validator("seed")
    @classmethod
    def _seed(cls, v: int) -> int:
        if not 0 <= v < 2**63:
            raise ValueError(f"--seed: must be in 0..2**63-1 (got {v})")
        return v

    @field_validator("max_deg")
    @classmethod
    def _max_deg(cls, v: float) -> float:
        if not 0 < v <= 60:
            raise ValueError(f"--max-deg: must be in (0, 60] (got {v})")
        return v

    @field_validator("dt", "dt2", "dt1")
    @classmethod
    def _positive(cls, v: float, info) -> float:
        return cls.positive(v, info.field_name)

    @field_validator("t_cmd0")
    @classmethod
    def _t_cmd0(cls, v: float, info) -> float:
        dt2 = info.data.get("dt2")
        if cls.positive(v, "t_cmd0") < (dt2 or 0):
            raise ValueError(f"--t-cmd0 ({v}) must be at least --dt2 ({dt2}): the first ramp "
                             "starts one Delta_T2 earlier")
        return v

    @field_validator("n_panels")
    @classmethod
    def _n_panels(cls, v: int) -> int:
        from .defaults import MAX_PANELS

        if not 8 <= v <= MAX_PANELS or v % 2:
            raise ValueError(f"--n-panels: must be an even number in 8..{MAX_PANELS} (got {v})")
        return v

    @model_validator(mode="after")
    def _base(self):
        if self.base is not None:
            for k, v in (data := load_toml(self.base)).items():
                if k not in CASE_SECTIONS:
                    raise ValueError(f"{self.base}: {k}: unknown key (a case file has "
                                     f"{', '.join(CASE_SECTIONS)})")
                if not isinstance(v, dict):
                    raise ValueError(f"{self.base}: {k}: expected a [{k}] table, got {v!r}")
            self._tables = {k: v for k, v in data.items() if k in ("body", "vehicle", "solver")}
        return self

    def check_resumable(self) -> None:
        """A ConfigError when --output holds a sweep.json that cannot be read (checked once the
        output is known to be a writable directory)."""

        meta = self.output / "sweep.json"
        if meta.exists():
            try:
                json.loads(meta.read_text())["spec"]
            except (OSError, ValueError, KeyError, TypeError) as exc:
                raise ConfigError(f"{meta}: corrupt sweep file ({exc.__class__.__name__}); use "
                                  "another output directory") from None

    @property
    def base_tables(self) -> dict:
        """The base case's [body], [vehicle] and [solver] tables (none without --base)."""
        return self._tables

    @property
    def t_cmd0_range(self) -> tuple[float, float]:
        """--random's first-command times: within +-0.6 Delta_T2 of --t-cmd0, >= Delta_T2."""
        return max(self.dt2, self.t_cmd0 - 0.6 * self.dt2), self.t_cmd0 + 0.6 * self.dt2


class ErrormapOptions(_Options):
    """``biofoil errormap``: the arcs (radii and speeds as comma-separated lists), the
    controllers flown on them and their model files, whether they also fly the paper's cases
    (default: when comparing several controllers), where the runs go."""

    radii: list[float]
    speeds: list[float]
    controllers: list[str]
    length_c: float = 20.0
    dt: float = PAPER.dt
    paper_cases: bool | None = None
    model: Path | None = None
    forward_model: Path | None = None
    workers: int | None = None
    scheduler: str | None = None
    _workers = field_validator("workers")(_workers)

    @field_validator("radii", "speeds", mode="before")
    @classmethod
    def _floats(cls, text: str, info) -> list[float]:
        import math

        name = _flag(info.field_name)
        try:
            vals = [float(v) for v in text.replace(" ", "").split(",") if v]
        except ValueError:
            raise ValueError(f"{name}: expected comma-separated numbers, got {text!r}") from None
        if not vals or any(not (v > 0 and math.isfinite(v)) for v in vals):
            raise ValueError(f"{name}: values must be finite and positive, got {text!r}")
        return vals

    @field_validator("controllers", mode="before")
    @classmethod
    def _names(cls, text: str) -> list[str]:
        names = list(dict.fromkeys(c.strip() for c in text.split(",") if c.strip()))
        if not names:
            raise ValueError(f"--controllers: no controller named (got {text!r})")
        return names

    @field_validator("length_c", "dt")
    @classmethod
    def _positive(cls, v: float, info) -> float:
        return cls.positive(v, info.field_name)

    @model_validator(mode="after")
    def _paper_cases(self):
        if self.paper_cases is None:
            self.paper_cases = len(self.controllers) > 1
        return self


class TuneOptions(_Options):
    """``biofoil tune``: rounds of the coordinate search and parallel paths."""

    rounds: int = 2
    workers: int = 1

    @model_validator(mode="after")
    def _counts(self):
        if self.rounds < 0 or self.workers < 1:
            raise ValueError(f"--rounds must be >= 0 and --workers >= 1 (got {self.rounds}, "
                             f"{self.workers})")
        return self

    @staticmethod
    def check_gains(gains: dict, source) -> dict:
        """``gains`` if every one is a finite number, else a ConfigError naming it."""
        import math

        for k, v in gains.items():
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise ConfigError(f"{source}: gains.{k}: must be a finite number (got {v!r})")
        return gains
