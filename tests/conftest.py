"""Shared fixtures: the two hands (Pinocchio model + MuJoCo plant) and the pendulum twin.

The hand fixtures are session-scoped because loading and compiling take most of a test's
time. Tests that step or set a plant must call ``sim.reset(...)`` / ``sim.set_state(...)``
themselves and must not change the models (armature, gravity); build a fresh hand for that.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pytest

from compliant_hand.hand_model import HandModel
from compliant_hand.sim import HandSim

MODELS_DIR = Path(__file__).resolve().parent / "models"
PENDULUM_URDF = MODELS_DIR / "pendulum2.urdf"
PENDULUM_MJCF = MODELS_DIR / "pendulum2.xml"
PENDULUM_ARMATURE = 0.01  # [kg m^2], the value written in pendulum2.xml


class HandPair(NamedTuple):
    """A Pinocchio hand, its MuJoCo plant, and the warnings its loader issued."""

    hand: HandModel
    sim: HandSim
    load_warnings: tuple[str, ...]


def _load(loader) -> HandPair:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        hand = loader()
    sim = HandSim(hand)
    return HandPair(hand, sim, tuple(str(w.message) for w in caught))


@pytest.fixture(scope="session")
def shadow() -> HandPair:
    """The project's right Shadow hand (24 DoF) and its default (uncoupled) plant."""
    return _load(HandModel.shadow_hand)


@pytest.fixture(scope="session")
def allegro() -> HandPair:
    """example-robot-data's right Allegro hand (16 DoF); its loader warns about balanced inertias."""
    return _load(HandModel.allegro_hand)


@pytest.fixture()
def pendulum() -> HandModel:
    """The two-link pendulum from URDF with armature 0.01 (a fresh model per test: cheap)."""
    return HandModel.from_urdf(PENDULUM_URDF, armature=PENDULUM_ARMATURE)


@pytest.fixture()
def rng() -> np.random.Generator:
    """A seeded generator, so failures reproduce."""
    return np.random.default_rng(20240531)


def _random_states(
    hand: HandModel, n: int, seed: int, vmax: float = 3.0
) -> list[tuple[np.ndarray, np.ndarray]]:
    gen = np.random.default_rng(seed)
    return [(hand.random_configuration(gen), gen.uniform(-vmax, vmax, hand.nv)) for _ in range(n)]


@pytest.fixture(scope="session")
def random_states():
    """``random_states(hand, n, seed, vmax=3.0)``: n (q, v) pairs, q uniform in the limits, |v| <= vmax."""
    return _random_states
