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


def wrap_angle(a):
    """An angle (or array of angles) [rad] wrapped to [-pi, pi)."""
    return (a + math.pi) % TWO_PI - math.pi


def check_n_panels(n: int, what: str = "n_panels", error: type[Exception] = ValueError) -> int:
    """``n`` if it is an even integer >= 8 (panel discretisations are symmetric about the
    chord, node 0 at the trailing edge); ``error`` (a ValueError) naming ``what`` otherwise."""
    if isinstance(n, bool) or int(n) != n or n < 8 or n % 2:
        raise error(f"{what} must be an even number >= 8, got {n}")
    return int(n)
