"""meshcat viewer: scene graph, fixed colour scales, link colours (numbers, not pictures)."""

import numpy as np
import pytest

pytest.importorskip("meshcat")
umsgpack = pytest.importorskip("umsgpack")

from compliant_hand.scenarios import make_task  # noqa: E402
from compliant_hand.viz import viewer as V  # noqa: E402


@pytest.fixture(scope="module")
def task():
    return make_task("turn_cap")


@pytest.fixture(scope="module")
def hv(task):
    return V.HandViewer.for_task(task)


def _sent_color(hv, path):
    blob = hv.vis.window.commands[("set_object", path, "")]
    return umsgpack.unpackb(blob)["object"]["materials"][0]["color"]


def test_colormap_ends_and_interpolation():
    np.testing.assert_allclose(V.colormap(0.0), V._CMAPS["viridis"][0])
    np.testing.assert_allclose(V.colormap(1.0), V._CMAPS["viridis"][-1])
    np.testing.assert_allclose(V.colormap(2.0), V._CMAPS["viridis"][-1])  # clipped
    mid = 0.5 * (np.array(V._CMAPS["viridis"][0]) + np.array(V._CMAPS["viridis"][1]))
    np.testing.assert_allclose(V.colormap(1 / 32), mid, atol=1e-12)


def test_gain_scale_is_fixed_log_range():
    s = V.gain_scale("stiffness")
    assert (s.vmin, s.vmax, s.log) == (0.1, 30.0, True)
    np.testing.assert_allclose(s.normalise([0.1, 30.0, np.sqrt(3.0), 1e-6, 1e6]), [0, 1, 0.5, 0, 1])
    ff = V.gain_scale("feedforward")
    np.testing.assert_allclose(ff.normalise([-0.05, 0.0, 0.05]), [0, 0.5, 1])
    with pytest.raises(Exception, match="quantity"):
        V.gain_scale("nope")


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
    scale = V.gain_scale("stiffness")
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
                assert hv.link_colors[e.body] == V.NEUTRAL_RGB
                continue
            np.testing.assert_allclose(hv.link_colors[e.body], expected[j], atol=1e-12)
            assert _sent_color(hv, e.path) == V.rgb_to_hex(V.quantise(expected[j]))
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
        contacts=[(9, 2, np.array([0.0, -0.05, 0.35]), 2.0, np.array([0.0, 2.0, 0.0]))],
    )
    np.testing.assert_allclose(hv.link_colors["rh_ffdistal"], V.gain_scale("damping").colors(0.03))
    blob = hv.vis.window.commands[("set_property", f"{V.ROOT}/contacts/c0", "visible")]
    assert umsgpack.unpackb(blob)["value"] is True
    T, scale = V.contact_arrow_pose([0, 0, 0], [0.0, -2.0, 0.0])
    np.testing.assert_allclose(T[:3, 2], [0, -1, 0])
    assert scale[2] == pytest.approx(2.0 * V.ARROW_M_PER_N)
    assert V.arrow_length(100.0) == V.ARROW_MAX_M
    np.testing.assert_allclose(V.force_color(V.FORCE_MAX_N), V.colormap(1.0, "inferno"))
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
