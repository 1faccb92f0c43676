"""Stored regression: short episodes' metrics, as the comparison computed them before restructuring.

The values in ``tests/data/regression_metrics.json`` were written by
``compliant-hand compare --tasks all --trials 1 --seed 0`` at commit a58a0de, before the
upper floors were reorganised. Any change that is meant to preserve behaviour (layout,
speed) must reproduce them within 1e-9; a deliberate change of numbers updates this file
and names the change in the CHANGELOG.
"""

import json
import math
from pathlib import Path

import pytest

from compliant_hand.campaigns.grid import cached_task
from compliant_hand.controllers.registry import controller_config, from_config
from compliant_hand.rollout import run_episode
from compliant_hand.targets import make_source

STORED = json.loads((Path(__file__).parent / "data" / "regression_metrics.json").read_text())["episodes"]


@pytest.mark.parametrize("episode", sorted(STORED))
def test_episode_metrics_match_the_stored_regression(episode):
    task_name, controller, seed_file = episode.split("/")
    seed = int(seed_file.removeprefix("seed_").removesuffix(".npz"))
    task = cached_task(task_name)
    ctrl = from_config(controller, task.hand, controller_config(controller))
    log = run_episode(task, ctrl, make_source("scripted", task, seed=seed), seed=seed)
    expected = STORED[episode]
    assert set(log.metrics) == set(expected)
    for name, value in expected.items():
        got = log.metrics[name]
        assert math.isclose(got, value, rel_tol=0.0, abs_tol=1e-9), f"{name}: {got!r} != stored {value!r}"
