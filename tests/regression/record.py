"""The regression set: today's figures, recorded so that a restructuring can prove it changed
no result (issue [design]).

    python tests/regression/record.py            # re-record the quick set (tests/regression/data)
    python tests/regression/record.py --full     # also the long set (full validate, paper sweep,
                                                 # error map), ~3 min on 2 cores
    python tests/regression/record.py --check [--full]   # compare instead of record
    python tests/regression/record.py --backend numpy --only sweep_random,env_rollout

Deliberate changes since the set was first recorded (before the restructuring, 5bdeb1e):
* issue [fidelity] 6: the shipped paper network re-chosen by a held-out split by case ((5, 5)
  hidden nodes instead of (20, 20)): navigate_square, errormap_short and errormap_full were
  re-recorded with it (the square's rms error 0.03798 -> 0.03515 c). Nothing else changed.
* issue [fidelity] 5: navigation and the Gym env default to smooth (C2) trailing-edge ramps:
  navigate_square and env_rollout re-recorded (the error map keeps the paper's linear ramps).
* issue [fidelity] 2: the force is the rate of change of the fluid's impulse by default
  ([solver] loads = "impulse"); the sweep samples the state at or just before each command
  time; the paper sweep, the shipped network ((20, 20) now) and the forward model were
  regenerated: every figure of the set re-recorded (validate_quick's plunge thrust 0.0734 ->
  0.0767, the square's rms 0.0312 -> 0.0389 c).

The quick set is reproduced by ``tests/regression/test_regression.py`` (compiled path to 1e-10
relative, NumPy path to 1e-9 on a subset). Every figure is produced through the public
interface (the ``biofoil`` command and the top-level Python API), so it survives moves inside
the package.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
DATA = HERE / "data"
ROOT = HERE.parents[1]
EXAMPLES = ROOT / "examples"


def biofoil(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    e = dict(os.environ)
    e.update(env or {})
    r = subprocess.run([sys.executable, "-m", "biofoil", *args], capture_output=True,
                       text=True, env=e, cwd=ROOT)
    if r.returncode != 0:
        raise RuntimeError(f"biofoil {' '.join(args)} exited {r.returncode}: {r.stderr[-2000:]}")
    return r


def numbers(obj, prefix: str = "") -> dict[str, float]:
    """Every finite or non-finite number in a JSON-like object, by a dotted path (lists of
    named dicts are keyed by their name)."""
    out: dict[str, float] = {}
    if isinstance(obj, bool):
        out[prefix] = float(obj)
    elif isinstance(obj, int | float):
        out[prefix] = float(obj)
    elif isinstance(obj, dict):
        for k, v in obj.items():
            out.update(numbers(v, f"{prefix}.{k}" if prefix else str(k)))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            key = v.get("name") or v.get("quantity") if isinstance(v, dict) else None
            out.update(numbers(v, f"{prefix}[{key if key else i}]"))
    return out


def table(path: Path) -> dict[str, float]:
    """Numeric cells of a CSV, keyed 'row<i>.<column>' (rows in file order)."""
    out = {}
    with open(path, newline="") as f:
        for i, row in enumerate(csv.DictReader(f)):
            for k, v in row.items():
                try:
                    out[f"row{i}.{k}"] = float(v)
                except (TypeError, ValueError):
                    pass
    return out


# ------------------------------------------------------------------------------------------
# The figures
# ------------------------------------------------------------------------------------------
def validate_quick(env=None) -> dict[str, float]:
    rep = json.loads(biofoil("validate", "--quick", "--json", env=env).stdout)
    return {k: v for k, v in numbers(rep["cases"]).items()
            if ".measured" in k or ".reference" in k}


def validate_full(env=None) -> dict[str, float]:
    rep = json.loads(biofoil("validate", "--json", env=env).stdout)
    return {k: v for k, v in numbers(rep["cases"]).items()
            if ".measured" in k or ".reference" in k}


def sweep_random(tmp: Path, env=None, n: int = 3) -> dict[str, float]:
    d = tmp / "sweep"
    biofoil("sweep", "--random", str(n), "--seed", "7", "-o", str(d), "--workers", "0", "-q",
            env=env)
    return table(d / "cases.csv")


def sweep_paper(tmp: Path, env=None) -> dict[str, float]:
    d = tmp / "paper"
    biofoil("sweep", "--paper", "-o", str(d), "-q", env=env)
    return table(d / "cases.csv")


def errormap_short(tmp: Path, env=None) -> dict[str, float]:
    d = tmp / "em"
    biofoil("errormap", "-o", str(d), "--radii", "8", "--speeds", "2.2", "--length-c", "4",
            "--workers", "0", "-q", env=env)
    return table(d / "errormap.csv")


def errormap_full(tmp: Path, env=None) -> dict[str, float]:
    d = tmp / "emfull"
    biofoil("errormap", "-o", str(d), "-q", env=env)
    return table(d / "errormap.csv")


def navigate_square(tmp: Path, env=None) -> dict[str, float]:
    r = biofoil("navigate", str(EXAMPLES / "case2_square.toml"), "-o", str(tmp / "sq"),
                "--json", "-q", env=env)
    s = json.loads(r.stdout)
    return {k: v for k, v in numbers(s).items() if "wall" not in k and "elapsed" not in k}


ENV_ACTIONS = (0.0, 0.4, 0.4, -0.3, -0.8, 0.1, 0.6, 0.0)


def env_rollout(env=None) -> dict[str, float]:
    """A WaypointEnv rollout of fixed actions on a fixed arc (run in a subprocess so that the
    backend variable applies)."""
    code = f"""
import json, numpy as np, biofoil
pts = [[-0.612 * 8 * np.sin(p), 0.612 * 8 * (1 - np.cos(p))] for p in np.linspace(0, 1.5, 13)]
e = biofoil.WaypointEnv({{"initial": {{"speed": 1.2}}}}, pts, max_time_s=30.0)
obs, info = e.reset(seed=3)
out = {{"obs0": obs.tolist()}}
for i, a in enumerate({ENV_ACTIONS!r}):
    obs, r, term, trunc, info = e.step(np.array([a], dtype=np.float32))
    out[f"obs{{i+1}}"] = obs.tolist()
    out[f"reward{{i+1}}"] = float(r)
    out[f"x{{i+1}}"] = e.swimmer.state.x
    out[f"y{{i+1}}"] = e.swimmer.state.y
    out[f"theta{{i+1}}"] = e.swimmer.state.theta
print(json.dumps(out))
"""
    e = dict(os.environ)
    e.update(env or {})
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=e,
                       cwd=ROOT)
    if r.returncode != 0:
        raise RuntimeError(r.stderr[-2000:])
    return numbers(json.loads(r.stdout.strip().splitlines()[-1]))


QUICK = ("validate_quick", "sweep_random", "errormap_short", "navigate_square", "env_rollout")
FULL = ("validate_full", "sweep_paper", "errormap_full")


def produce(name: str, tmp: Path, env=None) -> dict[str, float]:
    fn = globals()[name]
    return fn(env=env) if name in ("validate_quick", "validate_full", "env_rollout") \
        else fn(tmp, env=env)


def data_file(name: str, backend: str = "numba") -> Path:
    """The recorded figures of ``name`` on a backend (the NumPy path has its own file: it
    differs from the compiled path by round-off that grows to ~1e-9 over a free swim)."""
    return DATA / (f"{name}.json" if backend == "numba" else f"{name}_{backend}.json")


def compare(name: str, got: dict, want: dict, rtol: float, atol: float = 1e-12) -> list[str]:
    """Mismatches (missing keys, or |got - want| > rtol |want| + atol)."""
    bad = []
    for k, w in want.items():
        if k not in got:
            bad.append(f"{name}: {k} missing")
            continue
        g = got[k]
        if math.isnan(w) and math.isnan(g):
            continue
        if not abs(g - w) <= rtol * abs(w) + atol:
            rel = abs(g - w) / max(abs(w), 1e-300)
            bad.append(f"{name}: {k} = {g!r}, recorded {w!r} (rel {rel:.2e})")
    return bad


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--full", action="store_true")
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--only", default="")
    ap.add_argument("--rtol", type=float, default=1e-10)
    ap.add_argument("--backend", default="numba", choices=("numba", "numpy"))
    a = ap.parse_args()
    env = {"BIOFOIL_BACKEND": a.backend}
    names = QUICK + (FULL if a.full else ())
    if a.only:
        names = tuple(a.only.split(","))
    DATA.mkdir(parents=True, exist_ok=True)
    fails = []
    with tempfile.TemporaryDirectory() as t:
        for name in names:
            got = produce(name, Path(t), env=env)
            f = data_file(name, a.backend)
            if a.check:
                bad = compare(name, got, json.loads(f.read_text()), a.rtol)
                print(f"{name}: {len(got)} figures, {len(bad)} off")
                fails += bad
            else:
                f.write_text(json.dumps(got, indent=1, sort_keys=True) + "\n")
                print(f"{name}: {len(got)} figures recorded")
    for b in fails[:50]:
        print(b)
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
