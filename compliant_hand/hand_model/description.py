"""Where a hand came from: its robot description, and the URDF helpers both simulators share.

A :class:`Description` records what a :class:`~compliant_hand.hand_model.HandModel` was
built from (a URDF file and its package folders, an MJCF file, or a compiled
``mujoco.MjModel``), so that the MuJoCo plant (:mod:`compliant_hand.sim`) can build the
same robot. :func:`balance_urdf_inertias` applies MuJoCo's ``balanceinertia`` rule to URDF
text, and :func:`resolve_resource` finds a mesh file the way Pinocchio does
(``package://`` through the package folders, then relative to the URDF).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from compliant_hand.exceptions import ModelLoadError

#: The kinds of description a plant can be built from.
KINDS = ("urdf", "mjcf", "mujoco")


@dataclass(frozen=True)
class Description:
    """What a hand model was loaded from.

    Attributes:
        kind: ``"urdf"``, ``"mjcf"`` (a file MuJoCo compiles) or ``"mujoco"`` (a compiled
            ``mujoco.MjModel`` held in ``mj_model``).
        path: the file (``None`` for ``"mujoco"``).
        package_dirs: folders that ``package://NAME/...`` mesh paths are resolved in
            (URDF only), as Pinocchio's ``package_dirs``.
        mj_model: the compiled model (``"mujoco"`` only; a private copy).
        root: the MuJoCo body whose subtree is the hand (``None``: the whole model).
    """

    kind: str
    path: Path | None = None
    package_dirs: tuple[str, ...] = ()
    mj_model: Any = field(default=None, compare=False, repr=False)
    root: str | None = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ModelLoadError(f"description kind must be one of {KINDS}, got {self.kind!r}")


def read_description(path: Path, kind: str) -> str:
    """The text of an XML description file, or a :class:`ModelLoadError` naming the file."""
    if not path.is_file():
        raise ModelLoadError(f"{kind} file not found: {path}")
    text = path.read_text()
    try:
        ET.fromstring(text)
    except ET.ParseError as exc:
        raise ModelLoadError(f"{path}: malformed {kind} XML: {exc}") from None
    return text


def balance_urdf_inertias(urdf_text: str, source: str = "<string>") -> tuple[str, list[str]]:
    """Make every link inertia satisfy the triangle inequality, as MuJoCo's ``balanceinertia`` does.

    A physical rotational inertia has principal moments with ``A + B >= C`` for every
    permutation. MuJoCo rejects a link that violates it, or (with
    ``balanceinertia="true"``) replaces its three principal moments by their mean. This
    applies the same rule to the URDF text, so Pinocchio and MuJoCo use the same inertias.

    Args:
        urdf_text: URDF XML.
        source: file name for error messages.

    Returns:
        The (possibly) modified URDF text and the names of the links that were changed.
    """
    try:
        root = ET.fromstring(urdf_text)
    except ET.ParseError as exc:
        raise ModelLoadError(f"{source}: malformed URDF XML: {exc}") from None
    changed = []
    for link in root.iter("link"):
        inertia = link.find("inertial/inertia")
        if inertia is None:
            continue
        keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        v = {k: float(inertia.get(k, "0")) for k in keys}
        matrix = np.array(
            [[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]], [v["ixz"], v["iyz"], v["izz"]]]
        )
        moments = np.sort(np.linalg.eigvalsh(matrix))
        if moments[0] + moments[1] >= moments[2]:
            continue
        mean = float(np.trace(matrix) / 3.0)
        for k in keys:
            inertia.set(k, repr(mean) if k in ("ixx", "iyy", "izz") else "0.0")
        changed.append(link.get("name", "?"))
    if not changed:
        return urdf_text, []
    return ET.tostring(root, encoding="unicode"), changed


def default_package_dirs(urdf_path: Path, package_dirs: Sequence[str | Path] = ()) -> tuple[str, ...]:
    """The folders ``package://`` paths are looked up in.

    The given ones, then ``ROS_PACKAGE_PATH``, then every ancestor folder of the URDF (so
    a package that contains its URDF resolves without help).
    """
    dirs = [str(Path(d)) for d in package_dirs]
    dirs += [d for d in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if d]
    dirs += [str(p) for p in Path(urdf_path).resolve().parents]
    return tuple(dict.fromkeys(dirs))


def resolve_resource(filename: str, urdf_path: Path, package_dirs: Sequence[str]) -> Path:
    """The file a URDF ``<mesh filename=...>`` names, found as Pinocchio finds it.

    ``package://NAME/rest`` is looked up as ``DIR/NAME/rest`` in each package folder (and
    as ``DIR/rest`` when ``DIR`` is itself the folder ``NAME``); ``file://`` and plain paths
    are taken relative to the URDF's folder.

    Raises:
        ModelLoadError: the file is not found (the message lists where it was looked for).
    """
    if filename.startswith("package://"):
        rest = filename[len("package://") :]
        package = rest.split("/", 1)[0]
        tail = rest.split("/", 1)[1] if "/" in rest else ""
        candidates = []
        for d in package_dirs:
            candidates.append(Path(d) / rest)
            if Path(d).name == package:
                candidates.append(Path(d) / tail)
        for c in candidates:
            if c.is_file():
                return c.resolve()
        raise ModelLoadError(
            f"{urdf_path}: mesh {filename!r} not found in the package folders {list(package_dirs)}; "
            "pass package_dirs= (the folder that holds the package) as for Pinocchio"
        )
    path = Path(filename[len("file://") :] if filename.startswith("file://") else filename)
    if not path.is_absolute():
        path = Path(urdf_path).resolve().parent / path
    if not path.is_file():
        raise ModelLoadError(f"{urdf_path}: mesh file {filename!r} not found (looked at {path})")
    return path
