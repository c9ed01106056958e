"""The paper's network controller (steps 1-5 of :mod:`biofoil.control.navigation`, Eq. 13):
the inputs of :mod:`biofoil.control.network` from an observation, the command from the
network."""

from __future__ import annotations

import numpy as np

from ..defaults import PAPER


class PaperController:
    """The paper's network controller (steps 1-5). ``act`` returns theta_TE,i+1 [rad]."""

    name = "paper-nn"

    def __init__(self, network, lookahead_s: float, chord: float):
        self.net, self.lookahead, self.c = network, lookahead_s, chord

    def reset(self):
        pass

    def act(self, obs: dict) -> float:
        """theta_TE,i+1 [rad]. dy_bar = dy / (V Delta_T1) and K = (theta_TE - theta_TE,prev)
        c / (V Delta_T2) (step 4) take V through the water, ``speed_water`` (``speed`` for an
        observation without it): the network learned them in still water, where the two
        speeds are one, as hydrodynamic scalings, and the look-ahead point of ``dy`` is placed
        at the speed through the water too (control.water_nav.observation). In still water
        ``speed_water`` is ``speed`` (the same float), so nothing changes there."""
        V = obs.get("speed_water", obs["speed"])
        x = np.array([[np.degrees(obs["theta_te"]),
                       (obs["theta_te"] - obs["theta_te_prev"]) * self.c / (V * PAPER.dt2),
                       obs["dy"] / (V * self.lookahead),
                       np.degrees(obs["theta"] - obs["theta_prev"])]])
        return float(np.radians(self.net.predict(x)[0]))
