"""Contact: the one record of a MuJoCo contact used by the plant, the tasks, the recorder and the viewer."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Contact(NamedTuple):
    """One active contact, as MuJoCo resolved it (``mj_contactForce``).

    For a hand contact returned by :meth:`~compliant_hand.scenarios.task.Task.hand_object_contacts`
    ``body1`` is the hand link and ``body2`` what it touches, so ``force`` is the force the
    hand exerts on the other body and ``-force`` the force on the hand link.

    Attributes:
        body1, body2: names of the two bodies.
        geom1, geom2: names (or ``"geom<id>"``) of the two geoms.
        position: contact point in the world frame (3,) [m].
        normal: unit contact normal in the world frame, pointing from body1 to body2 (3,).
        force: contact force on body2 from body1, world frame (3,) [N]
            (normal component ``force @ normal`` ≥ 0 for a pushing contact).
        normal_force: magnitude of the normal component [N].
        body1_id, body2_id: MuJoCo body ids of body1 and body2.
    """

    body1: str
    body2: str
    geom1: str
    geom2: str
    position: np.ndarray
    normal: np.ndarray
    force: np.ndarray
    normal_force: float
    body1_id: int = -1
    body2_id: int = -1
