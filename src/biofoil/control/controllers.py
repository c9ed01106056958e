"""Interchangeable navigation controllers (issue 8).

A controller is any object with ``reset()`` and ``act(observation) -> theta_TE command
[rad]`` (:class:`Controller`). :func:`biofoil.control.navigation.navigate` calls ``reset()`` once,
then ``act`` at every sampling instant with the observation dict built by
:func:`biofoil.control.navigation.observation` (its docstring lists every key, with units and
frames). The command is clipped to +-``max_te`` and reached by a linear ramp over
Delta_T2 = 0.25 s (longer if the rate limit requires).

This module gathers them: the protocol and the factory are in
:mod:`biofoil.control.protocol`, the controllers in :mod:`biofoil.control.paper`,
:mod:`biofoil.control.los_pid` and :mod:`biofoil.control.mpc`.

Built in, by name (:func:`make_controller`, case key ``navigation.controller``):

* ``"paper-nn"``: the paper's inverse network (:class:`PaperController`).
* ``"los-pid"``: line-of-sight guidance with a PID course loop (:class:`LosPid`, Fossen 2011).
* ``"mpc"``: model-predictive control on a learned forward model (:class:`Mpc`,
  :mod:`biofoil.control.forward`).
* ``"module:Class"``: a user class, imported and built with ``Class.from_context(context,
  **options)`` if it has that classmethod, else ``Class(**options)``.

Equations, references and the tuning procedure: docs/controllers.md.
"""

from .los_pid import LosPid
from .mpc import Mpc
from .paper import PaperController
from .protocol import (
    BUILTIN,
    GAIN_KEYS,
    Controller,
    ControllerContext,
    check_name,
    check_options,
    gains_path,
    load_gains,
    load_los_pid_gains,
    make_controller,
    merged_gains,
)

__all__ = ["BUILTIN", "GAIN_KEYS", "Controller", "ControllerContext", "LosPid", "Mpc",
           "PaperController", "check_name", "check_options", "gains_path", "load_gains",
           "load_los_pid_gains", "make_controller", "merged_gains"]
