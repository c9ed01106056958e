"""The simulation clock (sim.clock.Simulation): the order of a step's hooks, recorders and
checks, the partial record of a divergence, and a prescribed run that goes non-finite."""

from dataclasses import dataclass, field

import numpy as np
import pytest

from biofoil.config import parse_case
from biofoil.flow.panel import SolverError
from biofoil.sim.clock import Recorder, Simulation, SimulationDiverged, StepOutput
from biofoil.sim.model import UnsteadyFlow
from biofoil.sim.simulation import run_case


@dataclass
class Counter:
    """A model whose state is a number: step k solves x = k, commit takes it on."""

    k: int = 0
    x: float = 0.0
    fail_at: int = -1
    log: list = field(default_factory=list)

    @property
    def t(self) -> float:
        return (self.k + 1) * 0.1

    def step(self) -> StepOutput:
        if self.k + 1 == self.fail_at:
            raise SolverError("no fixed point")
        self.log.append(("step", self.k + 1))
        return StepOutput(self.k + 1, self.t, float(self.k + 1), None, self.k + 1, {})

    def commit(self, out: StepOutput) -> None:
        self.log.append(("commit", out.k))
        self.k, self.x = out.k, out.instant


class Rec(Recorder):
    def __init__(self, every=1, log=None):
        self.every, self.ks, self.log = every, [], log

    def record(self, out):
        self.ks.append(out.k)
        if self.log is not None:
            self.log.append(("record", out.k))

    def result(self):
        return list(self.ks)


def test_recorders_every_and_the_last_step():
    m = Counter()
    r1, r3 = Rec(1), Rec(3)
    Simulation(m, 10, recorders=[r1, r3]).run()
    assert r1.ks == list(range(1, 11))
    assert r3.ks == [3, 6, 9, 10]          # every third step and the last
    assert m.k == 10 and m.x == 10.0


def test_order_of_hooks_controller_recorders_commit():
    m = Counter()
    calls = []
    sim = Simulation(m, 6, recorders=[Rec(1, m.log)], sampling_steps=3,
                     before=[lambda s: m.log.append(("before", m.k))],
                     after=[lambda s: m.log.append(("after", m.k))],
                     controller=lambda s: m.log.append(("control", m.k)),
                     progress=lambda k, n: calls.append((k, n)))
    assert sim.run() == ""
    assert m.log[:6] == [("before", 0), ("control", 0), ("step", 1), ("record", 1),
                         ("commit", 1), ("after", 1)]
    assert [e for e in m.log if e[0] == "control"] == [("control", 0), ("control", 3)]
    assert calls == [(k, 6) for k in range(1, 7)]


def test_a_stop_ends_the_run_and_run_resumes():
    m = Counter()
    sim = Simulation(m, 100, after=[lambda s: s.stop("five") if m.k == 5 else None])
    assert sim.run() == "five" and m.k == 5
    sim.after = []
    assert sim.run(3) == "" and m.k == 8
    sim.before = [lambda s: s.stop("at once")]
    assert sim.run() == "at once" and m.k == 8   # a before-hook stop takes no step


def test_instant_check_stops_before_recording_and_taking_the_step_on():
    m = Counter()
    rec = Rec(1)
    sim = Simulation(m, 10, recorders=[rec], checks=[lambda o: "bad" if o.k == 4 else ""])
    with pytest.raises(SimulationDiverged, match=r"step 4 \(t = 0.4 s\): bad") as e:
        sim.run()
    assert e.value.record == [1, 2, 3] and m.k == 3


def test_state_check_stops_after_recording_and_taking_the_step_on():
    m = Counter()
    sim = Simulation(m, 10, recorders=[Rec(1)],
                     state_checks=[lambda o: "runaway" if o.state == 4 else ""])
    with pytest.raises(SimulationDiverged, match="step 4") as e:
        sim.run()
    assert e.value.record == [1, 2, 3, 4] and m.k == 4


def test_solver_error_is_a_divergence_with_the_partial_record():
    m = Counter(fail_at=3)
    with pytest.raises(SimulationDiverged, match=r"step 3 .*no fixed point") as e:
        Simulation(m, 10, recorders=[Rec(1)]).run()
    assert e.value.record == [1, 2] and m.k == 2


def test_prescribed_run_going_non_finite_keeps_the_finite_steps(monkeypatch):
    """Loads that turn NaN at step 4: the run stops there with the three finite steps
    recorded and the wake as it was after step 3 (the bad instant is never shed)."""
    loads = UnsteadyFlow.loads

    def bad_loads(self, t, pose, body, sol):
        r = loads(self, t, pose, body, sol)
        if abs(t - 0.08) < 1e-12:
            r.fx = float("nan")
        return r

    monkeypatch.setattr(UnsteadyFlow, "loads", bad_loads)
    case = parse_case({"body": {"shape": "naca0012", "n_panels": 24},
                       "motion": {"kind": "impulsive", "speed": 1.0, "alpha_deg": 5.0},
                       "solver": {"dt": 0.02, "t_end": 0.2}})
    with pytest.raises(SimulationDiverged, match="step 4 .*non-finite loads") as e:
        run_case(case)
    rec = e.value.record
    assert len(rec.time) == 3 and np.all(np.isfinite(rec.fx))
    assert rec.final_wake.shape == (3, 3)


def test_a_signal_during_a_step_is_held_to_the_end_of_the_step():
    """A handler firing inside a step (e.g. in a compiled kernel) only notes the signal; the
    step completes, is recorded and taken on, then the run stops as interrupted."""
    from biofoil.interrupts import GATE
    from biofoil.sim.clock import SimulationInterrupted

    class Signalled(Counter):
        def step(self):
            out = super().step()
            if out.k == 3:
                GATE.signal(15)          # what the SIGTERM handler does mid-step
            return out

    m = Signalled()
    m.dt = 0.1
    with pytest.raises(SimulationInterrupted) as e:
        Simulation(m, 10, recorders=[Rec(1)]).run()
    assert e.value.signum == 15 and e.value.record == [1, 2, 3] and m.k == 3
    assert GATE.pending is None and not GATE.in_step
    with pytest.raises(KeyboardInterrupt):
        GATE.signal(2)                    # outside a step it raises at once
