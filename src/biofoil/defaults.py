"""The paper's defaults in one table, and the checks every layer shares.

Every number here is Galls & Rediniotis's unless marked otherwise (see docs/assumptions.md for
the values the paper leaves open). Config models, sweeps, studies, the command line and the Gym
environment read them from here; nothing else writes them down.

Base-level module: standard library only.
"""

from __future__ import annotations

import math
from pathlib import Path

DATA_DIR = Path(__file__).resolve().parent / "data"
"""The shipped data: the paper network, the sweep table, gains, the forward model."""

TWO_PI = 2.0 * math.pi


class PaperDefaults:
    """The paper's vehicle, solver and navigation settings (SI units). Read-only: read them
    as ``PAPER.chord``; a case file or a CLI flag overrides them, nothing else does."""

    __slots__ = ()
    # vehicle (the paper's Vehicle Geometry section and Fig. 7; mass, inertia, centre of mass
    # and chord are the paper's vehicle; see docs/assumptions.md)
    chord = 0.612                  # c [m]
    thickness = 0.12               # NACA 0012
    mass = 10.0                    # [kg]
    inertia = 0.5                  # about the centre of mass [kg m^2]
    cg_c = 0.12                    # centre of mass, x / c on the chord
    x1_c = 0.4                     # camber ramp start (Fig. 3; docs/assumptions.md)
    x2_c = 0.8                     # camber ramp end
    n_vertebrae = 20
    max_te_deg = 30.0              # Fig. 7: deflections within +-30 deg
    max_te_rate_deg_s = 240.0      # a 60 deg swing in Delta_T2 = 0.25 s
    initial_speed = 1.0            # [m/s] ("a forward velocity of 1.0 m/s")
    # solver
    n_panels = 40                  # "40 panels were used on the vehicle surface"
    dt = 0.0025                    # [s] "The time step ... was 0.0025 s"
    core_c = 0.02                  # Krasny blob radius / c (docs/assumptions.md)
    rho = 1000.0                   # water [kg/m^3]
    # training sweep and navigation (Fig. 7, Eqs. 10-13)
    dt1 = 1.0                      # Delta_T1 [s]: look-ahead of the training cases
    dt2 = 0.25                     # Delta_T2 [s]: spacing of the commands
    t_cmd0 = 0.5                   # first command time of a training case [s]
    sampling_s = 0.25              # controller sampling interval (Delta_T2)
    lookahead_s = 1.0              # look-ahead Delta_T (= Delta_T1)
    sweep_step_deg = 10.0          # "varied at 10-deg increments"

    def __setattr__(self, name, value):
        raise AttributeError("PAPER is read-only; override in a case file or on the command line")

    def as_dict(self) -> dict:
        return {k: getattr(self, k) for k in dir(type(self))
                if not k.startswith("_") and not callable(getattr(self, k))}


PAPER = PaperDefaults()

# peak rate of a rest-to-rest quintic (smoothstep) ramp over its mean rate: a smooth
# [schedule] ramp keeps within max_te_rate_deg_s only if 15/8 x its mean rate does
# (body.schedule; checked where case files are read, config.FreeCase)
SMOOTH_PEAK = 15.0 / 8.0


# Limits on the work one command takes on (docs/assumptions.md, faults); a command-line flag
# or a case-file key raises each
MAX_STEPS = 100_000
"""Simulation steps a `run` or `navigate` takes on unless `--max-steps` or the case file's
``solver.max_steps`` allows more (100,000 steps of the paper's vehicle: about 10 minutes with
the far wake amalgamated, hours without)."""
MAX_PANELS = 1000
"""Body panels a `run` or `navigate` takes on unless `--max-panels` allows more (the body
matrices grow as n^2: 4,000 panels took 1.2 GB and 5 minutes before the first step)."""
MAX_SWEEP_CASES = 100_000
"""Schedules of one `sweep --random N` (the paper's sweep has 343)."""
MAX_DAT_POINTS = 5000
"""Points of a .dat contour (it is re-panelled to ``body.n_panels`` anyway; 30,001 points
took 2 minutes to check)."""


def estimate_seconds(steps: int, n_panels: int, deforming: bool, amalgamated: bool) -> float:
    """A rough wall time [s] of ``steps`` steps on the development machine of
    docs/performance.md: the body (95 us a step at 40 panels rigid, 4x deforming, growing as
    n_panels^2) plus the wake (one vortex shed a step, 4e9 vortex pairs a second; with the far
    wake amalgamated about 700 vortices stay). Right to a factor of 2 or so."""
    body = 1e-4 * (n_panels / 40.0) ** 2 * (4.0 if deforming else 1.0) * steps
    cap = 700 if amalgamated else steps
    m = min(steps, cap)
    pairs = m**3 / 3.0 + n_panels * m**2 + max(0, steps - m) * cap * (cap + 2 * n_panels)
    return body + pairs / 4e9


def duration_text(seconds: float) -> str:
    """``seconds`` as "12 s", "3.5 min", "2.1 h" or "4.0 days"."""
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.1f} min"
    if seconds < 2 * 86400:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.1f} days"


def wrap_angle(a):
    """An angle (or array of angles) [rad] wrapped to [-pi, pi)."""
    return (a + math.pi) % TWO_PI - math.pi


def check_n_panels(n: int, what: str = "n_panels", error: type[Exception] = ValueError) -> int:
    """``n`` if it is an even integer >= 8 (panel discretisations are symmetric about the
    chord, node 0 at the trailing edge); ``error`` (a ValueError) naming ``what`` otherwise."""
    if isinstance(n, bool) or int(n) != n or n < 8 or n % 2:
        raise error(f"{what} must be an even number >= 8, got {n}")
    return int(n)
