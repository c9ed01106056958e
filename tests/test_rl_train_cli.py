"""`biofoil rl-train` (issue [rl] item 5): bad options and a missing [rl] extra are one line,
exit 2, nothing written (the training itself needs the extra and hours; docs/envs.md)."""

import sys

import pytest

from conftest import invoke


@pytest.mark.parametrize("args, key", [
    (["--seeds", "0,x"], "--seeds"), (["--seeds", "1,1"], "--seeds"),
    (["--steps", "0"], "--steps"), (["--eval-every", "0"], "--eval-every"),
    (["--envs", "0"], "--envs")])
def test_bad_options_exit_2_naming_the_flag(tmp_path, args, key):
    out = tmp_path / "rl"
    code, _, err = invoke("rl-train", "-o", out, *args)
    assert code == 2 and key in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_without_the_rl_extra_it_names_the_extra(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)   # import fails
    out = tmp_path / "rl"
    code, _, err = invoke("rl-train", "-o", out, "--steps", "10")
    assert code == 2 and "biofoil[rl]" in err and not out.exists()


def test_other_options_in_a_trained_directory_exit_2(tmp_path):
    from biofoil.apps.rl_train import check_options

    d = tmp_path / "rl"
    d.mkdir()
    check_options(d, 1000, 500)                # writes options.json
    check_options(d, 1000, 500)                # the same: accepted
    before = (d / "options.json").read_text()
    code, _, err = invoke("rl-train", "-o", d, "--steps", "2000", "--eval-every", "500")
    assert code == 2 and "--steps" in err and len(err.strip().splitlines()) == 1
    code, _, err = invoke("rl-train", "-o", d, "--steps", "1000", "--eval-every", "250")
    assert code == 2 and "--eval-every" in err
    assert (d / "options.json").read_text() == before and sorted(d.iterdir()) == [
        d / "options.json"]
