"""The one place that resolves the project's data folders (``urdf/``, ``tasks/``).

In a source checkout they sit next to the package; in an installed wheel they are
copied into ``compliant_hand/_data/`` (see ``pyproject.toml``).
"""

from __future__ import annotations

from pathlib import Path

from compliant_hand.exceptions import ModelLoadError

_PACKAGE = Path(__file__).resolve().parent


def _data_dir(name: str) -> Path:
    for candidate in (_PACKAGE.parent / name, _PACKAGE / "_data" / name):
        if candidate.is_dir():
            return candidate
    raise ModelLoadError(f"compliant_hand data folder {name!r} not found next to {_PACKAGE}")


def urdf_dir() -> Path:
    """Folder holding the project's robot descriptions."""
    return _data_dir("urdf")


def tasks_dir() -> Path:
    """Folder holding the task scenarios (YAML + MJCF fragments)."""
    return _data_dir("tasks")


def shadow_hand_urdf() -> Path:
    """Path of the project's right Shadow hand URDF."""
    return urdf_dir() / "shadow_hand_right.urdf"


def shadow_hand_params() -> Path:
    """Path of the parameter file the Shadow URDF is generated from (armature lives there)."""
    return urdf_dir() / "shadow_hand_params.json"


def example_robot_data_dir() -> Path:
    """The ``share/example-robot-data`` folder of the installed example-robot-data package."""
    from importlib import metadata

    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError as exc:  # pragma: no cover - core dependency
        raise ModelLoadError("example-robot-data is not installed (pip install example-robot-data)") from exc
    share = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data")))
    if not share.is_dir():
        raise ModelLoadError(f"example-robot-data share folder not found at {share}")
    return share


def allegro_hand_urdf(side: str = "right") -> Path:
    """Path of example-robot-data's Allegro hand URDF (``side`` is 'right' or 'left')."""
    if side not in ("right", "left"):
        raise ModelLoadError(f"Allegro hand side must be 'right' or 'left', got {side!r}")
    return (
        example_robot_data_dir()
        / "robots"
        / "allegro_hand_description"
        / "urdf"
        / f"allegro_{side}_hand.urdf"
    )
