"""Geometry sent to meshcat: tube and arrow meshes, MuJoCo geoms as meshcat shapes, materials.

* :func:`tube_mesh`, :func:`arrow_mesh`: triangle meshes of a cylinder / capsule and of the
  unit contact arrow; :func:`contact_arrow_pose` places that arrow at a contact [m].
* :func:`geom_geometry`: the meshcat geometry of one MuJoCo geom (sizes in metres).
* :func:`material`: the Phong material every drawn geom uses.
"""

from __future__ import annotations

import meshcat.geometry as mg
import mujoco
import numpy as np

from compliant_hand.exceptions import InvalidParameterError
from compliant_hand.viz.colors import arrow_length, rgb_to_hex


def tube_mesh(radius: float, half: float, caps: bool, n: int = 20, rings: int = 6):
    """Vertices (V, 3) and faces (F, 3) of a cylinder (flat ends) or capsule along z, centred.

    ``radius`` [m] and ``half`` [m] (half the length of the straight part) as MuJoCo's
    ``geom_size``; ``n`` points per ring, ``rings`` rings per hemispherical cap.
    """
    angles = np.linspace(0, 2 * np.pi, n, endpoint=False)
    circle = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    profile = []  # (radius, z) from bottom to top
    if caps:
        for k in range(rings + 1):
            a = -np.pi / 2 + (np.pi / 2) * k / rings
            profile.append((radius * np.cos(a), -half + radius * np.sin(a)))
        for k in range(rings + 1):
            a = (np.pi / 2) * k / rings
            profile.append((radius * np.cos(a), half + radius * np.sin(a)))
    else:
        profile = [
            (0.0, -half),
            (radius, -half),
            (radius, -half),
            (radius, half),
            (radius, half),
            (0.0, half),
        ]
    verts = np.array([[r * c[0], r * c[1], z] for r, z in profile for c in circle])
    faces = []
    for i in range(len(profile) - 1):
        for j in range(n):
            a, b = i * n + j, i * n + (j + 1) % n
            c, d = a + n, b + n
            faces += [[a, b, d], [a, d, c]]
    return verts, np.array(faces)


def arrow_mesh(n: int = 12):
    """Vertices (V, 3) and faces (F, 3) of a unit-length arrow along +z (shaft + head), radius 1.

    The caller scales it (see :func:`contact_arrow_pose`); ``n`` points per ring.
    """
    angles = np.linspace(0, 2 * np.pi, n, endpoint=False)
    circle = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    profile = [(0.0, 0.0), (0.35, 0.0), (0.35, 0.72), (1.0, 0.72), (0.0, 1.0)]
    verts = np.array([[r * c[0], r * c[1], z] for r, z in profile for c in circle])
    faces = []
    for i in range(len(profile) - 1):
        for j in range(n):
            a, b = i * n + j, i * n + (j + 1) % n
            faces += [[a, b, b + n], [a, b + n, a + n]]
    return verts, np.array(faces)


def geom_geometry(model: mujoco.MjModel, g: int) -> tuple[mg.Geometry, str]:
    """The meshcat geometry of MuJoCo geom ``g`` (in the geom frame, metres) and its kind name.

    Raises:
        InvalidParameterError: for a geom type the viewer does not draw (height fields).
    """
    t, size = int(model.geom_type[g]), model.geom_size[g]
    G = mujoco.mjtGeom
    if t == G.mjGEOM_PLANE:
        sx = size[0] if size[0] > 0 else 1.0
        sy = size[1] if size[1] > 0 else 1.0
        return mg.Box([2 * sx, 2 * sy, 1e-3]), "plane"
    if t == G.mjGEOM_SPHERE:
        return mg.Sphere(float(size[0])), "sphere"
    if t == G.mjGEOM_CAPSULE:
        return mg.TriangularMeshGeometry(*tube_mesh(float(size[0]), float(size[1]), True)), "capsule"
    if t == G.mjGEOM_ELLIPSOID:
        return mg.Ellipsoid(list(map(float, size[:3]))), "ellipsoid"
    if t == G.mjGEOM_CYLINDER:
        return mg.TriangularMeshGeometry(*tube_mesh(float(size[0]), float(size[1]), False)), "cylinder"
    if t == G.mjGEOM_BOX:
        return mg.Box([2 * float(s) for s in size[:3]]), "box"
    if t == G.mjGEOM_MESH:
        m = int(model.geom_dataid[g])
        v0, nv = model.mesh_vertadr[m], model.mesh_vertnum[m]
        f0, nf = model.mesh_faceadr[m], model.mesh_facenum[m]
        return mg.TriangularMeshGeometry(model.mesh_vert[v0 : v0 + nv], model.mesh_face[f0 : f0 + nf]), "mesh"
    raise InvalidParameterError(f"geom {g} has type {t}, which the viewer does not draw")


def material(rgb, opacity: float = 1.0) -> mg.MeshPhongMaterial:
    """A Phong material of colour ``rgb`` (RGB in [0, 1]); transparent when ``opacity`` < 1."""
    kw = {"opacity": float(opacity), "transparent": True} if opacity < 1.0 else {}
    return mg.MeshPhongMaterial(color=rgb_to_hex(rgb), shininess=30, **kw)


def contact_arrow_pose(pos, force_on_object) -> tuple[np.ndarray, list[float]]:
    """Rigid pose (4x4) and scale (3,) of the unit arrow (+z) at ``pos`` [m] along ``force_on_object`` [N].

    ``force_on_object`` is the force the hand exerts on the touched body (world frame), i.e.
    :attr:`compliant_hand.sim.Contact.force`. The arrow's length is :func:`arrow_length` of
    the force magnitude [m]; its radius 2.5 mm.
    """
    f = np.asarray(force_on_object, dtype=float)
    n = float(np.linalg.norm(f))
    z = f / n if n > 1e-12 else np.array([0.0, 0.0, 1.0])
    x = np.cross(z, [1.0, 0.0, 0.0])
    if np.linalg.norm(x) < 1e-6:
        x = np.cross(z, [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2] = x, y, z
    T[:3, 3] = pos
    return T, [0.0025, 0.0025, max(float(arrow_length(n)), 1e-6)]
