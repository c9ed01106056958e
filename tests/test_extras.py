"""The optional extras (pyproject's [project.optional-dependencies]): `pip install .` runs the
package without gymnasium or dask, `import biofoil.envs` then fails with one line naming
`pip install 'biofoil[rl]'`. Each check runs in a subprocess whose preamble blocks the
optional modules (``sys.modules[name] = None`` makes any import of them raise ImportError),
so it proves what a machine without the extras sees even though the test environment has
them."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BLOCKED = ("gymnasium", "dask", "distributed")
PREAMBLE = ("import sys\n"
            f"for _m in {BLOCKED!r}:\n"
            "    sys.modules[_m] = None\n")
CLI = PREAMBLE + ("from biofoil.apps.cli import main\n"
                  "sys.argv = ['biofoil', *sys.argv[1:]]\n"
                  "main()\n")


def _py(code: str, *args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, cwd=ROOT)


def _extras() -> dict[str, list[str]]:
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())
    return cfg["project"]["optional-dependencies"]


def _names(reqs: list[str]) -> set[str]:
    import re

    return {re.split(r"[\[<>=!~; ]", r, maxsplit=1)[0].lower() for r in reqs}


def test_extras_are_defined():
    """Core installs neither optional library; each extra holds its own; [test] holds what
    the suite imports (gymnasium for tests/test_envs.py, dask for the Dask sweep test)."""
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())
    core = _names(cfg["project"]["dependencies"])
    ex = _extras()
    assert not core & {"gymnasium", "dask", "distributed", "stable-baselines3"}, core
    assert {"numpy", "scipy", "numba", "matplotlib", "typer", "scikit-learn"} <= core
    assert "dask[distributed]" in ex["dask"][0]
    assert {"gymnasium", "stable-baselines3"} <= _names(ex["rl"])
    assert {"pytest", "hypothesis", "ruff", "gymnasium", "dask"} <= _names(ex["test"])
    assert any("dask[distributed]" in r for r in ex["test"])


def test_the_blocking_preamble_blocks():
    """The preamble itself works: gymnasium and dask cannot be imported after it."""
    p = _py(PREAMBLE + "import importlib\n"
            "for m in ('gymnasium', 'dask', 'dask.distributed'):\n"
            "    try:\n"
            "        importlib.import_module(m)\n"
            "    except ImportError:\n"
            "        print('blocked', m)\n")
    assert p.returncode == 0, p.stderr
    assert p.stdout.count("blocked") == 3, p.stdout


def test_import_and_load_case_without_optional_extras():
    code = PREAMBLE + (
        "import biofoil\n"
        "c = biofoil.load_case(sys.argv[1])\n"
        "print(type(c).__name__, c.body.n_panels)\n"
        "assert not any(m.split('.')[0] in ('gymnasium', 'dask', 'distributed')\n"
        "               for m, v in sys.modules.items() if v is not None)\n")
    p = _py(code, ROOT / "examples" / "plunge.toml")
    assert p.returncode == 0, p.stderr
    assert p.stdout.split()[-1] == "80", p.stdout


def test_run_without_optional_extras(tmp_path):
    """A short `biofoil run` of examples/plunge.toml (t_end cut to ten steps)."""
    text = (ROOT / "examples" / "plunge.toml").read_text()
    lines = [("t_end = 0.2" if ln.startswith("t_end") else ln) for ln in text.splitlines()]
    case = tmp_path / "plunge.toml"
    case.write_text("\n".join(lines) + "\n")
    out = tmp_path / "plunge.nc"
    p = _py(CLI, "run", case, "-o", out, "--json")
    assert p.returncode == 0, p.stderr
    summ = json.loads(p.stdout)
    assert summ["status"] == "completed" and summ["steps_recorded"] >= 5, summ
    assert out.stat().st_size > 1000


def test_validate_without_optional_extras():
    p = _py(CLI, "validate", "cylinder", "--quick", "--json")
    assert p.returncode == 0, p.stderr
    assert '"passed": true' in p.stdout


def test_serial_sweep_without_dask(tmp_path):
    """A one-case sweep in this process (no Dask, no pool), short ramps. At the paper's dt:
    this case (0.52 m/s, 220 deg/s ramps) loses its Kutta root at 4 x or 2 x dt with either
    load model."""
    out = tmp_path / "sw"
    p = _py(CLI, "sweep", "--random", "1", "--workers", "0", "--dt", "0.0025", "--t-cmd0", "0.2",
            "--dt1", "0.3", "--dt2", "0.1", "-o", out, "-q")
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["done"] == 1, p.stdout
    assert (out / "cases.csv").read_text().count("\n") == 2


def test_envs_without_gymnasium_names_the_rl_extra():
    p = _py(PREAMBLE + "import biofoil.envs\n")
    assert p.returncode == 1
    last = p.stderr.strip().splitlines()[-1]
    assert last.startswith("ImportError: ") and "pip install 'biofoil[rl]'" in last, p.stderr
    assert "gymnasium" in last


def test_envs_message_is_one_line():
    """Caught in code, the error's text is the single line a user sees."""
    p = _py(PREAMBLE + (
        "try:\n"
        "    import biofoil.envs\n"
        "except ImportError as e:\n"
        "    print(repr(str(e)))\n"))
    assert p.returncode == 0, p.stderr
    msg = ast.literal_eval(p.stdout.strip())
    assert "\n" not in msg and "biofoil[rl]" in msg, msg


def test_sweep_on_a_scheduler_without_dask_names_the_dask_extra(tmp_path):
    """A usage error (exit 2, one line naming the extra), not a traceback."""
    p = _py(CLI, "sweep", "--random", "1", "--scheduler", "tcp://127.0.0.1:1", "-o",
            tmp_path / "sw", timeout=60)
    assert p.returncode == 2, p.stderr
    assert "Traceback" not in p.stderr
    assert any("biofoil[dask]" in ln for ln in p.stderr.splitlines()), p.stderr
