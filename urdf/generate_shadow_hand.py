"""Write ``shadow_hand_right.urdf`` from ``shadow_hand_params.json``.

Run from anywhere: ``python urdf/generate_shadow_hand.py``. The output is committed, so
nothing at run time needs this script; it exists so every number in the URDF can be
traced to the parameter file (and from there to the sources in ``urdf/README.md``).

Choices made here (also in ``urdf/README.md``):

* Capsules are written as one cylinder plus two spheres, because urdfdom (and so
  Pinocchio's URDF parser) has no ``<capsule>``. The pieces are named
  ``<link>__capsule<i>__{cyl,sph0,sph1}`` so the MuJoCo scene builder can fuse them back
  into one capsule geom (the same solid, smoother contacts).
* Visual geometry repeats the collision primitives, coloured per finger.
* Tip frames (``rh_fftip`` ...) are massless links on fixed joints: Pinocchio turns them
  into frames, MuJoCo (``fusestatic="false"``) into massless bodies.
* Joint armature cannot be written in URDF; it is stored in ``shadow_hand_params.json``
  and applied by ``HandModel`` (Pinocchio ``model.armature``) and the MuJoCo scene alike.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from xml.sax.saxutils import quoteattr

HERE = Path(__file__).resolve().parent
PARAMS = HERE / "shadow_hand_params.json"
OUTPUT = HERE / "shadow_hand_right.urdf"

COLOURS = {
    "forearm": "0.25 0.25 0.28 1",
    "wrist": "0.35 0.35 0.38 1",
    "palm": "0.15 0.15 0.17 1",
    "ff": "0.55 0.55 0.60 1",
    "mf": "0.55 0.55 0.60 1",
    "rf": "0.55 0.55 0.60 1",
    "lf": "0.55 0.55 0.60 1",
    "th": "0.55 0.55 0.60 1",
}


def _fmt(values: list[float]) -> str:
    return " ".join(repr(float(v)) for v in values)


def _colour(link: str) -> str:
    short = link.removeprefix("rh_")
    for key, rgba in COLOURS.items():
        if short.startswith(key):
            return rgba
    return "0.5 0.5 0.5 1"


def _capsule_parts(shape: dict, index: int, link: str) -> list[tuple[str, str, list, list]]:
    """Split a capsule into (name, geometry xml, xyz, rpy) pieces: cylinder + two end spheres."""
    import numpy as np

    r, length = float(shape["radius"]), float(shape["length"])
    xyz = np.asarray(shape["xyz"], dtype=float)
    roll, pitch, yaw = (float(a) for a in shape["rpy"])
    cr, sr, cp, sp, cy, sy = (
        np.cos(roll),
        np.sin(roll),
        np.cos(pitch),
        np.sin(pitch),
        np.cos(yaw),
        np.sin(yaw),
    )
    # Local z axis of the shape, expressed in the link frame (third column of Rz Ry Rx).
    axis = np.array([cy * sp * cr + sy * sr, sy * sp * cr - cy * sr, cp * cr])
    base = f"{link}__capsule{index}"
    ends = [xyz - 0.5 * length * axis, xyz + 0.5 * length * axis]
    parts = [(f"{base}__cyl", f'<cylinder radius="{r!r}" length="{length!r}"/>', list(xyz), shape["rpy"])]
    for k, end in enumerate(ends):
        parts.append((f"{base}__sph{k}", f'<sphere radius="{r!r}"/>', list(end), [0.0, 0.0, 0.0]))
    return parts


def _shape_parts(shape: dict, index: int, link: str) -> list[tuple[str, str, list, list]]:
    kind = shape["type"]
    if kind == "capsule":
        return _capsule_parts(shape, index, link)
    if kind == "box":
        geom = f'<box size="{_fmt(shape["size"])}"/>'
    elif kind == "cylinder":
        geom = f'<cylinder radius="{float(shape["radius"])!r}" length="{float(shape["length"])!r}"/>'
    elif kind == "sphere":
        geom = f'<sphere radius="{float(shape["radius"])!r}"/>'
    else:
        raise ValueError(f"link {link}: unknown collision shape type {kind!r}")
    return [(f"{link}__{kind}{index}", geom, shape["xyz"], shape["rpy"])]


def _link_xml(link: dict) -> list[str]:
    name = link["name"]
    inertia = link["inertia"]
    lines = [f"  <link name={quoteattr(name)}>"]
    lines.append("    <inertial>")
    lines.append(f'      <origin xyz="{_fmt(link["com"])}" rpy="0 0 0"/>')
    lines.append(f'      <mass value="{float(link["mass"])!r}"/>')
    lines.append(
        "      <inertia "
        + " ".join(f'{k}="{float(inertia[k])!r}"' for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"))
        + "/>"
    )
    lines.append("    </inertial>")
    rgba = _colour(name)
    for index, shape in enumerate(link["collision"]):
        for part_name, geom, xyz, rpy in _shape_parts(shape, index, name):
            origin = f'<origin xyz="{_fmt(xyz)}" rpy="{_fmt(rpy)}"/>'
            lines.append(f"    <visual name={quoteattr(part_name)}>")
            lines.append(f"      {origin}")
            lines.append(f"      <geometry>{geom}</geometry>")
            lines.append(f'      <material name={quoteattr(name + "_mat")}><color rgba="{rgba}"/></material>')
            lines.append("    </visual>")
            lines.append(f"    <collision name={quoteattr(part_name)}>")
            lines.append(f"      {origin}")
            lines.append(f"      <geometry>{geom}</geometry>")
            lines.append("    </collision>")
    lines.append("  </link>")
    return lines


def _joint_xml(joint: dict) -> list[str]:
    return [
        f'  <joint name={quoteattr(joint["name"])} type="revolute">',
        f'    <parent link={quoteattr(joint["parent"])}/>',
        f'    <child link={quoteattr(joint["child"])}/>',
        f'    <origin xyz="{_fmt(joint["origin_xyz"])}" rpy="{_fmt(joint["origin_rpy"])}"/>',
        f'    <axis xyz="{_fmt(joint["axis"])}"/>',
        f'    <limit lower="{float(joint["lower"])!r}" upper="{float(joint["upper"])!r}" '
        f'effort="{float(joint["effort"])!r}" velocity="{float(joint["velocity"])!r}"/>',
        f'    <dynamics damping="{float(joint["damping"])!r}" friction="0.0"/>',
        "  </joint>",
    ]


def _fixed_frame_xml(frame: dict) -> list[str]:
    # A massless link on a fixed joint: a frame in Pinocchio, a massless body in MuJoCo.
    return [
        f'  <link name={quoteattr(frame["name"])}/>',
        f'  <joint name={quoteattr(frame["name"] + "_joint")} type="fixed">',
        f'    <parent link={quoteattr(frame["parent"])}/>',
        f'    <child link={quoteattr(frame["name"])}/>',
        f'    <origin xyz="{_fmt(frame["xyz"])}" rpy="{_fmt(frame["rpy"])}"/>',
        "  </joint>",
    ]


def generate(params: dict) -> str:
    """Return the URDF text for the parameter dictionary."""
    lines = [
        '<?xml version="1.0"?>',
        "<!-- Generated by urdf/generate_shadow_hand.py from urdf/shadow_hand_params.json."
        " Do not edit by hand; see urdf/README.md. -->",
        '<robot name="shadow_hand_right">',
        "  <mujoco>",
        '    <compiler angle="radian" balanceinertia="false" discardvisual="true" fusestatic="false" strippath="false"/>',
        "  </mujoco>",
    ]
    for link in params["links"]:
        lines += _link_xml(link)
    for joint in params["joints"]:
        lines += _joint_xml(joint)
    for frame in params["tip_frames"]:
        lines += _fixed_frame_xml(frame)
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def main() -> int:
    params = json.loads(PARAMS.read_text())
    OUTPUT.write_text(generate(params))
    print(f"wrote {OUTPUT} ({len(params['joints'])} joints, {len(params['links'])} links)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
