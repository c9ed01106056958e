"""`biofoil bench`'s report of its targets (issue [rl], "Done when"): each target met or the
factor it falls short by, and the measured profile of what is in the way."""

import math

import pytest

from biofoil.studies import bench
from biofoil.studies.bench_step import PROFILE_PARTS, step_profile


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


def test_step_profile_accounts_for_the_whole_case_and_restores_the_step():
    from biofoil.sim import model, record

    before = (model.UnsteadyFlow.__dict__["place"], model.blob_velocity,
              record.WorkRecorder.__dict__["record"])
    p = step_profile()
    assert (model.UnsteadyFlow.__dict__["place"], model.blob_velocity,
            record.WorkRecorder.__dict__["record"]) == before
    assert p["steps"] == 700
    assert set(p["parts_s"]) == set(PROFILE_PARTS)
    # exclusive times: every timed part is positive and they add up to the total
    assert all(p["parts_s"][k] > 0 for k in PROFILE_PARTS if k != "phase_fallback")
    assert sum(p["parts_s"].values()) == pytest.approx(p["total_s"], rel=1e-9)
    assert sum(p["shares"].values()) == pytest.approx(1.0, rel=1e-9)
    assert p["calls"]["placement"] == 700 and p["calls"]["recorders"] == 3 * 700
