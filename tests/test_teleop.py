"""Live loop (run_episode with a pacer): pacing with a fake clock, Ctrl-C, sources, depth cameras, CLI."""

import sys
import types

import numpy as np
import pytest

from compliant_hand.controllers.registry import make_controller
from compliant_hand.exceptions import CompliantHandError, UnknownNameError
from compliant_hand.pacing import FakeClock, RateLimiter
from compliant_hand.results import EpisodeLog
from compliant_hand.rollout import run_episode
from compliant_hand.scenarios import make_task
from compliant_hand.targets import ScriptedSource, make_source
from compliant_hand.targets.camera import CameraTargetSource, FakeDepthCamera, RealSenseCamera


@pytest.fixture(scope="module")
def task():
    return make_task("turn_cap")


def test_rate_limiter_keeps_rate_and_counts_misses():
    clock = FakeClock()
    lim = RateLimiter(0.01, clock)
    for k in range(100):
        clock.advance(0.015 if k % 10 == 9 else 0.004)  # every 10th tick overruns its 10 ms
        lim.wait()
    assert lim.ticks == 100 and lim.missed == 10
    assert lim.max_late == pytest.approx(0.005)
    # on-time ticks end exactly on their deadline; a miss restarts the schedule without bursts
    assert clock.now() == pytest.approx(100 * 0.01 + 10 * 0.005, abs=1e-9)


def test_loop_with_fake_clock_keeps_rate(task):
    clock = FakeClock()
    ctrl = make_controller("adaptive", task.hand)
    log = run_episode(
        task,
        ctrl,
        ScriptedSource(task),
        duration=0.2,
        pacer=RateLimiter(0.01, clock),
        on_step=lambda k, t: clock.advance(0.0005),
    )  # 5 ms of work per 10 ms tick
    assert log.meta["realtime"]["ticks"] == 20 and log.meta["realtime"]["missed"] == 0
    assert clock.now() == pytest.approx(0.2, abs=1e-9)  # paced to simulated time
    assert clock.slept == pytest.approx(0.1, abs=1e-9)


def test_loop_with_slow_steps_reports_missed_deadlines(task):
    clock = FakeClock()
    ctrl = make_controller("adaptive", task.hand)
    slow = {3, 7, 11}  # these ticks take 25 ms
    log = run_episode(
        task,
        ctrl,
        ScriptedSource(task),
        duration=0.15,
        pacer=RateLimiter(0.01, clock),
        on_step=lambda k, t: clock.advance(0.025 if (k // 10) in slow and k % 10 == 0 else 0.0),
    )
    assert log.meta["realtime"]["ticks"] == 15 and log.meta["realtime"]["missed"] == 3


def test_ctrl_c_stops_and_keeps_recording(tmp_path, task):
    class Interrupting(ScriptedSource):
        def __call__(self, t):
            if t >= 0.1:
                raise KeyboardInterrupt
            return super().__call__(t)

    ctrl = make_controller("adaptive", task.hand)
    with pytest.raises(KeyboardInterrupt):  # campaigns: Ctrl-C is not swallowed
        run_episode(task, ctrl, Interrupting(task), duration=1.0)
    log = run_episode(task, ctrl, Interrupting(task), duration=1.0, stop_on_interrupt=True)
    path = log.save(tmp_path / "episode.npz")
    log = EpisodeLog.load(path)
    assert log.meta["interrupted"] is True
    assert len(log.arrays["t"]) == 10 and log.arrays["t"][-1] < 0.1
    assert not list(tmp_path.glob(".*.tmp"))  # atomic write left no temp file


def test_replay_source_reproduces_recorded_targets(tmp_path, task):
    ctrl = make_controller("adaptive", task.hand)
    first = run_episode(task, ctrl, ScriptedSource(task, seed=3), duration=0.3)
    path = first.save(tmp_path / "a" / "episode.npz")
    src = make_source("replay", task, replay_file=path)
    np.testing.assert_allclose(src(0.0), first.arrays["q_des"][0])
    np.testing.assert_allclose(src(0.125), first.arrays["q_des"][12])
    second = run_episode(task, ctrl, src, duration=0.3)
    assert second.meta["source"] == "replay"
    with pytest.raises(CompliantHandError, match="replay-file"):
        make_source("replay", task)


def test_teachnet_camera_source_without_checkpoint_is_a_clear_error(tmp_path, task):
    pytest.importorskip("torch")
    with pytest.raises(CompliantHandError, match="no TeachNet checkpoint"):
        make_source("teachnet-camera", task, checkpoint=tmp_path / "missing.safetensors")


def test_unknown_source_names_the_valid_ones(task):
    with pytest.raises(UnknownNameError, match="scripted, teachnet, teachnet-camera, replay"):
        make_source("camera", task)


def test_missing_frame_holds_the_last_target_and_is_not_fresh(task):
    """A source that returns None: the loop holds the last target and the watchdog sees staleness."""

    class Gappy(ScriptedSource):
        def __call__(self, t):
            return None if 0.1 <= t < 0.8 else super().__call__(t)

    ctrl = make_controller("adaptive", task.hand, stale_after=0.5)
    log = run_episode(task, ctrl, Gappy(task, seed=1), duration=1.0)
    q_des = log.arrays["q_des"]  # filtered targets, logged every 10 ms
    held = q_des[10:80]
    assert np.abs(held - held[0]).max() < 0.05  # rate limiter settles, then holds
    np.testing.assert_array_equal(held[-1], held[-2])
    assert log.meta["counters"]["stale_events"] == 1
    assert log.meta["counters"]["nonfinite"] == 0  # a gap is not a NaN target


class _Net:
    def __init__(self):
        self.seen = []

    def target_from_depth(self, depth):
        self.seen.append(float(depth.mean()))
        return None if depth.mean() == 0 else np.full(24, depth.mean())


def test_camera_source_with_fake_device_holds_between_frames():
    frames = [np.full((4, 4), v, np.float32) for v in (0.5, 0.0, 0.7)]
    cam, net = FakeDepthCamera(frames, period=0.1), _Net()
    src = CameraTargetSource(cam, net)
    out = {t: src(t) for t in (0.0, 0.05, 0.1, 0.15, 0.2, 0.25)}
    assert net.seen == pytest.approx([0.5, 0.0, 0.7])
    np.testing.assert_allclose(out[0.05], 0.5)  # held between frames
    np.testing.assert_allclose(out[0.1], 0.5)  # no hand in the frame: keep the last target
    np.testing.assert_allclose(out[0.25], 0.7)
    src.close()
    assert not cam.started


def test_realsense_without_pyrealsense2_says_install_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "pyrealsense2", None)
    with pytest.raises(CompliantHandError, match=r"compliant_hand\[camera\]"):
        RealSenseCamera().start()


def test_realsense_with_fake_device_yields_recorded_frames(monkeypatch):
    recorded = [np.full((3, 4), 1000 + k, np.uint16) for k in range(3)]

    class Depth:
        def __init__(self, k):
            self.k = k

        def __bool__(self):
            return True

        def get_frame_number(self):
            return self.k

        def get_data(self):
            return recorded[self.k]

        def get_timestamp(self):
            return 1000.0 * self.k / 30

    class Frames:
        def __init__(self, k):
            self.k = k

        def get_depth_frame(self):
            return Depth(self.k)

    class Pipeline:
        def __init__(self):
            self.k = -1

        def start(self, cfg):
            sensor = types.SimpleNamespace(get_depth_scale=lambda: 0.001)
            return types.SimpleNamespace(
                get_device=lambda: types.SimpleNamespace(first_depth_sensor=lambda: sensor)
            )

        def poll_for_frames(self):
            self.k += 1
            return Frames(self.k) if self.k < len(recorded) else None

        def stop(self):
            pass

    class Config:
        def enable_stream(self, *a):
            self.stream = a

    fake = types.SimpleNamespace(
        pipeline=Pipeline,
        config=Config,
        stream=types.SimpleNamespace(depth="depth"),
        format=types.SimpleNamespace(z16="z16"),
    )
    monkeypatch.setitem(sys.modules, "pyrealsense2", fake)
    cam = RealSenseCamera(4, 3, 30)
    src = CameraTargetSource(cam, _Net())
    got = [src(k / 30) for k in range(4)]
    np.testing.assert_allclose(got[0], 1.0)
    np.testing.assert_allclose(got[2], 1.002)
    np.testing.assert_allclose(got[3], 1.002)  # no new frame: held
    src.close()


def test_cli_teleop_and_replay(tmp_path, capsys):
    pytest.importorskip("meshcat")
    from compliant_hand.cli import main

    assert (
        main(["teleop", "--task", "turn_cap", "--duration", "0.2", "--realtime", "--out", str(tmp_path)]) == 0
    )
    out = capsys.readouterr().out
    assert "deadlines missed" in out and (tmp_path / "episode.npz").is_file()
    assert (tmp_path / "episode_gains.png").is_file()
    assert main(["replay", str(tmp_path / "episode.npz"), "--html", str(tmp_path / "r.html")]) == 0
    assert (tmp_path / "r.html").stat().st_size > 800_000
    assert main(["teleop", "--task", "turn_cap", "--source", "replay", "--out", str(tmp_path / "b")]) == 2


def test_live_loop_and_run_episode_write_identical_logs(tmp_path):
    """``teleop`` (no pacer) and ``run_episode`` are one loop: the same episode, array for array."""
    from compliant_hand.cli import main

    args = ["--task", "grasp_cube", "--controller", "fixed", "--seed", "4", "--duration", "0.5"]
    assert main(["teleop", *args, "--no-plots", "--out", str(tmp_path)]) == 0
    live = EpisodeLog.load(tmp_path / "episode.npz")
    task = make_task("grasp_cube")
    direct = run_episode(task, make_controller("fixed", task.hand), seed=4, duration=0.5)
    assert set(live.arrays) == set(direct.arrays)
    for key, value in direct.arrays.items():
        np.testing.assert_array_equal(live.arrays[key], value, err_msg=key)
    assert live.metrics == direct.metrics
    assert live.meta["counters"] == direct.meta["counters"]
