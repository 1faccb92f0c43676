"""Target sources: where the controller's joint targets come from.

Every source follows :class:`~compliant_hand.targets.source.TargetSource`: ``reset()``,
``src(t) -> q_des (nv,) | None`` (None: no usable frame, the loop holds the last target),
``params()``. The registered ones, by name (:data:`SOURCES`, built by :func:`make_source`):

``scripted``
    The scenario's demonstrator through a TeachNet-like stream (bias, per-frame noise,
    camera rate, latency): :class:`~compliant_hand.targets.scripted.ScriptedSource`.
``teachnet``
    The demonstrator's hand *rendered* as a human hand and read by the shipped TeachNet:
    :class:`~compliant_hand.targets.teachnet.RenderedTeachNetSource` (``vision`` extra).
``teachnet-camera``
    A depth camera read by TeachNet, for live teleoperation:
    :class:`~compliant_hand.targets.camera.CameraTargetSource` (``vision`` extra; the
    RealSense camera needs the ``camera`` extra).
``replay``
    A recorded episode's target stream: :class:`~compliant_hand.targets.replay.ReplaySource`.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from compliant_hand.exceptions import CompliantHandError, UnknownNameError
from compliant_hand.targets.replay import ReplaySource
from compliant_hand.targets.scripted import ScriptedSource, TeleopTargets
from compliant_hand.targets.source import JointTarget, TargetSource


def _scripted(task, seed: int, **_: Any) -> TargetSource:
    return ScriptedSource(task, seed)


def _teachnet(task, seed: int, *, checkpoint: str | Path | None = None, **_: Any) -> TargetSource:
    try:
        from compliant_hand.targets.teachnet import RenderedTeachNetSource
    except ImportError as exc:  # pragma: no cover - depends on the installed extras
        raise CompliantHandError(
            f"the teachnet source needs the vision extra: pip install 'compliant_hand[vision]' ({exc})"
        ) from None
    return RenderedTeachNetSource(task, checkpoint, seed=seed)


def _teachnet_camera(
    task, seed: int, *, checkpoint: str | Path | None = None, camera=None, **_: Any
) -> TargetSource:
    from compliant_hand.targets.camera import CameraTargetSource, RealSenseCamera, teachnet_net

    net = teachnet_net(task.hand, checkpoint)
    return CameraTargetSource(camera if camera is not None else RealSenseCamera(), net)


def _replay(task, seed: int, *, replay_file: str | Path | None = None, **_: Any) -> TargetSource:
    if replay_file is None:
        raise CompliantHandError("the replay source needs a recorded episode: --replay-file EPISODE.npz")
    return ReplaySource(replay_file, task.hand.joint_names)


#: name -> factory ``(task, seed, **options) -> TargetSource``.
SOURCES: dict[str, Callable[..., TargetSource]] = {
    "scripted": _scripted,
    "teachnet": _teachnet,
    "teachnet-camera": _teachnet_camera,
    "replay": _replay,
}


def make_source(
    name: str,
    task,
    *,
    seed: int = 0,
    replay_file: str | Path | None = None,
    checkpoint: str | Path | None = None,
    camera=None,
) -> TargetSource:
    """The target source ``name`` for one episode of ``task`` (see :data:`SOURCES`).

    Args:
        name: a key of :data:`SOURCES`.
        task: the :class:`~compliant_hand.scenarios.task.Task` the source drives.
        seed: the trial seed (noise streams).
        replay_file: the recorded episode (``replay``).
        checkpoint: TeachNet weights (``teachnet``, ``teachnet-camera``; default the shipped ones).
        camera: a :class:`~compliant_hand.targets.camera.DepthCamera` (``teachnet-camera``;
            default a RealSense camera).

    Raises:
        UnknownNameError: ``name`` is not registered.
    """
    try:
        factory = SOURCES[name]
    except (KeyError, TypeError):
        raise UnknownNameError("target source", str(name), list(SOURCES)) from None
    return factory(task, seed, replay_file=replay_file, checkpoint=checkpoint, camera=camera)


__all__ = [
    "SOURCES",
    "JointTarget",
    "ReplaySource",
    "ScriptedSource",
    "TargetSource",
    "TeleopTargets",
    "make_source",
]
