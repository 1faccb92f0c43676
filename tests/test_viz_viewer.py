"""meshcat viewer: scene graph, fixed colour scales, link colours (numbers, not pictures)."""

import inspect
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from compliant_hand.viz import colors as C

pytest.importorskip("meshcat")
umsgpack = pytest.importorskip("umsgpack")

from compliant_hand.hooks import Observer  # noqa: E402
from compliant_hand.scenarios import make_task  # noqa: E402
from compliant_hand.sim import Contact  # noqa: E402
from compliant_hand.viz import meshes as M  # noqa: E402
from compliant_hand.viz import viewer as V  # noqa: E402


@pytest.fixture(scope="module")
def task():
    return make_task("turn_cap")


@pytest.fixture(scope="module")
def hv(task):
    return V.HandViewer.for_task(task)


def _contact(pos, force_on_object, body1="rh_ffdistal", body2="cap"):
    f = np.asarray(force_on_object, float)
    n = f / max(np.linalg.norm(f), 1e-12)
    return Contact(body1, body2, "g1", "g2", np.asarray(pos, float), n, f, float(np.linalg.norm(f)), 9, 2)


def _unpack(hv, key):
    return umsgpack.unpackb(hv.vis.window.commands[key])


def _matrix(hv, path):
    return np.array(_unpack(hv, ("set_transform", path, ""))["matrix"]).reshape(4, 4).T


def _sent_color(hv, path):
    blob = hv.vis.window.commands[("set_object", path, "")]
    return umsgpack.unpackb(blob)["object"]["materials"][0]["color"]


def test_colormap_ends_and_interpolation():
    np.testing.assert_allclose(C.colormap(0.0), C._CMAPS["viridis"][0])
    np.testing.assert_allclose(C.colormap(1.0), C._CMAPS["viridis"][-1])
    np.testing.assert_allclose(C.colormap(2.0), C._CMAPS["viridis"][-1])  # clipped
    mid = 0.5 * (np.array(C._CMAPS["viridis"][0]) + np.array(C._CMAPS["viridis"][1]))
    np.testing.assert_allclose(C.colormap(1 / 32), mid, atol=1e-12)


def test_gain_scale_is_fixed_log_range():
    s = C.gain_scale("stiffness")
    assert (s.vmin, s.vmax, s.log) == (0.1, 30.0, True)
    np.testing.assert_allclose(s.normalise([0.1, 30.0, np.sqrt(3.0), 1e-6, 1e6]), [0, 1, 0.5, 0, 1])
    ff = C.gain_scale("feedforward")
    np.testing.assert_allclose(ff.normalise([-0.05, 0.0, 0.05]), [0, 0.5, 1])
    with pytest.raises(Exception, match="quantity"):
        C.gain_scale("nope")


def test_scene_graph_has_every_link_and_object(task, hv):
    model = task.sim.model
    hand_links = {model.body(int(b)).name for b in task.hand_body_ids if (model.geom_bodyid == b).any()}
    drawn = {p.split("/")[4] for p in hv.paths if p.startswith(V.ROOT + "/hand/")}
    assert hand_links and hand_links <= drawn
    for obj in task.spec.objects:
        assert any(p.startswith(f"{V.ROOT}/objects/{obj}/") for p in hv.paths), obj
    # every geom of the MuJoCo model is mirrored, and the window really got each set_object
    geom_paths = [p for p, what in hv.paths.items() if what.split(":")[0] in ("hand", "object", "scene")]
    assert len(geom_paths) == model.ngeom
    for p in geom_paths:
        assert ("set_object", p, "") in hv.vis.window.commands
    assert {"capsule", "box", "cylinder", "sphere"} <= {hv.paths[p].split(":")[1] for p in geom_paths}


def test_geoms_follow_simulated_poses(task, hv):
    task.reset()
    for _ in range(30):
        task.sim.step(np.full(task.hand.nv, 0.05))
    hv.update(task.sim.data)
    d = task.sim.data
    for e in hv.layout.entries:
        if not e.moving:
            continue
        blob = hv.vis.window.commands[("set_transform", e.path, "")]
        M = np.array(umsgpack.unpackb(blob)["matrix"]).reshape(4, 4).T
        np.testing.assert_allclose(M[:3, 3], d.geom_xpos[e.geom], atol=1e-6)
        np.testing.assert_allclose(M[:3, :3], d.geom_xmat[e.geom].reshape(3, 3), atol=1e-6)


def test_link_colour_is_colormap_of_its_joint_stiffness(task, hv):
    rng = np.random.default_rng(0)
    scale = C.gain_scale("stiffness")
    for _ in range(2):
        k = np.exp(rng.uniform(np.log(0.05), np.log(50), task.hand.nv))
        hv.update(task.sim.data, {"stiffness": k, "damping": k / 10, "feedforward": 0 * k})
        expected = scale.colors(k)
        checked = 0
        for e in hv.layout.entries:
            if e.role != "hand":
                continue
            j = hv.layout.link_joint(e.body)
            if j < 0:  # the forearm has no joint: neutral
                assert hv.link_colors[e.body] == C.NEUTRAL_RGB
                continue
            np.testing.assert_allclose(hv.link_colors[e.body], expected[j], atol=1e-12)
            assert _sent_color(hv, e.path) == C.rgb_to_hex(C.quantise(expected[j]))
            checked += 1
        assert checked >= 20
    # distal links take the J1 joint, proximal J3
    assert task.hand.joint_names[hv.layout.link_joint("rh_ffdistal")] == "rh_FFJ1"
    assert task.hand.joint_names[hv.layout.link_joint("rh_ffproximal")] == "rh_FFJ3"


def test_switch_to_damping_and_contacts(task, hv):
    hv.set_quantity("damping")
    d = np.full(task.hand.nv, 0.03)
    hv.update(
        task.sim.data,
        {"stiffness": d * 0 + 5, "damping": d, "feedforward": d * 0},
        contacts=[_contact([0.0, -0.05, 0.35], [0.0, -2.0, 0.0])],
    )
    np.testing.assert_allclose(hv.link_colors["rh_ffdistal"], C.gain_scale("damping").colors(0.03))
    blob = hv.vis.window.commands[("set_property", f"{V.ROOT}/contacts/c0", "visible")]
    assert umsgpack.unpackb(blob)["value"] is True
    # the arrow points along Contact.force (the force on the touched body), 1 cm per newton
    M_arrow = _matrix(hv, f"{V.ROOT}/contacts/c0/arrow")
    np.testing.assert_allclose(M_arrow[:3, 2], [0.0, -2.0 * C.ARROW_M_PER_N, 0.0], atol=1e-12)
    np.testing.assert_allclose(M_arrow[:3, 3], [0.0, -0.05, 0.35])
    T, scale = M.contact_arrow_pose([0, 0, 0], [0.0, -2.0, 0.0])
    np.testing.assert_allclose(T[:3, 2], [0, -1, 0])
    assert scale[2] == pytest.approx(2.0 * C.ARROW_M_PER_N)
    assert C.arrow_length(100.0) == C.ARROW_MAX_M
    np.testing.assert_allclose(C.force_color(C.FORCE_MAX_N), C.colormap(1.0, "inferno"))
    hv.set_quantity("stiffness")


def test_live_server_binds_loopback(capsys):
    vis = V.start_server()
    try:
        assert vis.url().startswith("http://127.0.0.1:")
        assert "127.0.0.1" in vis.window.zmq_url
        assert vis.url() in capsys.readouterr().out
    finally:
        proc = vis.window.server_proc
        proc.kill()
        proc.wait(timeout=10)


# --------------------------------------------------------------------------- observer
class _SpyViewer(V.HandViewer):
    """An offline viewer that records every update() call (the gains it got)."""

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self.calls = []

    def update(self, data, gains=None, contacts=()):
        self.calls.append(gains)
        super().update(data, gains, contacts)


def _out(k):
    return SimpleNamespace(tau=0 * k, stiffness=k, damping=k / 10, feedforward=0 * k)


def test_colors_module_needs_neither_meshcat_nor_mujoco():
    code = "import sys, compliant_hand.viz.colors; print(sorted({'meshcat', 'mujoco'} & set(sys.modules)))"
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert res.stdout.strip() == "[]"


def test_viewer_as_observer_draws_every_nth_sample(task, hv):
    viewer = _SpyViewer.offline(
        task.sim.model,
        task.hand.joint_names,
        task.spec.objects,
        hand_bodies={int(b) for b in task.hand_body_ids},
        every=3,
    )
    assert isinstance(viewer, Observer)
    task.reset()
    viewer.start(task)  # not built yet: start builds the scene (no update)
    assert viewer.calls == []
    assert viewer.paths == hv.paths  # the same scene paths as a viewer made by for_task
    nv, scale = task.hand.nv, C.gain_scale("stiffness")
    drawn = []
    for i in range(10):
        task.sim.step(np.full(nv, 0.05))
        k = np.full(nv, 0.1 * 1.8**i)
        n_calls = len(viewer.calls)
        contact = _contact([0.01 * i, 0.0, 0.3], [0.0, 0.0, -(i + 1.0)])
        viewer.sample(0.01 * i, task, _out(k), [contact])
        if len(viewer.calls) > n_calls:
            drawn.append(i)
            assert set(viewer.calls[-1]) == {"stiffness", "damping", "feedforward"}
            np.testing.assert_array_equal(viewer.calls[-1]["stiffness"], k)
    assert drawn == [0, 3, 6, 9]
    # what the window holds is the last drawn sample (i = 9): colours, poses, arrow
    j = viewer.layout.link_joint("rh_ffdistal")
    e = next(e for e in viewer.layout.entries if e.body == "rh_ffdistal")
    np.testing.assert_allclose(viewer.link_colors["rh_ffdistal"], scale.colors(k)[j], atol=1e-12)
    assert _sent_color(viewer, e.path) == C.rgb_to_hex(C.quantise(scale.colors(k)[j]))
    np.testing.assert_allclose(_matrix(viewer, e.path)[:3, 3], task.sim.data.geom_xpos[e.geom], atol=1e-9)
    M_arrow = _matrix(viewer, f"{V.ROOT}/contacts/c0/arrow")
    np.testing.assert_allclose(M_arrow[:3, 2], [0.0, 0.0, -C.arrow_length(10.0)], atol=1e-12)
    np.testing.assert_allclose(M_arrow[:3, 3], [0.09, 0.0, 0.3])
    assert _unpack(viewer, ("set_property", f"{V.ROOT}/contacts/c0", "visible"))["value"] is True
    viewer.end(None)
    # a second episode: the count restarts (its first sample is drawn), contacts hidden at start
    task.reset()
    viewer.start(task)
    assert viewer.calls[-1] is None
    assert _unpack(viewer, ("set_property", f"{V.ROOT}/contacts/c0", "visible"))["value"] is False
    viewer.sample(0.0, task, _out(np.full(nv, 1.0)), [])
    assert viewer.calls[-1] is not None
    with pytest.raises(Exception, match="every"):
        V.HandViewer.for_task(task, every=0)


def test_episode_loop_drives_the_viewer():
    import dataclasses

    from compliant_hand.controllers.registry import make_controller
    from compliant_hand.rollout import run_episode

    if "observers" not in inspect.signature(run_episode).parameters:
        pytest.skip("run_episode takes no observers yet")
    task = make_task("turn_cap")
    task.spec = dataclasses.replace(task.spec, duration=0.2)
    viewer = _SpyViewer.for_task(task)  # every=4, as the live loop
    log = run_episode(task, make_controller("adaptive", task.hand), seed=0, observers=[viewer])
    n = len(log.arrays["t"])
    drawn = [g for g in viewer.calls if g is not None]
    assert n > 8 and len(drawn) == (n + 3) // 4
    np.testing.assert_allclose(drawn[-1]["stiffness"], log.arrays["stiffness"][4 * (len(drawn) - 1)])
