"""`biofoil bench`'s report of its targets (issue [rl], "Done when"): each target met or the
factor it falls short by, and the measured profile of what is in the way."""

import math

import pytest

from biofoil.studies import bench
from biofoil.studies.bench_step import PROFILE_PARTS, profile_targets, step_profile


def test_verdicts_upper_and_lower_bounds():
    t = {"training_case_s": 0.15, "env_actions_per_s": 100.0, "startup_one_step_run_s": 1.5}
    v = bench.verdicts({"training_case_s": 0.30, "env_actions_per_s": 10.0,
                        "startup_one_step_run_s": 1.2}, t)
    assert v["training_case_s"]["bound"] == "at most"
    assert v["training_case_s"]["met"] is False
    assert v["training_case_s"]["factor_off"] == pytest.approx(2.0)
    assert v["env_actions_per_s"]["bound"] == "at least"
    assert v["env_actions_per_s"]["met"] is False
    assert v["env_actions_per_s"]["factor_off"] == pytest.approx(10.0)
    assert v["startup_one_step_run_s"]["met"] is True
    assert v["startup_one_step_run_s"]["factor_off"] == pytest.approx(0.8)


def test_verdicts_exact_target_is_met_and_missing_figures_are_none():
    v = bench.verdicts({"env_busy_over_quiet": 0.8, "training_case_s": "not measured"},
                       {"env_busy_over_quiet": 0.8, "training_case_s": 0.15,
                        "startup_one_step_run_s": 1.5})
    assert v["env_busy_over_quiet"]["met"] is True
    assert v["training_case_s"]["met"] is None and v["training_case_s"]["measured"] is None
    assert v["startup_one_step_run_s"]["factor_off"] is None
    assert bench.verdicts({"env_actions_per_s": 0.0},
                          {"env_actions_per_s": 100.0})["env_actions_per_s"]["factor_off"] \
        == math.inf


def test_every_lower_bound_is_a_target():
    assert bench.AT_LEAST <= set(bench.TARGETS)


def _owned():
    return [(o, n, o.__dict__[n] if isinstance(o, type) else getattr(o, n))
            for o, n, _ in profile_targets()]


def test_step_profile_times_the_fused_step_and_restores_it():
    before = _owned()
    p = step_profile()
    assert all(a[2] is b[2] for a, b in zip(before, _owned(), strict=True))
    assert p["steps"] == 700
    assert set(p["parts_s"]) == set(PROFILE_PARTS)
    # the wrapping left the fused path on: every instant went through it, none handed back
    assert p["calls"]["fused_instant"] == 700 and p["fused_handed_back"] == 0
    assert p["calls"]["placement"] == 700 and p["calls"]["recorders"] == 3 * 700
    # exclusive times: each timed part positive, and the untimed rest too (a part charged
    # twice would eat into it)
    assert all(p["parts_s"][k] > 0 for k in PROFILE_PARTS)
    assert p["parts_s"]["other"] < 0.5 * p["total_s"]


def test_step_profile_restores_the_step_when_the_case_fails():
    from biofoil.sim import freeswim

    before = _owned()
    calls = []

    def case():
        calls.append(1)
        if len(calls) == 2:   # the timed run (the first is the warm-up)
            freeswim.Swimmer.deform(None, 0.0)

    with pytest.raises(Exception):  # noqa: B017 (whatever the bare call raises)
        step_profile(case)
    assert all(a[2] is b[2] for a, b in zip(before, _owned(), strict=True))
