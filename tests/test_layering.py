"""The architecture as a test (docs/architecture.md): imports point down the layers, core
physics imports only numpy / scipy / numba, no private name crosses a module, no file is long.
"""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "biofoil"

# Layer of each top-level module or subpackage; a module may import only from its own layer
# or below (lower number). The base (defaults, config, options, io) is below everything.
LAYER = {"defaults": 0, "interrupts": 0, "config": 1, "options": 1, "io": 1, "schema": 1,
         "netcdf": 1,
         "body": 2, "flow": 3, "sim": 4, "control": 5,
         "studies": 6, "apps": 7, "envs": 8, "__init__": 8, "__main__": 9}
CORE = {"body", "flow"}          # numpy / scipy / numba only
NUMERIC = {"numpy", "scipy", "numba"}
EDGE_ONLY = {"matplotlib", "sklearn", "dask", "distributed", "typer", "rich", "xarray",
             "gymnasium", "h5netcdf", "h5py", "pydantic"}
EDGE_OK = {  # layer -> third-party packages it may import (lazily where heavy)
    "config": {"pydantic"}, "options": {"pydantic"}, "io": {"xarray", "h5netcdf", "h5py"},
    "netcdf": {"xarray", "h5netcdf", "h5py"},
    "control": {"sklearn", "pydantic"}, "studies": {"dask", "distributed", "matplotlib",
                                                    "pydantic", "xarray"},
}
MAX_LINES = 450
def _modules():
    return sorted(p for p in SRC.rglob("*.py") if "__pycache__" not in p.parts)


def _unit(path: Path) -> str:
    rel = path.relative_to(SRC)
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


def _dotted(path: Path) -> list[str]:
    rel = path.relative_to(SRC).with_suffix("")
    parts = list(rel.parts)
    return parts[:-1] if parts[-1] == "__init__" else parts


def _imports(path: Path):
    """(absolute biofoil-relative dotted target, imported names) of every relative import, and
    the set of third-party top-level packages imported."""
    tree = ast.parse(path.read_text())
    pkg = _dotted(path)
    if path.name != "__init__.py":
        pkg = pkg[:-1]
    internal, external = [], set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                top = a.name.split(".")[0]
                if top == "biofoil":
                    internal.append((a.name.split(".")[1:], []))
                else:
                    external.add(top)
        elif isinstance(node, ast.ImportFrom):
            names = [a.name for a in node.names]
            if node.level == 0:
                top = node.module.split(".")[0]
                if top == "biofoil":
                    internal.append((node.module.split(".")[1:], names))
                else:
                    external.add(top)
            else:
                base = pkg[: len(pkg) - (node.level - 1)]
                internal.append((base + (node.module.split(".") if node.module else []),
                                 names))
    return internal, external


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(SRC)))
def test_imports_point_down(path):
    me = _unit(path)
    for target, names in _imports(path)[0]:
        units = [target[0]] if target else [n for n in names if n in LAYER]
        for u in units:
            assert u in LAYER, f"{me} imports {u}, which has no layer"
            assert LAYER[u] <= LAYER[me], f"{me} imports {'.'.join(target) or names}"


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(SRC)))
def test_third_party_imports_stay_at_their_layer(path):
    me = _unit(path)
    ext = _imports(path)[1]
    if me in CORE:
        allowed = NUMERIC
        assert not (ext & (EDGE_ONLY | {"pydantic"})), (me, ext)
        assert ext - {"__future__"} <= allowed | _stdlib(), (me, ext - allowed - _stdlib())
    elif LAYER[me] < LAYER["apps"]:
        bad = (ext & EDGE_ONLY) - EDGE_OK.get(me, set())
        assert not bad, (me, bad)


def _stdlib():
    import sys

    return set(sys.stdlib_module_names)


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(SRC)))
def test_no_private_name_crosses_a_module(path):
    """``from x import _name`` and ``module._name`` on an imported biofoil module are private
    names used outside their module."""
    tree = ast.parse(path.read_text())
    mods = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.level > 0 or
                                                 (node.module or "").startswith("biofoil")):
            for a in node.names:
                assert not (a.name.startswith("_") and not a.name.startswith("__")), \
                    f"imports private {a.name} from {node.module}"
                mods.add(a.asname or a.name)
        elif isinstance(node, ast.Import):     # import biofoil.x as m; m._y
            mods |= {a.asname for a in node.names
                     if a.name.startswith("biofoil") and a.asname}
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                and node.value.id in mods and node.attr.startswith("_")
                and not node.attr.startswith("__")):
            raise AssertionError(f"uses {node.value.id}.{node.attr}")


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(SRC)))
def test_no_file_over_limit(path):
    n = len(path.read_text().splitlines())
    assert n <= MAX_LINES, f"{n} lines"


def test_layers_cover_every_unit():
    assert {_unit(p) for p in _modules()} <= set(LAYER)
