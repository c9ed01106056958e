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
