"""Ctrl-C and SIGTERM as the program can take them: :class:`Interrupt` and the gate that
decides where a signal handler may raise it (``sim.clock`` holds it to the end of a step;
the command line's handlers call :meth:`InterruptGate.signal`).

Base-level module: standard library only.
"""

from __future__ import annotations


class Interrupt(KeyboardInterrupt):
    """Ctrl-C (``signum`` 2) or SIGTERM (15), raised where the program may stop."""

    def __init__(self, signum: int = 2):
        super().__init__()
        self.signum = signum


class InterruptGate:
    """Where a signal handler may raise. Inside a step (compiled kernels must not be left
    mid-call: numba then returns with an exception set, and a step's record would be half
    written) the handler only notes the signal, and the clock raises it as soon as the step
    is whole; elsewhere it raises at once."""

    def __init__(self):
        self.in_step = False
        self.pending: int | None = None

    def signal(self, signum: int) -> None:
        """Called by a signal handler: note the signal inside a step, raise it outside."""
        if self.in_step:
            self.pending = signum
            return
        raise Interrupt(signum)


GATE = InterruptGate()
