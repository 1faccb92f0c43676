"""The Ray executor against a real single-node cluster on 127.0.0.1, connected by address.

Current Ray has no in-process local mode, so the fixture starts a head node with
``ray start --head --block`` (2 CPUs, no dashboard, its own temp folder and ports, a
random auth token) in its own process group and always takes it down again: SIGTERM to
``ray start`` (it stops what it started), then SIGKILL to the whole group.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

ray = pytest.importorskip("ray", reason="Ray is not installed (pip install 'compliant_hand[distributed]')")

from compliant_hand.campaigns.compare import compare  # noqa: E402
from compliant_hand.campaigns.grid import ship_scenario  # noqa: E402
from compliant_hand.executors import ExecutorError, RayExecutor  # noqa: E402

pytestmark = pytest.mark.xdist_group("ray")  # one cluster per test session, on one xdist worker

TASK = "touch_mouse"  # the shortest registered task (5 s)
CONTROLLERS = ["adaptive", "fixed"]
TRIALS = 2


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _ray_cli() -> list[str]:
    exe = Path(sys.executable).with_name("ray")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "ray.scripts.scripts"]


@pytest.fixture(scope="module")
def ray_cluster():
    """``(address, env, worker cache folder)`` of a fresh head node; stopped even when a test fails."""
    temp = Path(tempfile.mkdtemp(prefix="chray-", dir="/tmp"))  # short: Ray's socket paths
    port = _free_port()
    env = dict(os.environ)
    env.update(
        RAY_AUTH_TOKEN=secrets.token_hex(32),  # token authentication, as a real cluster should
        RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER="0",  # node address 127.0.0.1: nothing leaves the loopback
        RAY_USAGE_STATS_ENABLED="0",
        COMPLIANT_HAND_CACHE=str(temp / "cache"),  # where the workers materialise shipped files
    )
    cmd = _ray_cli() + [
        "start",
        "--head",
        f"--port={port}",
        "--num-cpus=2",
        "--include-dashboard=false",
        f"--temp-dir={temp / 'ray'}",
        f"--dashboard-agent-listen-port={_free_port()}",
        "--disable-usage-stats",
        "--block",
    ]
    log = open(temp / "ray_start.log", "w")  # closed in finally
    proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    saved = {k: os.environ.get(k) for k in ("RAY_AUTH_TOKEN", "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER")}
    try:
        deadline = time.monotonic() + 90
        while "Ray runtime started" not in (temp / "ray_start.log").read_text():
            if proc.poll() is not None or time.monotonic() > deadline:
                pytest.fail(f"ray start failed: {(temp / 'ray_start.log').read_text()[-3000:]}")
            time.sleep(0.2)
        for k in saved:  # the driver (this process) needs the same token
            os.environ[k] = env[k]
        # ... and the same loopback node address (Ray read the variable when it was imported)
        constants = ray._private.ray_constants
        cluster_flag, constants.ENABLE_RAY_CLUSTER = constants.ENABLE_RAY_CLUSTER, False
        yield f"127.0.0.1:{port}", temp / "cache"
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        if "cluster_flag" in locals():
            ray._private.ray_constants.ENABLE_RAY_CLUSTER = cluster_flag
        if ray.is_initialized():
            ray.shutdown()
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                pass
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # whatever of the group is left (raylet, workers)
        except ProcessLookupError:
            pass
        proc.wait(timeout=30)
        log.close()
        shutil.rmtree(temp, ignore_errors=True)


def _summary(out: Path) -> dict:
    return json.loads((out / "summary.json").read_text())["tasks"]


def _stamp(path: Path) -> tuple[int, int]:
    st = path.stat()
    return st.st_ino, st.st_mtime_ns


@pytest.mark.slow
def test_ray_cluster_matches_the_process_pool_and_resumes(ray_cluster, tmp_path):
    import argparse

    from compliant_hand.cli.executor import add_executor_arguments, executor_from_args

    address, cache = ray_cluster
    kw = dict(figures=False, progress=False)
    n = len(CONTROLLERS) * TRIALS
    t0 = time.perf_counter()
    compare([TASK], CONTROLLERS, TRIALS, tmp_path / "process", executor="process", workers=2, **kw)
    t_process = time.perf_counter() - t0

    parser = argparse.ArgumentParser()
    add_executor_arguments(parser)
    args = parser.parse_args(["--executor", "ray", "--ray-address", address])
    t0 = time.perf_counter()
    compare([TASK], CONTROLLERS, TRIALS, tmp_path / "ray", executor=executor_from_args(args), **kw)
    t_ray = time.perf_counter() - t0
    assert _summary(tmp_path / "ray") == _summary(tmp_path / "process")
    # the workers ran the shipped scenario, materialised from the object store by its hash
    assert (cache / ship_scenario(TASK).digest / f"{TASK}.yaml").is_file()
    assert not ray.is_initialized()  # the driver let go of the cluster

    # half-finished distributed run: two episodes lost, the rest must not be redone
    out = tmp_path / "ray"
    for ctrl in CONTROLLERS:
        (out / "episodes" / TASK / ctrl / "seed_1.npz").unlink()
    (out / "summary.json").unlink()
    stamps = {p: _stamp(p) for p in out.rglob("*.npz")}
    compare([TASK], CONTROLLERS, TRIALS, out, executor="ray", ray_address=address, **kw)
    assert {p: _stamp(p) for p in stamps} == stamps
    assert _summary(out) == _summary(tmp_path / "process")
    print(
        f"\n{n} episodes: process pool {t_process:.1f} s ({t_process / n:.2f} s/ep), "
        f"ray {t_ray:.1f} s ({t_ray / n:.2f} s/ep), overhead {(t_ray - t_process) / n:+.2f} s/ep"
    )


def _die_once(marker: str) -> int:
    path = Path(marker)
    if not path.exists():
        path.write_text("died")
        os._exit(1)  # the worker process dies: Ray reruns the task
    return os.getpid()


@pytest.mark.slow
def test_a_dead_worker_is_retried(ray_cluster, tmp_path):
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])  # workers cannot import tests/
    address, _ = ray_cluster
    marker = tmp_path / "died"
    results = list(RayExecutor(address, max_retries=2).imap(_die_once, [str(marker)]))
    assert marker.read_text() == "died" and len(results) == 1


def test_an_unreachable_address_is_refused_quickly_naming_it():
    address = f"127.0.0.1:{_free_port()}"  # nothing listens there
    t0 = time.monotonic()
    with pytest.raises(ExecutorError, match=f"cannot reach the Ray cluster at {address}"):
        list(RayExecutor(address).imap(abs, [1]))
    assert time.monotonic() - t0 < 30
    assert not ray.is_initialized()
