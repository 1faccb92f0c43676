"""Replays: animation colours per frame, HTML export size, gains figure, and a real browser."""

import dataclasses
import shutil
import subprocess

import numpy as np
import pytest

pytest.importorskip("meshcat")
pytest.importorskip("matplotlib")

from compliant_hand.controllers.registry import make_controller  # noqa: E402
from compliant_hand.results import EpisodeLog  # noqa: E402
from compliant_hand.rollout import run_episode  # noqa: E402
from compliant_hand.scenarios import make_task  # noqa: E402
from compliant_hand.viz import colors as C  # noqa: E402
from compliant_hand.viz import replay as R  # noqa: E402
from compliant_hand.viz.gains_plot import write_gains_plot  # noqa: E402

HTML_LIMIT_1S = 2_000_000  # bytes: a 1 s episode (meshcat's JS alone is ~0.85 MB)


@pytest.fixture(scope="module")
def task():
    return make_task("turn_cap")


@pytest.fixture(scope="module")
def episode(task):
    task.spec = dataclasses.replace(task.spec, duration=1.0)
    return run_episode(task, make_controller("adaptive", task.hand), seed=0)


def test_animation_colours_are_the_logged_stiffness(task, episode):
    rep = R.build_replay(episode, task)
    scale = C.gain_scale("stiffness")
    assert len(rep.times) == 25 and rep.times[-1] == pytest.approx(0.96)
    lay = rep.viewer.layout
    e = next(e for e in lay.entries if e.body == "rh_ffdistal")
    j = lay.link_joint("rh_ffdistal")
    clip = rep.animation.clips[rep.viewer.vis[e.path + "/<object>"].path]
    track = clip.tracks["material.color"]
    assert track.frames == list(range(len(rep.times)))
    for k, i in enumerate(rep.samples):
        np.testing.assert_allclose(
            track.values[k], scale.colors(episode.arrays["stiffness"][i, j]), atol=1e-12
        )
    # the frame samples are the log rows nearest the animation times
    np.testing.assert_allclose(episode.arrays["t"][rep.samples], rep.times, atol=1e-9)


def test_export_html_of_1s_episode_is_small_and_standalone(tmp_path, episode, task):
    out = R.export_html(episode, tmp_path / "replay.html", task)
    size = out.stat().st_size
    assert 800_000 < size < HTML_LIMIT_1S, size
    html = out.read_text()
    assert "MeshCat.Viewer" in html and "http://" not in html.split("<script>")[0]
    assert "<script src" not in html  # no external scripts: opens offline
    assert "stiffness K_s [N m/rad]" in html


def test_gains_figure_written_beside_episode(tmp_path, episode):
    path = episode.save(tmp_path / "ep.npz")
    png = write_gains_plot(path)
    assert png == tmp_path / "ep_gains.png" and png.read_bytes()[:4] == b"\x89PNG"


# --------------------------------------------------------------------------- browser
def _chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return shutil.which(name)
    return None


def _screenshot(browser, html, t, out, tmp_path):
    profile = tmp_path / f"profile_{out.stem}"
    cmd = [
        browser,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-background-networking",
        "--no-first-run",
        "--enable-unsafe-swiftshader",
        f"--user-data-dir={profile}",
        f"--screenshot={out}",
        "--window-size=640,480",
        "--virtual-time-budget=4000",
        f"{html.as_uri()}#t={t}",
    ]
    subprocess.run(cmd, check=True, timeout=90, capture_output=True)
    from PIL import Image

    return np.asarray(Image.open(out).convert("RGB"), dtype=float)


@pytest.mark.skipif(
    _chromium() is None, reason="no Chromium installed (apt-get install chromium; .ci/run does)"
)
def test_browser_shows_hand_and_its_colour_follows_stiffness(tmp_path, episode, task):
    # the same pose all along; stiffness low for t < 0.5 s, high after: only the colour changes
    a = {k: np.array(v) for k, v in episode.arrays.items()}
    n = len(a["t"])
    for key in ("q", "objects", "task_joint"):
        a[key] = np.repeat(a[key][:1], n, axis=0)
    for key in [k for k in a if k.startswith("contact_")]:
        a[key] = a[key][:0]
    a["stiffness"] = np.where(a["t"][:, None] < 0.5, 0.1, 30.0) * np.ones((1, a["stiffness"].shape[1]))
    log = EpisodeLog(a, episode.meta, {})
    html = R.export_html(log, tmp_path / "ramp.html", task)
    browser = _chromium()
    low1 = _screenshot(browser, html, 0.1, tmp_path / "low1.png", tmp_path)
    low2 = _screenshot(browser, html, 0.3, tmp_path / "low2.png", tmp_path)
    high = _screenshot(browser, html, 0.8, tmp_path / "high.png", tmp_path)
    assert low1.std() > 15.0  # not a blank canvas
    same = np.abs(low1 - low2).mean()
    changed = np.abs(low1 - high).mean()
    assert same < 0.5 and changed > 3.0, (same, changed)
    # the changed pixels move from viridis' bottom (dark purple) towards its top (yellow)
    mask = np.abs(low1 - high).sum(axis=2) > 60
    assert mask.sum() > 2000
    lo_rgb, hi_rgb = low1[mask].mean(axis=0), high[mask].mean(axis=0)
    assert hi_rgb[1] > lo_rgb[1] + 60  # green channel: 0.005 -> 0.91 in viridis
