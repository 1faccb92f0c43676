"""Every example runs headless and short, and prints what it promises (numbers checked)."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

#: script -> (steps, regex on stdout, check of its first group, extra it needs)
CASES = {
    "reach_shadow_pose.py": (1500, r"max \|q - q_target\| = ([0-9.]+) rad", lambda x: x < 0.02, None),
    "adaptive_grasp.py": (1500, r"tracking_rms\s+([0-9.e-]+)", lambda x: 0.0 < x < 0.5, None),
    "position_baseline.py": (600, r"\nposition\s+\S+\s+([0-9.e-]+)", lambda x: 0.0 < x < 0.5, None),
    "teleop_replay.py": (
        400,
        r"max \|q_des\(live\) - q_des\(replay\)\| = ([0-9.]+) rad",
        lambda x: x < 0.05,
        None,
    ),
    "teachnet_offline.py": (8, r"mean \|error\| ([0-9.]+) rad", lambda x: x < 0.2, "torch"),
    "own_pinocchio_model.py": (2000, r"max \|q - q_target\| = ([0-9.]+) rad", lambda x: x < 0.01, None),
    "allegro_reach.py": (2000, r"max \|q - q_target\| = ([0-9.]+) rad", lambda x: x < 0.02, None),
    "own_mjcf.py": (2000, r"max \|q - q_target\| = ([0-9.]+) rad", lambda x: x < 0.02, None),
    "gym_random_policy.py": (400, r"success rate ([0-9.]+) over", lambda x: 0.0 <= x <= 1.0, "gymnasium"),
}


def test_every_example_is_tested_and_listed():
    scripts = {p.name for p in EXAMPLES.glob("*.py")}
    assert scripts == set(CASES)
    listed = (EXAMPLES / "README.md").read_text()
    assert all(f"`{s}`" in listed for s in scripts)


@pytest.mark.parametrize("script", sorted(CASES))
def test_example_runs_headless(script):
    steps, pattern, check, extra = CASES[script]
    if extra:
        pytest.importorskip(extra)
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / script), "--headless", "--steps", str(steps)],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    m = re.search(pattern, proc.stdout)
    assert m, proc.stdout
    assert check(float(m.group(1))), proc.stdout
