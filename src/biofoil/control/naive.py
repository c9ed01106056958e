"""The ``"naive"`` controller: point the nose at the target and swim (the naive swimmer of
Gunnarson et al. 2021, Nature Communications 12:7143, which "always points toward the
target"; docs/flow.md "Navigating through a vortex street").

It knows where it is (``x``), where its nose points (``heading``) and where the path ends
(``path``'s end point, or a target it is given), nothing of the current or of the flow around it. A
proportional heading loop asks for a turn rate, turned into the trailing-edge command by the
vehicle's measured steady-turn gain as in :class:`biofoil.control.los_pid.LosPid`
(a held deflection theta_TE turns at omega c / V = -theta_TE / k_te, docs/navigation.md):

    psi_d = atan2(y_T - y, x_T - x),   e = wrap(psi_d - psi),   r_cmd = kp (V / c) e,
    theta_TE = clip(-k_te c r_cmd / V, -max_te, max_te) = clip(-k_te kp e, ...)

(psi the heading; theta_TE > 0 turns the vehicle clockwise, so a target to the left, e > 0,
takes a negative command). V cancels: the command does not depend on the speed.

Control level: numpy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..config import ConfigError
from ..defaults import PAPER, wrap_angle
from .protocol import ControllerContext, check_options


@dataclass
class Naive:
    """Heading toward the path's end point (the target) through a proportional loop.

    ``kp``: the turn-rate gain (dimensionless, per V / c), 1.5 as LOS-PID's gait gain;
    ``k_te``: the steady-turn gain, 0.72 (the swimming vehicle's, control.los_pid.GAIT_GAINS;
    the coasting vehicle's 0.71 within 2 %); ``target_x``, ``target_y`` [m]: the point to
    swim to, if not the path's end (studies.street continues its path past the target)."""

    kp: float = 1.5
    k_te: float = 0.72
    max_te: float = math.radians(PAPER.max_te_deg)
    target_x: float | None = None
    target_y: float | None = None
    name: str = field(default="naive", init=False)

    @classmethod
    def from_context(cls, ctx: ControllerContext, key: str = "navigation.controller",
                     **options) -> Naive:
        """The defaults updated by ``options`` (kp, k_te; max_te at most the vehicle's)."""
        check_options(cls, options, key)
        opts = {"max_te": ctx.max_te, **options}
        opts["max_te"] = min(opts["max_te"], ctx.max_te)
        for k in ("kp", "k_te", "max_te"):
            if not opts.get(k, getattr(cls, k)) > 0:
                raise ConfigError(f"{key}: naive option {k!r} must be > 0 (got "
                                  f"{opts.get(k)!r})")
        given = [k for k in ("target_x", "target_y") if opts.get(k) is not None]
        if len(given) == 1:  # half a point: not silently the path's end
            other = "target_y" if given == ["target_x"] else "target_x"
            raise ConfigError(f"{key}: naive option {given[0]!r} needs {other!r} too (the "
                              "target point [m]); give both or neither")
        return cls(**opts)

    def reset(self) -> None:
        """No memory."""

    def target(self, obs: dict) -> np.ndarray:
        """The point it swims to: (target_x, target_y) if given, else the path's end."""
        if self.target_x is not None and self.target_y is not None:
            return np.array([self.target_x, self.target_y], dtype=float)
        path = obs["path"]
        return np.asarray(path.point(obs["path_length"]), dtype=float)

    def act(self, obs: dict) -> float:
        """theta_TE command [rad] from ``x``, ``heading`` and the path's end point."""
        d = self.target(obs) - np.asarray(obs["x"], dtype=float)
        if not np.any(d):
            return 0.0
        err = wrap_angle(math.atan2(d[1], d[0]) - obs["heading"])
        return float(np.clip(-self.k_te * self.kp * err, -self.max_te, self.max_te))
