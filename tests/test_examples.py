"""The example scripts run (at tiny sizes)."""

import subprocess
import sys
from pathlib import Path

EX = Path(__file__).resolve().parents[1] / "examples"


def test_navigate_square_script():
    p = subprocess.run([sys.executable, str(EX / "navigate_square.py"), "1.0"],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert "rms error" in p.stdout


def test_python_api_exports():
    import biofoil

    for name in biofoil.__all__:
        assert getattr(biofoil, name) is not None


def test_readme_python_example_runs():
    """The README's Python example, as written but flown for 2 s instead of 20 s."""
    import re

    text = (EX.parent / "README.md").read_text()
    code = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    assert len(code.strip().splitlines()) <= 15
    assert code.count("20.0") == 2
    code = code.replace("20.0", "2.0")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    for name in ("paper-nn", "los-pid"):
        assert re.search(rf"{name}: rms \d\.\d{{3}} c, max \d\.\d{{3}} c", p.stdout), p.stdout
