"""--quiet / --verbose on every command: what each level prints, and that Python warnings and
log records follow them. Tiny runs only."""

from __future__ import annotations

import json
import logging
import warnings

import pytest

from biofoil.apps import cli

COMMANDS = ["run", "validate", "plot", "bench", "sweep", "navigate", "train", "errormap", "demo"]


def invoke(*argv) -> tuple[int, str, str]:
    import contextlib
    import io

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), \
            pytest.raises(SystemExit) as exc:
        cli.main([str(a) for a in argv])
    return (exc.value.code or 0), out.getvalue(), err.getvalue()


def _registered() -> list[str]:
    """Every command, a group's as "group sub" (e.g. "benchmark street")."""
    import typer

    names = []
    for name, c in typer.main.get_command(cli.app).commands.items():
        if hasattr(c, "commands"):                  # a group (typer vendors its click)
            names += [f"{name} {sub}" for sub in c.commands]
        else:
            names.append(name)
    return sorted(names)


@pytest.mark.parametrize("cmd", sorted(set(COMMANDS) | set(_registered())))
def test_every_command_has_quiet_and_verbose(cmd):
    """Every registered command (not only the issue's nine; a group's subcommands too) takes
    both flags (refusing the two together is in the error battery)."""
    code, out, _ = invoke(*cmd.split(), "--help")
    assert code == 0
    for flag in ("--quiet", "-q", "--verbose", "-v"):
        assert flag in out, (cmd, flag)
    c = __import__("typer").main.get_command(cli.app)
    for part in cmd.split():
        c = c.commands[part]
    assert {"quiet", "verbose"} <= {p.name for p in c.params}


def test_warnings_and_log_records_follow_the_level(capsys):
    log = logging.getLogger("biofoil.test")
    with warnings.catch_warnings():
        cli._setup(quiet=False, verbose=False)
        warnings.warn("path too tight\nsecond line", UserWarning, stacklevel=1)
        log.info("hidden at the default level")
        log.warning("shown")
        err = capsys.readouterr().err.splitlines()
        assert err == ["warning: path too tight second line", "warning: biofoil.test: shown"]

        cli._setup(quiet=True, verbose=False)
        warnings.warn("silenced", UserWarning, stacklevel=1)
        log.warning("silenced too")
        log.error("errors still show")
        assert capsys.readouterr().err.splitlines() == ["error: biofoil.test: errors still show"]

        cli._setup(quiet=False, verbose=True)
        warnings.warn("with its source", DeprecationWarning, stacklevel=1)
        log.info("detail")
        err = capsys.readouterr().err.splitlines()
        assert len(err) == 2
        assert err[0].startswith("warning: with its source (DeprecationWarning, ")
        assert "test_verbosity.py" in err[0]
        assert err[1] == "info: biofoil.test: detail"


CASE = "[body]\nn_panels = 24\n[solver]\ndt = 0.05\nt_end = 0.15\n"


def test_run_levels(tmp_path):
    case = tmp_path / "c.toml"
    case.write_text(CASE)
    nc = tmp_path / "o.nc"
    code, out, err = invoke("run", case, "-o", nc)
    assert code == 0 and out.strip() == f"wrote {nc}" and err == ""
    code, out, err = invoke("run", case, "-o", nc, "-q")
    assert code == 0 and out == "" and err == ""
    code, out, err = invoke("run", case, "-o", nc, "-v", "--json")
    assert code == 0
    assert json.loads(out)["steps_recorded"] == 3          # stdout stays machine-readable
    lines = err.splitlines()
    assert all(ln.startswith("[") and " s] " in ln for ln in lines)   # elapsed-time stamps
    text = "\n".join(lines)
    assert "prescribed motion, 24 panels, dt = 0.05 s, t_end = 0.15 s (3 steps)" in text
    cfg = json.loads(text.split("resolved config: ", 1)[1].splitlines()[0])
    assert cfg["solver"]["core_c"] == 0.02 and cfg["motion"]["kind"] == "impulsive"  # defaults
    assert "run c.toml: 3/3 (100 %)" in text                                  # per-step progress
    assert "completed: 3 recorded steps in" in text                           # timing
    assert f"wrote {nc} ({nc.stat().st_size} bytes)" in text                  # where it went


def test_train_verbose_shows_each_trial(tmp_path):
    from biofoil.control.network import FEATURES, TARGET

    rows = [",".join(["case_id", *FEATURES, TARGET, "status"])]
    rows += [f"c{i},{i - 10},{0.01 * i},{0.1 - 0.01 * i},0.5,{i - 9},ok" for i in range(24)]
    table = tmp_path / "cases.csv"
    table.write_text("\n".join(rows) + "\n")
    model = tmp_path / "m.json"
    code, out, err = invoke("train", table, "-o", model, "--verbose")
    assert code == 0 and model.is_file(), err
    for h in ("[5, 5]", "[10, 10]", "[20, 20]"):
        assert f"hidden {h}: train rms" in err
    assert "chose " in err and f"wrote {model}" in err and "trained " in out
    code, out, err = invoke("train", table, "-o", model, "--quiet")
    assert code == 0 and out == "" and err == ""
