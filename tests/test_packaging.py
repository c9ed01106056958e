"""What a non-editable install (`pip install .`, the README's first command) ships: every
non-Python file in the package is matched by pyproject's package-data, and every folder of
modules is a regular package (setuptools' find only collects folders with __init__.py).
Checked on the source tree, without building a wheel; `biofoil demo` in a fresh virtual
environment was checked by hand (docs/cli.md)."""

import tomllib
from fnmatch import fnmatch
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "src" / "biofoil"


def _patterns() -> list[str]:
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())
    return cfg["tool"]["setuptools"]["package-data"]["biofoil"]


def test_every_data_file_is_package_data():
    pats = _patterns()
    files = [f.relative_to(PKG).as_posix() for f in PKG.rglob("*")
             if f.is_file() and "__pycache__" not in f.parts and f.suffix not in (".py", ".pyc")]
    assert "data/paper_nn.json" in files and "data/paper_sweep_cases.csv" in files
    missing = [f for f in files if not any(fnmatch(f, p) for p in pats)]
    assert not missing, f"not in [tool.setuptools.package-data]: {missing}"


def test_every_module_folder_is_a_package():
    for d in [PKG, *[p for p in PKG.rglob("*") if p.is_dir() and p.name != "__pycache__"]]:
        if any(d.glob("*.py")):
            assert (d / "__init__.py").is_file(), f"{d} has modules but no __init__.py"


def test_runtime_data_lives_inside_the_package():
    import biofoil
    from biofoil.control.network import shipped_model_path

    p = shipped_model_path()
    assert p.is_file() and Path(biofoil.__file__).resolve().parent in p.resolve().parents
