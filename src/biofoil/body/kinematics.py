"""Prescribed rigid-body motions in fluid at rest (the body moves toward -x, LE first).

A motion gives, at time t, the pose of the body reference point (x, y [m], pitch theta [rad],
counter-clockwise positive) and its velocity (u, v [m/s], omega [rad/s]). Incidence alpha to
the direction of motion is nose-up positive; for motion toward -x with the nose at -x this is
alpha = -theta (docs/conventions.md).

* surge     U(t) = U0 (1 + A sin(2 pi f t)): the paper's Eq. 6 with A = 0.2, f = 10 U0 / D.
* plunge    y(t) = h0 cos(2 k tau), tau = t U0 / c (paper Eq. 8), so omega = 2 k U0 / c.
* pitch     alpha(t) = alpha_m + alpha_a sin(omega t), omega = 2 k U0 / c, about the reference
            point (the pivot).
* impulsive alpha fixed, U0 constant from t = 0+ (Wagner problem).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Pose:
    x: float
    y: float
    theta: float
    u: float
    v: float
    omega: float


@dataclass(frozen=True)
class Surge:
    speed: float
    amplitude: float = 0.0
    frequency_hz: float = 0.0

    def pose(self, t: float) -> Pose:
        w = 2.0 * np.pi * self.frequency_hz
        U = self.speed * (1.0 + self.amplitude * np.sin(w * t))
        if w > 0:
            x = -self.speed * (t + self.amplitude * (1.0 - np.cos(w * t)) / w)
        else:
            x = -self.speed * t
        return Pose(x, 0.0, 0.0, -U, 0.0, 0.0)

    def acceleration(self, t: float) -> float:
        """dU/dt [m/s^2] of the speed (the body accelerates toward -x when positive)."""
        w = 2.0 * np.pi * self.frequency_hz
        return self.speed * self.amplitude * w * np.cos(w * t)


@dataclass(frozen=True)
class Plunge:
    speed: float
    amplitude: float  # h0 [m]
    omega: float      # [rad/s]

    def pose(self, t: float) -> Pose:
        return Pose(-self.speed * t, self.amplitude * np.cos(self.omega * t), 0.0,
                    -self.speed, -self.amplitude * self.omega * np.sin(self.omega * t), 0.0)


@dataclass(frozen=True)
class Pitch:
    speed: float
    mean: float       # alpha_m [rad], nose-up
    amplitude: float  # alpha_a [rad]
    omega: float      # [rad/s]

    def pose(self, t: float) -> Pose:
        a = self.mean + self.amplitude * np.sin(self.omega * t)
        adot = self.amplitude * self.omega * np.cos(self.omega * t)
        return Pose(-self.speed * t, 0.0, -a, -self.speed, 0.0, -adot)


@dataclass(frozen=True)
class Impulsive:
    speed: float
    alpha: float  # [rad], nose-up

    def pose(self, t: float) -> Pose:
        return Pose(-self.speed * t, 0.0, -self.alpha, -self.speed, 0.0, 0.0)


def omega_from_reduced_frequency(k: float, speed: float, chord: float) -> float:
    """omega = 2 k U / c (paper Eq. 8 with tau = t U / c; k is semichord-based)."""
    return 2.0 * k * speed / chord
