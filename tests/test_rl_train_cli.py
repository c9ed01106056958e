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


def test_learning_curves_mean_and_spread_over_seeds(tmp_path):
    """rl_train.curves on the seeds' common steps (a seed cut short leaves its extra row
    out) and plot_curves' PNG."""
    from biofoil.apps.rl_train import CURVE_COLUMNS, curves, plot_curves

    rms = {0: [0.4, 0.1, 0.05], 1: [0.2, 0.3]}
    for s, vals in rms.items():
        d = tmp_path / f"seed_{s}"
        d.mkdir()
        lines = [",".join(CURVE_COLUMNS)] + [f"{s},{1000 * (i + 1)},1,1,{-10 * v},{v},{2 * v}"
                                             for i, v in enumerate(vals)]
        (d / "curve.csv").write_text("\n".join(lines) + "\n")
    c = curves(tmp_path)
    assert c["steps"] == [1000, 2000] and c["seeds"] == 2
    assert c["eval_rms_c"]["mean"] == pytest.approx([0.3, 0.2])
    assert c["eval_rms_c"]["min"] == pytest.approx([0.2, 0.1])
    assert c["mean_reward"]["max"] == pytest.approx([-2.0, -1.0])
    png = plot_curves(tmp_path, tmp_path / "c.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
