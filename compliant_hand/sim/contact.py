"""Contact: the one record of a MuJoCo contact used by the plant, the tasks, the recorder and the viewer."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from compliant_hand.exceptions import InvalidParameterError
from compliant_hand.sim.buffers import GrowingArray

_ND, _F64 = np.ndarray, np.dtype(np.float64)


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


class ContactArrays(NamedTuple):
    """The hand contacts of one step as arrays, one row per contact (what :class:`Contact` records hold).

    ``hand_body``/``other_body`` are MuJoCo body ids (the hand link, what it touches),
    ``hand_geom``/``other_geom`` geom ids; ``position`` (n, 3) [m], ``normal`` (n, 3) (from the
    hand into the other body) and ``force`` (n, 3) [N] (on the other body from the hand) are in
    the world frame; ``normal_force`` (n,) [N].
    """

    hand_body: np.ndarray
    other_body: np.ndarray
    hand_geom: np.ndarray
    other_geom: np.ndarray
    position: np.ndarray
    normal: np.ndarray
    force: np.ndarray
    normal_force: np.ndarray

    @classmethod
    def from_contacts(cls, contacts) -> ContactArrays | None:
        """The arrays of a sequence of :class:`Contact` records (None for an empty one)."""
        if not contacts:
            return None
        ids = np.array([(c.body1_id, c.body2_id) for c in contacts], dtype=np.int64)
        vectors = np.array([(c.position, c.normal, c.force) for c in contacts], dtype=float)
        return cls(
            ids[:, 0], ids[:, 1], np.full(len(ids), -1), np.full(len(ids), -1),
            vectors[:, 0], vectors[:, 1], vectors[:, 2],
            np.array([c.normal_force for c in contacts], dtype=float),
        )  # fmt: skip


class ContactReadout:
    """Per-step normal forces of the hand's contacts, without building :class:`Contact` records.

    For each active contact between a hand body and a non-hand body (MuJoCo contact order,
    as :meth:`~compliant_hand.scenarios.task.Task.hand_object_contacts` lists them) the
    normal force is what ``mj_contactForce`` reports as its first component: the sum of the
    pyramid's edge forces, in MuJoCo's order (``mju_decodePyramid``), or ``efc_force`` of the
    normal row (elliptic cones, frictionless contacts). :meth:`read` writes them to ``out``
    and adds each to ``acc[0 if is_object[other] else 1, region[hand body]]``.

    Args:
        model, data: the MuJoCo model and data.
        is_hand_body, region, is_object: per MuJoCo body: a hand link, its contact region
            (index into the acc columns), an object (else scenery).
    """

    def __init__(self, model, data, is_hand_body: np.ndarray, region: np.ndarray, is_object: np.ndarray):
        import mujoco

        from compliant_hand.hand_model.jit import compiled_entry, load_kernels

        self.model, self.data = model, data
        self._is_hand = np.ascontiguousarray(is_hand_body, dtype=np.bool_)
        self._region = np.ascontiguousarray(region, dtype=np.int64)
        self._is_object = np.ascontiguousarray(is_object, dtype=np.bool_)
        self._pyramidal = int(model.opt.cone) == int(mujoco.mjtCone.mjCONE_PYRAMIDAL)
        self._kernels = load_kernels("compliant_hand.sim.kernels")
        body = np.asarray(model.geom_bodyid, dtype=np.int64)  # per geom: its body and that body's facts
        self._geom_info = np.stack([body, self._is_hand[body], self._region[body], self._is_object[body]])
        self._acc_shape = (2, 1 + int(self._region.max(initial=0)))  # (object, scenery) x regions
        kern = self._kernels
        if kern is not None:  # entry points without numba's type dispatch (MuJoCo's views: any strides)
            con, ints, f = data.contact, np.zeros((1, 4), dtype=np.int64), np.zeros((1, 3))
            self._normal_forces = compiled_entry(
                kern.hand_normal_forces, con.geom, con.efc_address, con.dim, data.efc_force, self._geom_info,
                self._pyramidal, np.zeros(self._acc_shape), np.zeros(1),
                any_layout=(0, 1, 2, 3, 6, 7),
            )  # fmt: skip
            self._arrays = compiled_entry(
                kern.hand_contact_arrays, con.geom, con.efc_address, con.dim, con.friction, con.frame,
                con.pos, data.efc_force, self._geom_info, self._pyramidal, ints, f, f, f, f[0],
                any_layout=(0, 1, 2, 3, 4, 5, 6),
            )  # fmt: skip

    def read(self, acc: np.ndarray, out: np.ndarray) -> int:
        """This step's hand contacts: normal forces into ``out[:n]`` [N], added into ``acc``; returns n.

        ``out`` must hold ``data.ncon`` entries.
        """
        data = self.data
        ncon = data.ncon
        if ncon == 0:
            return 0
        if not (
            type(acc) is _ND and type(out) is _ND and acc.dtype is _F64 and out.dtype is _F64
            and acc.ndim == 2 and acc.shape[0] == 2 and acc.shape[1] >= self._acc_shape[1]
            and out.ndim == 1 and out.shape[0] >= ncon
        ):  # fmt: skip
            raise InvalidParameterError(
                f"ContactReadout.read: acc must be a float64 (2, >= {self._acc_shape[1]}) array (object, "
                f"scenery) x regions and out a float64 vector of at least data.ncon = {ncon} entries"
            )
        return self._read(data, acc, out)

    def _read(self, data, acc: np.ndarray, out: np.ndarray) -> int:
        """:meth:`read` with buffers known to be right (``ContactForceLog`` makes its own), ncon > 0."""
        con = data.contact
        if self._kernels is not None:
            return self._normal_forces(
                con.geom, con.efc_address, con.dim, data.efc_force, self._geom_info, self._pyramidal, acc, out
            )
        return self._read_numpy(con, acc, out)

    def arrays(self) -> ContactArrays | None:
        """This step's hand contacts as :class:`ContactArrays` (None without any).

        Forces as ``mj_contactForce`` gives them (normal, tangents), turned into the world
        frame with the contact frame and signed so that they act on the other body.
        """
        data = self.data
        ncon = data.ncon
        if ncon == 0:
            return None
        if self._kernels is None:
            return self._arrays_numpy()
        con = data.contact
        ints, vec = np.empty((ncon, 4), dtype=np.int64), np.empty((3, ncon, 3))
        fn = np.empty(ncon)
        n = self._arrays(
            con.geom, con.efc_address, con.dim, con.friction, con.frame, con.pos, data.efc_force,
            self._geom_info, self._pyramidal, ints, vec[0], vec[1], vec[2], fn,
        )  # fmt: skip
        if n == 0:
            return None
        i = ints[:n]
        return ContactArrays(i[:, 0], i[:, 1], i[:, 2], i[:, 3], vec[0, :n], vec[1, :n], vec[2, :n], fn[:n])

    def _arrays_numpy(self) -> ContactArrays | None:
        """The reference of :meth:`arrays` (``mj_contactForce`` per contact, then the contact frames)."""
        if self.data.ncon == 0:
            return None
        contact = self.data.contact
        found = self._records_numpy(contact)
        if found is None:
            return None
        selected, ints, hand_first, local = found
        frames = contact.frame[selected].reshape(-1, 3, 3)  # rows: normal, tangents (world)
        world = np.einsum("kji,kj->ki", frames, local)  # force on geom2 from geom1
        sign = np.where(hand_first, 1.0, -1.0)[:, None]
        return ContactArrays(
            ints[:, 0], ints[:, 1], ints[:, 2], ints[:, 3],
            contact.pos[selected], frames[:, 0, :] * sign, world * sign, local[:, 0],
        )  # fmt: skip

    def records(self):
        """The hand contacts for :class:`Contact` records, or None without any.

        Returns ``(index, ints, hand_first, local)``: the contacts' indices in ``data.contact``,
        rows (hand body, other body, hand geom, other geom), whether the hand is geom1, and
        the first three components of ``mj_contactForce`` (normal, tangent 1, tangent 2) [N].
        """
        data = self.data
        if data.ncon == 0:
            return None
        con = data.contact
        if self._kernels is None:
            return self._records_numpy(con)
        ncon = data.ncon
        idx, ints = np.empty(ncon, dtype=np.int64), np.empty((ncon, 4), dtype=np.int64)
        first, local = np.empty(ncon, dtype=np.bool_), np.empty((ncon, 3))
        n = self._kernels.hand_contact_records(
            con.geom, con.efc_address, con.dim, con.friction, data.efc_force, self.model.geom_bodyid,
            self._is_hand, self._pyramidal, idx, ints, first, local,
        )  # fmt: skip
        return (idx[:n], ints[:n], first[:n], local[:n]) if n else None

    def _records_numpy(self, con):
        """The reference of :meth:`records` (``mj_contactForce`` per contact)."""
        import mujoco

        model, data = self.model, self.data
        geoms = con.geom  # (ncon, 2)
        bodies = model.geom_bodyid[geoms]
        is_hand = self._is_hand[bodies]
        selected = np.flatnonzero((is_hand[:, 0] != is_hand[:, 1]) & (con.efc_address >= 0))
        if selected.size == 0:
            return None
        local = np.empty((selected.size, 3))  # normal, tangent1, tangent2 components
        wrench = np.zeros(6)
        for k, i in enumerate(selected):
            mujoco.mj_contactForce(model, data, int(i), wrench)
            local[k] = wrench[:3]
        first = is_hand[selected, 0]
        pair, gpair = bodies[selected], geoms[selected]
        ints = np.stack(
            [
                np.where(first, pair[:, 0], pair[:, 1]),
                np.where(first, pair[:, 1], pair[:, 0]),
                np.where(first, gpair[:, 0], gpair[:, 1]),
                np.where(first, gpair[:, 1], gpair[:, 0]),
            ],
            axis=1,
        )
        return selected, ints, first, local

    def _read_numpy(self, con, acc: np.ndarray, out: np.ndarray) -> int:
        """The reference readout (what the kernel computes)."""
        bodies = self.model.geom_bodyid[con.geom]
        is_hand = self._is_hand[bodies]
        address = con.efc_address
        selected = np.flatnonzero((is_hand[:, 0] != is_hand[:, 1]) & (address >= 0))
        force = self.data.efc_force
        for n, i in enumerate(selected.tolist()):
            adr, dim = int(address[i]), int(con.dim[i])
            if self._pyramidal and dim > 1:
                f = 0.0
                for x in force[adr : adr + 2 * (dim - 1)].tolist():
                    f += x
            else:
                f = float(force[adr])
            out[n] = f
            hand, other = (bodies[i, 0], bodies[i, 1]) if is_hand[i, 0] else (bodies[i, 1], bodies[i, 0])
            acc[0 if self._is_object[other] else 1, self._region[hand]] += f
        return selected.size


class ContactForceLog:
    """The hand's contact forces at every control step, for the force metrics.

    Per step: each region's summed normal force on the objects (row 0) and on the scenery
    (row 1), and every hand contact's normal force, in contact order; in preallocated arrays
    (sized for ``steps``, grown when more come). :meth:`add_step` reads them from the plant
    (a :class:`ContactReadout`, no records built); :meth:`add_contacts` from :class:`Contact`
    records (the same numbers).

    Args:
        readout: the task's :class:`ContactReadout`.
        region, is_object: per MuJoCo body, the hand link's region, whether it is an object.
        n_regions: the number of regions (columns).
        timestep: the control period [s] (the steps' times are ``k·timestep``).
        steps: the expected number of steps.
    """

    def __init__(
        self, readout: ContactReadout, region, is_object, n_regions: int, timestep: float, steps: int = 0
    ):
        self.readout, self.region, self.is_object, self.timestep = readout, region, is_object, timestep
        self._forces = GrowingArray((), 4 * steps + 64)
        self._region = GrowingArray((2, n_regions), steps)
        self._times: dict[int, float] = {}  # step -> time given to add_contacts
        self.current = np.zeros((2, n_regions))  # the last step's row

    @property
    def forces(self) -> np.ndarray:
        """Every hand contact's normal force, at every step, in order [N]."""
        return self._forces.view()

    @property
    def region_forces(self) -> np.ndarray:
        """Per step (2, n_regions): each region's summed normal force on the objects, on the scenery [N]."""
        return self._region.view()

    @property
    def step_times(self) -> np.ndarray:
        """The time of each step [s] (``k·timestep`` unless :meth:`add_contacts` was given one)."""
        t = np.arange(self._region.n) * self.timestep
        for k, value in self._times.items():
            t[k] = value
        return t

    def add_step(self) -> np.ndarray:
        """Account this step from the plant; returns its (2, n_regions) row."""
        steps, forces = self._region, self._forces
        k, n = steps.n, forces.n
        acc = (steps.data if k < len(steps.data) else steps.room())[k]
        readout = self.readout
        data = readout.data
        ncon = data.ncon
        buf = forces.data if n + ncon <= len(forces.data) else forces.room(ncon)
        if ncon:  # acc: a (2, n_regions) float64 row; buf[n:]: room for ncon more forces
            forces.n = n + readout._read(data, acc, buf[n:])
        steps.n = k + 1
        self.current = acc
        return acc

    def add_contacts(self, contacts, t: float | None = None) -> np.ndarray:
        """Account this step from contact records; returns its (2, n_regions) row."""
        k = self._region.n
        acc = self._region.room()[k]
        buf = self._forces.room(len(contacts))
        region, is_object = self.region, self.is_object
        for c in contacts:
            buf[self._forces.n] = c.normal_force
            self._forces.n += 1
            acc[0 if is_object[c.body2_id] else 1, region[c.body1_id]] += c.normal_force
        if t is not None:
            self._times[k] = t
        self._region.n = k + 1
        self.current = acc
        return acc
