"""Today's figures reproduced (issue [design]: no restructuring may change a result).

The recorded set (tests/regression/data, made by ``python tests/regression/record.py`` from the
code before the restructuring) is reproduced through the public interface: the compiled path
to 1e-10 relative, the NumPy reference path (BIOFOIL_BACKEND=numpy) on a subset to 1e-12
(the issue asks 1e-9; the reference path is deterministic, and 1e-9 is about the gap between
the two backends, so it could not tell one from the other). The
long set (full validate, the paper sweep, the full error map) is checked by
``python tests/regression/record.py --check --full``.
"""

import json
from pathlib import Path

import pytest

from . import record

ABS = 1e-12  # figures at round-off level (Kelvin's residual, zeros) compare absolutely


def _check(name, tmp_path, backend, rtol):
    env = {"BIOFOIL_BACKEND": backend}
    want = json.loads(record.data_file(name, backend).read_text())
    got = record.produce(name, Path(tmp_path), env=env)
    bad = record.compare(name, got, want, rtol, ABS)
    assert not bad, "\n".join(bad[:20])
    assert len(want) > 0


@pytest.mark.parametrize("name", record.QUICK)
def test_compiled_path_reproduces_recorded_figures(name, tmp_path):
    _check(name, tmp_path, "numba", 1e-10)


@pytest.mark.parametrize("name", ["sweep_random", "env_rollout"])
def test_numpy_path_reproduces_recorded_figures(name, tmp_path):
    _check(name, tmp_path, "numpy", 1e-12)


def test_compare_catches_a_change():
    """The comparison itself fails on a change of 1e-9 relative and on a missing figure."""
    want = {"a": 1.0, "b": 2.0}
    assert record.compare("t", {"a": 1.0 + 1e-9, "b": 2.0}, want, 1e-10)
    assert record.compare("t", {"a": 1.0}, want, 1e-10)
    assert not record.compare("t", {"a": 1.0 + 1e-11, "b": 2.0}, want, 1e-10)
