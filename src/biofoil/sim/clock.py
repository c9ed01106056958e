"""The one simulation clock: it owns stepping, stop criteria, the divergence checks, the
recorders, progress and the controller hook. A model only knows how to step.

A model meets a small contract (``sim.simulation.PrescribedBody`` for prescribed motion,
``sim.freeswim.Swimmer`` for the free vehicle):

* ``model.k``: steps done; ``model.t``: the time the next step solves [s];
* ``model.step()`` computes one dt through the named phases and returns a
  :class:`StepOutput` (the solved instant and the state it leads to) without taking it on;
* ``model.commit(out)`` takes it on (sheds and convects the wake, moves the body, k += 1).
  Neither records, writes or checks anything.

Each iteration of :meth:`Simulation.run`:

1. ``before`` hooks (each may call :meth:`Simulation.stop`; a stop ends the run here);
2. the controller hook, every ``sampling_steps`` steps (``model.k % sampling_steps == 0``);
3. ``model.step()``; a solver failure becomes :class:`SimulationDiverged`;
4. ``checks`` of the solved instant (``check(out) -> cause or ""``): a cause stops with
   :class:`SimulationDiverged` (the step, the time, the cause, what was recorded) before the
   instant is recorded or taken on;
5. recorders, each every ``every`` steps and at the last step of the run;
6. ``model.commit(out)``, then ``state_checks`` of the new state (a cause stops as in 4,
   the step recorded and taken on);
7. ``after`` hooks (may stop), then progress ``progress(k, n)``.

Orchestration level (after Oceananigans' ``Simulation``; DESIGN.md section 2).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..flow.panel import SolverError
from ..interrupts import GATE, Interrupt


class SimulationDiverged(RuntimeError):
    """A run that stopped: carries the step, the time, the cause and the partial record."""

    def __init__(self, step: int, t: float, cause: str, record):
        super().__init__(f"diverged at step {step} (t = {t:.6g} s): {cause}")
        self.step, self.t, self.cause, self.record = step, t, cause, record


class SimulationInterrupted(KeyboardInterrupt):
    """A run stopped by Ctrl-C (SIGINT) or SIGTERM: the steps done, the time reached, the
    partial record and the signal (``signum``)."""

    def __init__(self, step: int, t: float, record, signum: int = 2):
        name = "SIGTERM" if signum == 15 else "Ctrl-C"
        super().__init__(f"interrupted ({name}) after step {step} (t = {t:.6g} s)")
        self.step, self.t, self.record, self.signum = step, t, record, signum


@dataclass
class StepOutput:
    """What one step produced. ``instant`` is the solved flow at time ``t`` (a
    ``sim.model.StepResult``, inertial frame), ``wake`` the free vortices it was solved with
    (before this step shed and convected them), ``state`` the body's state after the step
    (the free vehicle's RigidState at t + dt; the prescribed pose at t otherwise), ``extra``
    whatever else the model's recorders need (the vehicle: theta_TE, whole-span loads)."""

    k: int
    t: float
    instant: Any
    wake: Any
    state: Any
    extra: dict


class Recorder:
    """Something the clock calls with each step's output (every ``every`` steps)."""

    every: int = 1

    def record(self, out: StepOutput) -> None:  # pragma: no cover - protocol
        raise NotImplementedError

    def result(self):
        """The record so far (also what a divergence carries)."""
        return None


Check = Callable[[StepOutput], str]
Hook = Callable[["Simulation"], None]

SOLVER_ERRORS = (SolverError, np.linalg.LinAlgError, FloatingPointError)


class Simulation:
    """Drive ``model`` for up to ``n_steps`` steps (see the module docstring)."""

    def __init__(self, model, n_steps: int, *, recorders: Sequence[Recorder] = (),
                 checks: Sequence[Check] = (), state_checks: Sequence[Check] = (),
                 before: Sequence[Hook] = (),
                 after: Sequence[Hook] = (), controller: Hook | None = None,
                 sampling_steps: int = 1, progress: Callable[[int, int], None] | None = None):
        self.model = model
        self.n_steps = int(n_steps)
        self.recorders = list(recorders)
        self.checks, self.state_checks = list(checks), list(state_checks)
        self.before, self.after = list(before), list(after)
        self.controller = controller
        self.sampling_steps = max(1, int(sampling_steps))
        self.progress = progress
        self.stop_reason = ""
        self.last: StepOutput | None = None

    def stop(self, reason: str) -> None:
        """End the run after the current hook (a stop criterion met)."""
        self.stop_reason = reason

    def record(self):
        """The first recorder's record (what a divergence carries)."""
        return self.recorders[0].result() if self.recorders else None

    def run(self, n: int | None = None) -> str:
        """Step until ``n`` more steps (default: the rest of ``n_steps``) are done or a stop
        criterion is met; returns the stop reason ("" when the steps ran out)."""
        model = self.model
        n_run = self.n_steps - model.k if n is None else int(n)
        self.stop_reason = ""
        try:
            return self._run(model, n_run)
        except SimulationInterrupted:
            raise
        except KeyboardInterrupt as exc:  # Ctrl-C or SIGTERM: keep what was computed
            raise SimulationInterrupted(model.k, model.k * getattr(model, "dt", 0.0),
                                        self._partial(), getattr(exc, "signum", 2)) from None

    def _run(self, model, n_run: int) -> str:
        for i in range(n_run):
            GATE.in_step = True
            try:
                reason = self._iteration(model, i, n_run)
            finally:
                GATE.in_step = False
            if GATE.pending is not None:
                signum, GATE.pending = GATE.pending, None
                raise Interrupt(signum)
            if reason:
                break
        return self.stop_reason

    def _iteration(self, model, i: int, n_run: int) -> bool:
        """One step with its hooks; True when a stop criterion ends the run."""
        for hook in self.before:
            hook(self)
        if self.stop_reason:
            return True
        if self.controller is not None and model.k % self.sampling_steps == 0:
            self.controller(self)
        k, t = model.k + 1, model.t
        try:
            out = model.step()
        except SOLVER_ERRORS as exc:
            raise SimulationDiverged(k, t, str(exc), self._partial()) from None
        self.last = out
        self._check(self.checks, out)
        last = i == n_run - 1
        for rec in self.recorders:
            if out.k % rec.every == 0 or last:
                rec.record(out)
        model.commit(out)
        self._check(self.state_checks, out)
        for hook in self.after:
            hook(self)
        if self.progress is not None:
            self.progress(out.k, self.n_steps)
        return bool(self.stop_reason)

    def _check(self, checks, out: StepOutput) -> None:
        for check in checks:
            cause = check(out)
            if cause:
                raise SimulationDiverged(out.k, out.t, cause, self._partial())

    def _partial(self):
        for rec in self.recorders:
            fin = getattr(rec, "finish", None)
            if fin is not None:
                fin()
        return self.record()
