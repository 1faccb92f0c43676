"""Campaign figures: chosen by each task's success kind, the seed's file names kept."""

import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from compliant_hand.results import EpisodeLog, episode_path  # noqa: E402
from compliant_hand.viz import figures as F  # noqa: E402

NV = 6


def _log(task: str, kind: str | None, seed: int) -> EpisodeLog:
    rng = np.random.default_rng(seed)
    n, m = 40, 30
    t = np.arange(n) * 0.01
    arrays = {
        "t": t,
        "task_joint": 0.3 * t + 0.01 * seed,
        "q_ref": np.outer(np.sin(t), np.arange(1, NV + 1)) + 0.01 * rng.normal(size=(n, NV)),
        "q": np.outer(np.sin(t), np.arange(1, NV + 1)),
        "stiffness": 1.0 + rng.random((n, NV)),
        "feedforward": 0.01 * rng.normal(size=(n, NV)),
        "contact_pos_obj": 0.01 * rng.normal(size=(m, 3)),
        "contact_body": rng.integers(0, 5, m),
    }
    success = {} if kind is None else {"success": {"kind": kind}}
    meta = {"task": {"name": task, **success}, "controller": "x", "seed": seed}
    metrics = {"max_contact_force": 2.0 + seed, "mean_contact_force": 1.0 + seed}
    return EpisodeLog(arrays, meta, metrics)


def _write(out, task, kind, controllers=("adaptive", "fixed"), seeds=(0, 1)):
    episodes = []
    for c in controllers:
        for s in seeds:
            _log(task, kind, s).save(episode_path(out, task, c, s))
            episodes.append((task, c, s))
    return episodes


def test_figures_follow_the_success_kind(tmp_path):
    episodes = (
        _write(tmp_path, "touch_mouse", "touch")
        + _write(tmp_path, "my_touch", "touch")
        + _write(tmp_path, "open_door", None)  # no kind in the log: the scenario file says door
        + _write(tmp_path, "turn_cap", "cap")
        + _write(tmp_path, "cap_copy", "cap", controllers=("fixed",))
        + _write(tmp_path, "grasp_cube", "hold")  # hold: no figure
    )
    written = F.write_figures(tmp_path, episodes)
    names = [p.name for p in written]
    assert names == [
        "mouseContact.png",
        "mouseForce.png",
        "my_touch_contacts.png",
        "my_touch_force.png",
        "doorRes.png",
        "capContacts.png",
        "capLines.png",
        "cap_copy_contacts.png",
        "cap_copy_lines.png",
    ]
    for p in written:
        assert p.parent == tmp_path / "figures" and p.read_bytes()[:4] == b"\x89PNG"
    assert sorted(q.name for q in (tmp_path / "figures").iterdir()) == sorted(names)


def test_success_kind_from_header_then_scenario(tmp_path):
    episodes = _write(tmp_path, "open_door", "cap", controllers=("fixed",), seeds=(0,))
    assert F.success_kind(tmp_path, episodes, "open_door") == "cap"  # the log's own kind wins
    assert F.success_kind(tmp_path, [], "open_door") == "door"  # no log: the scenario's
    assert F.success_kind(tmp_path, [], "no_such_task") is None


def test_other_source_writes_its_own_folder(tmp_path):
    episodes = []
    for c in ("adaptive",):
        _log("open_door", "door", 0).save(episode_path(tmp_path, "open_door", c, 0, "teachnet"))
        episodes.append(("open_door", c, 0))
    (path,) = F.write_figures(tmp_path, episodes, "teachnet")
    assert path == tmp_path / "figures_teachnet" / "doorRes.png"


def test_figures_do_not_import_the_experiment_module():
    code = "import sys, compliant_hand.viz.figures; print('compliant_hand.experiment' in sys.modules)"
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert res.stdout.strip() == "False"
