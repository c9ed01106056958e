"""Core physics modules import only numpy / scipy / numba."""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "biofoil"
CORE = ["geometry", "kinematics", "singularities", "panel", "wake", "loads", "model"]
FORBIDDEN = {"matplotlib", "sklearn", "dask", "typer", "rich", "xarray", "pydantic",
             "gymnasium", "h5netcdf"}


@pytest.mark.parametrize("mod", CORE)
def test_core_imports(mod):
    tree = ast.parse((SRC / f"{mod}.py").read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names.add(node.module.split(".")[0])
        elif isinstance(node, ast.ImportFrom) and node.level > 0 and node.module:
            assert node.module.split(".")[0] not in {"config", "cli", "plotting", "io",
                                                     "simulation"}, (mod, node.module)
    assert not (names & FORBIDDEN), (mod, names & FORBIDDEN)
