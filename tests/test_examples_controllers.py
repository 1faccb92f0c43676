"""The controller example runs and reaches its target pose."""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_shadow_adaptive_reach_runs_and_converges():
    proc = subprocess.run(
        [
            sys.executable,
            str(ROOT / "examples" / "shadow_adaptive_reach.py"),
            "--headless",
            "--steps",
            "1500",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
    )
    assert proc.returncode == 0, proc.stderr
    m = re.search(r"max \|q - q_target\| = ([0-9.]+) rad", proc.stdout)
    assert m, proc.stdout
    assert float(m.group(1)) < 0.02
