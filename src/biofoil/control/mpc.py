"""Model-predictive control on the learned forward model, the ``"mpc"`` controller
(:mod:`biofoil.control.forward`; docs/controllers.md)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..config import ConfigError
from ..defaults import PAPER, wrap_angle
from .protocol import ControllerContext, check_options, merged_gains


# --------------------------------------------------------------------------------------------
# MPC on the learned forward model
# --------------------------------------------------------------------------------------------
@dataclass
class Mpc:
    """Model-predictive control on the learned forward model (:mod:`biofoil.control.forward`).

    At each sampling instant it chains the model over ``horizon`` steps of Delta_T2 for
    candidate sequences (u_1 for the first sampling interval, u_2 held after it), from a
    coarse grid of ``n_grid`` x ``n_grid`` commands over +-max_te and then two finer grids
    around the best (each +-one step of the previous grid in 11 points), and returns the u_1
    of the sequence minimising

        J = sum_k (e_k / c)^2 + w_heading (chi~_H)^2
            + w_rate ((u_1 - theta_TE)^2 + (u_2 - u_1)^2) / max_te^2,

    e_k the signed distance of the predicted centre of mass from the path after step k and
    chi~_H the deviation of the predicted course over the last step (the direction of its
    displacement) from the path tangent there. Offset-free
    correction (a constant-disturbance model, Pannocchia & Rawlings 2003): the difference
    between the measured and the model's motion over the last interval (lateral
    displacement and pitch change per step) is low-pass filtered (exponential average with
    weight ``disturbance_gain`` on the newest) and added to every predicted step.

    In a current (the observation's ``current`` C non-zero; issue [flow] part 6): the model
    was learned in still water, so it predicts the motion through the water (its inputs are
    the water-relative ``speed_water`` and the lateral velocity of ``u_water``, ``v_water``
    in body axes). The water carries every point at C, so the predicted inertial position
    after step k is the water-relative one plus the drift C k Delta_T2 (x = x_w + X_c(t),
    sim.water; C held at its present value over the horizon, exact for a steady current),
    and the measured displacement the disturbance estimate compares with the model has the
    drift (C_0 + C_1) / 2 (t_1 - t_0) taken out (trapezoidal, exact for C linear in time).
    The course over the last step and the path errors are then those over the ground.
    """

    model: Any
    horizon: int = 4
    n_grid: int = 25
    w_heading: float = 0.02
    w_rate: float = 0.02
    disturbance_gain: float = 1.0
    max_te: float = math.radians(PAPER.max_te_deg)
    name: str = field(default="mpc", init=False)

    def __post_init__(self):
        self.reset()

    @classmethod
    def from_context(cls, ctx: ControllerContext, key: str = "navigation.controller",
                     **options) -> Mpc:
        """The shipped forward model (or ``ctx.model``) with ``options``."""
        from . import forward
        from .mlp import ModelError

        check_options(cls, {k: v for k, v in options.items() if k != "model"}, key)
        if "model" in options:
            raise ConfigError(f"{key}: mpc: give the forward-model file as navigation.model")
        for k in ("horizon", "n_grid"):
            if k in options and (options[k] != int(options[k]) or options[k] < 2):
                raise ConfigError(f"{key}: mpc option {k!r} must be an integer >= 2 "
                                  f"(got {options[k]!r})")
            if k in options:
                options[k] = int(options[k])
        try:
            m = forward.load(ctx.model) if ctx.model else forward.load_shipped()
        except ModelError as exc:
            raise ConfigError(str(exc)) from None
        gains = merged_gains("mpc", ctx, options)
        for k in ("w_heading", "w_rate"):
            if gains.get(k, 0.0) < 0:
                raise ConfigError(f"{key}: mpc option {k!r} must be >= 0 (got {gains[k]!r})")
        if not 0.0 <= gains.get("disturbance_gain", 0.0) <= 1.0:
            raise ConfigError(f"{key}: mpc option 'disturbance_gain' must be in [0, 1] "
                              f"(got {gains['disturbance_gain']!r})")
        return cls(m, **gains)

    def reset(self) -> None:
        """Zero the disturbance estimate and forget the last prediction."""
        self.bias = np.zeros(6)
        self._last: tuple | None = None   # (x, theta, V, prediction of the first step)

    # the model's outputs for every candidate, bias added
    def _chain(self, x0: np.ndarray, cmds: np.ndarray) -> np.ndarray:
        from .forward import chain

        return chain(self.model, np.repeat(x0[None, :], len(cmds), axis=0), cmds, self.bias)

    def predict(self, obs: dict, cmds: np.ndarray) -> np.ndarray:
        """The predicted inertial centre of mass (n, horizon, 2) [m] after each step of each
        command sequence (n, horizon) [rad] (in a current with the water's drift, class
        docstring)."""
        c, V, vb, cur = self._water(obs)
        dt2 = self.model.dt2
        th0 = obs["theta"]
        x0 = np.array([V * dt2 / c, vb / V, obs["omega"] * c / V,
                       obs["theta_te_prev"], obs["theta_te"], 0.0])
        pred = self._chain(x0, cmds)
        xb = np.array([math.cos(th0), math.sin(th0)])
        yb = np.array([-math.sin(th0), math.cos(th0)])
        pts = obs["x"] + V * dt2 * (pred[..., :1] * xb + pred[..., 1:2] * yb)  # (n, H, 2)
        if cur is not None:    # the water's drift over k steps (class docstring)
            pts = pts + dt2 * np.arange(1, pts.shape[1] + 1)[:, None] * cur
        return pts

    def cost(self, obs: dict, cmds: np.ndarray) -> np.ndarray:
        """J of each command sequence (n, horizon) [rad] from the observation."""
        path, c = obs["path"], obs["chord"]
        pts = self.predict(obs, cmds)
        _, V, _, cur = self._water(obs)
        dt2 = self.model.dt2
        if cur is not None:     # the search reaches as far as the ground speed can go
            V = V + float(np.hypot(*cur))
        e, ang = _path_errors(path, pts.reshape(-1, 2), obs["s"],
                              V * dt2 * self.horizon + 2.0 * c)
        e = e.reshape(pts.shape[:2])
        last = pts[:, -1] - (pts[:, -2] if self.horizon > 1 else obs["x"])
        chi = np.arctan2(last[:, 1], last[:, 0])     # predicted course over the last step
        dpsi = wrap_angle(chi - ang.reshape(pts.shape[:2])[:, -1])
        # (u_1 - theta_TE)^2 + (u_2 - u_1)^2: u_1 the first command, u_2 the one held after
        # the first sampling interval (the last; equal to u_1 when that interval spans the
        # whole horizon)
        rate = (cmds[:, 0] - obs["theta_te"]) ** 2 + (cmds[:, -1] - cmds[:, 0]) ** 2
        return (np.sum((e / c) ** 2, axis=1) + self.w_heading * dpsi**2
                + self.w_rate * rate / self.max_te**2)

    def _sequences(self, u1: np.ndarray, u2: np.ndarray, per: int) -> np.ndarray:
        a, b = np.meshgrid(u1, u2, indexing="ij")
        a, b = a.ravel(), b.ravel()
        cmds = np.repeat(b[:, None], self.horizon, axis=1)
        cmds[:, :per] = a[:, None]
        return cmds

    def act(self, obs: dict) -> float:
        """theta_TE command [rad]: u_1 of the best sequence (see the class docstring) for an
        observation of :func:`biofoil.control.navigation.observation` (it needs ``path``)."""
        c, V, vb, cur = self._water(obs)
        dt2 = self.model.dt2
        per = max(1, int(round(obs["sampling_s"] / dt2)))
        self._update_bias(obs, per)
        lim = self.max_te
        g = np.linspace(-lim, lim, self.n_grid)
        cmds = self._sequences(g, g, per)
        J = self.cost(obs, cmds)
        i = int(np.argmin(J))
        best, best_J = cmds[i], J[i]
        h = g[1] - g[0]
        for _ in range(2):      # two refinements, each 5x finer: +-h in 11 points
            f1 = np.clip(best[0] + np.linspace(-h, h, 11), -lim, lim)
            f2 = np.clip(best[-1] + np.linspace(-h, h, 11), -lim, lim)
            cmds2 = self._sequences(f1, f2, per)
            J2 = self.cost(obs, cmds2)
            j = int(np.argmin(J2))
            if J2[j] <= best_J:
                best, best_J = cmds2[j], J2[j]
            h /= 5.0
        u = float(best[0])
        # remember the first-interval prediction (without the bias) for the next update
        x0 = np.array([V * dt2 / c, vb / V, obs["omega"] * c / V,
                       obs["theta_te_prev"], obs["theta_te"], u])
        self._last = (np.asarray(obs["x"], float).copy(), obs["theta"], V, x0, per,
                      obs["t"], cur)
        return u

    @staticmethod
    def _water(obs: dict) -> tuple:
        """(chord, V, v_b, C): the speed and lateral body velocity the forward model takes
        (through the water) and the current (None in still water, where V and v_b are the
        observation's ``speed`` and ``v_body`` as before)."""
        c, cur = obs["chord"], obs.get("current")
        if cur is None or not np.any(cur):
            return c, max(obs["speed"], 1e-6), obs["v_body"], None
        th, u, v = obs["theta"], obs["u_water"], obs["v_water"]
        return (c, max(obs["speed_water"], 1e-6), -math.sin(th) * u + math.cos(th) * v,
                np.asarray(cur, dtype=float))

    def _update_bias(self, obs: dict, per: int) -> None:
        if self._last is None or self.disturbance_gain <= 0:
            return
        X0, th0, V0, x0, per0, t0, cur0 = self._last
        m = self.model
        saved, self.bias = self.bias, np.zeros(6)
        pred = self._chain(x0, np.full((1, per0), x0[5]))[0, -1]
        self.bias = saved
        d = np.asarray(obs["x"], float) - X0
        cur1 = self._water(obs)[3]
        if cur0 is not None or cur1 is not None:   # the drift taken out (class docstring)
            k0, k1 = (np.zeros(2) if x is None else x for x in (cur0, cur1))
            d = d - 0.5 * (k0 + k1) * (obs["t"] - t0)
        c0, s0 = math.cos(th0), math.sin(th0)
        scale = V0 * m.dt2
        meas = np.array([(c0 * d[0] + s0 * d[1]) / scale, (-s0 * d[0] + c0 * d[1]) / scale,
                         obs["theta"] - th0])
        r = (meas - pred) / per0               # per step, against the unbiased model
        a = self.disturbance_gain
        self.bias[1] = (1.0 - a) * self.bias[1] + a * r[1]
        self.bias[2] = (1.0 - a) * self.bias[2] + a * r[2]


def _path_errors(path, pts: np.ndarray, s0: float, reach: float) -> tuple[np.ndarray,
                                                                           np.ndarray]:
    """(signed cross-track error [m], path tangent angle [rad]) of points (n, 2) [m] against
    the path near arc length s0 (searched in [s0 - 1 c, s0 + reach]): the error is measured
    along the normal of the closest point of the path's dense table (positive to the left);
    beyond the path's ends, from the tangent line there."""
    s_tab, xy = path._s, path._xy
    m = (s_tab >= s0 - 0.2 * reach) & (s_tab <= s0 + reach)
    if m.sum() < 2:
        m = np.ones_like(s_tab, dtype=bool)
    sx, pxy = s_tab[m], xy[m]
    d2 = ((pts[:, None, :] - pxy[None, :, :]) ** 2).sum(axis=2)
    j = np.argmin(d2, axis=1)
    t = path.tangent(sx[j])
    rel = pts - pxy[j]
    e = rel[:, 0] * -t[:, 1] + rel[:, 1] * t[:, 0]   # beyond the ends: the tangent line's
    return e, np.arctan2(t[:, 1], t[:, 0])
