"""Nothing lost on a kill: SIGKILL a real ``compare`` / ``faults`` run mid-way, then resume it.

Finished episodes are not redone (same inode and mtime), no partial or corrupt file is
left, and the final summary is complete.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="process groups and SIGKILL are POSIX")


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "compliant_hand.cli", *args]


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["MPLBACKEND"] = "Agg"
    return env


def _kill_after_first(cmd: list[str], pattern: str, out: Path, timeout: float = 120.0) -> list[Path]:
    """Start ``cmd`` in its own process group; SIGKILL the group once a file matches ``pattern``."""
    proc = subprocess.Popen(
        cmd, cwd=ROOT, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True
    )
    deadline = time.monotonic() + timeout
    try:
        while time.monotonic() < deadline:
            found = sorted(out.glob(pattern))
            if found:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=30)
                return found
            if proc.poll() is not None:
                pytest.fail(
                    f"run ended before the first file appeared: {proc.stderr.read().decode()[-2000:]}"
                )
            time.sleep(0.02)
        pytest.fail("no result file appeared in time")
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
        proc.stderr.close()
    return []


def _stamp(path: Path) -> tuple[int, int, int]:
    st = path.stat()
    return st.st_ino, st.st_mtime_ns, st.st_size


def _no_partial(out: Path) -> None:
    leftovers = [p for p in out.rglob("*") if p.is_file() and (p.name.startswith(".") or p.suffix == ".tmp")]
    assert not leftovers, f"partial files left: {leftovers}"


def test_compare_resumes_after_sigkill(tmp_path):
    out = tmp_path / "cmp"
    trials = 4
    cmd = _cli(
        "compare",
        "--tasks",
        "touch_mouse",
        "--controllers",
        "fixed",
        "--trials",
        str(trials),
        "--workers",
        "1",
        "--out",
        str(out),
    )
    first = _kill_after_first(cmd, "episodes/touch_mouse/fixed/seed_*.npz", out)
    done = sorted(out.glob("episodes/touch_mouse/fixed/seed_*.npz"))
    assert 1 <= len(done) < trials, "the kill came after the run had finished; nothing was tested"
    assert not (out / "summary.json").exists()
    from compliant_hand.results import EpisodeLog

    for path in done:  # whatever is there is complete
        assert np.isfinite(EpisodeLog.load(path).metrics["tracking_rms"])
    stamps = {p: _stamp(p) for p in done}
    _no_partial(out)

    res = subprocess.run(cmd, cwd=ROOT, env=_env(), capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    for p, s in stamps.items():
        assert _stamp(p) == s, f"{p.name} was redone"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["tasks"]["touch_mouse"]["fixed"]["trials"] == trials
    assert len(list(out.glob("episodes/touch_mouse/fixed/seed_*.npz"))) == trials
    assert first[0] in stamps
    _no_partial(out)


def test_faults_resumes_after_sigkill(tmp_path):
    out = tmp_path / "flt"
    faults, trials = ["none", "latency_50ms"], 2
    cmd = _cli(
        "faults",
        "--tasks",
        "touch_mouse",
        "--controllers",
        "fixed",
        "--faults",
        ",".join(faults),
        "--trials",
        str(trials),
        "--workers",
        "2",
        "--quiet",
        "--out",
        str(out),
    )
    _kill_after_first(cmd, "runs/*/touch_mouse/fixed/seed_*.json", out)
    done = sorted(out.glob("runs/*/touch_mouse/fixed/seed_*.json"))
    assert 1 <= len(done) < len(faults) * trials, "the kill came after the run had finished"
    for path in done:
        assert json.loads(path.read_text())["metrics"]["nonfinite_torques"] == 0
    stamps = {p: _stamp(p) for p in done}
    # a temp file a killed writer would leave behind is swept on resume
    stray = out / "runs" / "none" / "touch_mouse" / "fixed" / ".seed_9.json.abc.tmp"
    stray.parent.mkdir(parents=True, exist_ok=True)
    stray.write_text('{"trunc')

    res = subprocess.run(cmd, cwd=ROOT, env=_env(), capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-3000:]
    for p, s in stamps.items():
        assert _stamp(p) == s, f"{p} was redone"
    data = json.loads((out / "faults.json").read_text())
    for f in faults:
        assert data["results"][f]["fixed"]["touch_mouse"]["trials"] == trials
    assert data["nonfinite_or_out_of_limit_total"] == 0
    assert (out / "faults.md").read_text().count("| fixed | touch_mouse |") == len(faults)
    _no_partial(out)


def test_a_truncated_or_foreign_episode_file_is_run_again(tmp_path):
    """Resume treats an unreadable result file as missing (it is redone), never as a crash."""
    from compliant_hand.results import stored_run_key

    good = tmp_path / "good.npz"
    np.savez(good, header=np.array(json.dumps({"meta": {"run_key": "k"}, "metrics": {}})))
    assert stored_run_key(good) == "k"
    truncated = tmp_path / "cut.npz"
    truncated.write_bytes(good.read_bytes()[:40])
    text = tmp_path / "text.npz"
    text.write_text("not an archive")
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, x=np.zeros(3))
    for path in (truncated, text, foreign, tmp_path / "missing.npz"):
        assert stored_run_key(path) is None
