"""TeachNet for ``compliant_hand``: paired synthetic depth data, network, training, target source.

Synthetic paired human/robot depth data, the two-branch network, training, evaluation
and an image-driven target source.

``human_hand``, ``pose_prior``, ``render``, ``retarget``, ``task_poses``, ``curves`` and the
rendering half of ``views`` are torch-free; ``teachnet``, ``train``,
``evaluate``, ``dataset`` (training side) and ``source`` need the ``vision`` extra (torch,
safetensors). Nothing here is imported by the core package.
"""

TEACHNET_JOINTS = (
    "rh_FFJ4",
    "rh_FFJ3",
    "rh_FFJ2",
    "rh_FFJ1",
    "rh_LFJ5",
    "rh_LFJ4",
    "rh_LFJ3",
    "rh_LFJ2",
    "rh_LFJ1",
    "rh_MFJ4",
    "rh_MFJ3",
    "rh_MFJ2",
    "rh_MFJ1",
    "rh_RFJ4",
    "rh_RFJ3",
    "rh_RFJ2",
    "rh_RFJ1",
    "rh_THJ5",
    "rh_THJ4",
    "rh_THJ3",
    "rh_THJ2",
    "rh_THJ1",
)
"""TeachNet's 22 outputs (MoveIt order, fingers alphabetical); map to HandModel BY NAME."""

__all__ = ["TEACHNET_JOINTS"]
