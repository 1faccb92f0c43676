"""Metric functions on hand-built cases with known answers (and one physical case in MuJoCo)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from compliant_hand import metrics

G = 9.81


# --------------------------------------------------------------------------- total_normal_force
BOX_XML = """
<mujoco model="box_on_floor">
  <option timestep="0.002" gravity="0 0 -{g}"/>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="box" pos="0 0 0.06">
      <freejoint/>
      <geom name="box_geom" type="box" size="0.04 0.03 0.05" mass="{m}"/>
    </body>
  </worldbody>
</mujoco>
"""


@pytest.mark.parametrize("mass", [0.2, 1.5])
def test_resting_box_total_normal_force_is_mg(mass):
    model = mujoco.MjModel.from_xml_string(BOX_XML.format(g=G, m=mass))
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=1500)  # 3 s: drop 1 cm and settle
    assert np.linalg.norm(data.qvel) < 1e-6, "box did not come to rest"
    assert data.ncon >= 4  # four corners on the floor
    wrench = np.zeros(6)
    normals = []
    for i in range(data.ncon):
        mujoco.mj_contactForce(model, data, i, wrench)
        normals.append(wrench[0])  # contact frame: first axis is the normal
    total = metrics.total_normal_force(normals)
    assert total == pytest.approx(mass * G, rel=1e-3)


def test_total_normal_force_sum_and_empty():
    assert metrics.total_normal_force([1.0, 2.5, 0.5]) == pytest.approx(4.0)
    assert metrics.total_normal_force([]) == 0.0


# --------------------------------------------------------------------------- force_statistics
def test_force_statistics():
    assert metrics.force_statistics([1.0, 3.0, 2.0, 6.0]) == pytest.approx((6.0, 3.0))
    assert metrics.force_statistics([]) == (0.0, 0.0)


# --------------------------------------------------------------------------- contact_dispersion
def test_contact_dispersion_known_set():
    # region 3: (0,0,0), (2,0,0) cm -> centroid (1,0,0), distances 1, 1 -> RMS 1 cm
    # region 7: (0,0,0), (0,0,4), (0,0,2) cm -> centroid (0,0,2), distances 2, 2, 0 -> RMS sqrt(8/3) cm
    # region 9: a single point -> 0
    cm = 0.01
    points = np.array([[0, 0, 0], [0, 0, 0], [2, 0, 0], [0, 0, 4], [0, 0, 2], [5, 5, 5]], float) * cm
    regions = np.array([3, 7, 3, 7, 7, 9])
    expected = (1.0 + math.sqrt(8.0 / 3.0) + 0.0) / 3.0 * cm
    assert metrics.contact_dispersion(points, regions) == pytest.approx(expected, rel=1e-12)


def test_contact_dispersion_translation_invariant_and_empty():
    rng = np.random.default_rng(1)
    points = rng.normal(size=(20, 3))
    regions = rng.integers(0, 3, 20)
    d = metrics.contact_dispersion(points, regions)
    assert metrics.contact_dispersion(points + [1.0, -2.0, 3.0], regions) == pytest.approx(d)
    assert metrics.contact_dispersion(np.zeros((0, 3)), np.zeros(0)) == 0.0


# --------------------------------------------------------------------------- slip_events
def _slide(speed: float, n: int = 101, dt: float = 0.01, region: int = 1, x0: float = 0.0):
    t = np.arange(n) * dt
    p = np.zeros((n, 3))
    p[:, 0] = x0 + speed * t
    return t, p, np.full(n, region)


def test_slip_events_constant_slide_counts_threshold_crossings():
    # 0.1 m/s sampled at 100 Hz: 1 mm per sample, 100 mm in total. With a 4.5 mm threshold the
    # reference restarts at every 5th sample (5 mm > 4.5 mm, 4 mm is not): events at
    # k = 5, 10, ..., 100 -> 20. The 0.1 s window never expires (an event every 0.05 s).
    t, p, r = _slide(0.1)
    # a second, stationary region with two contacts per sample must add no events
    t2 = np.repeat(t, 2)
    p2 = np.tile([[0.0, 0.01, 0.0], [0.0, -0.01, 0.0]], (len(t), 1))
    r2 = np.full(len(t2), 2)
    times, points, regions = np.concatenate([t, t2]), np.vstack([p, p2]), np.concatenate([r, r2])
    assert metrics.slip_events(times, points, regions, threshold=0.0045, window=0.1) == 20


def test_slip_events_slow_creep_within_window_is_not_slip():
    # 0.01 m/s: at most ~1.1 mm moved before the 0.1 s window restarts the reference -> no event
    t, p, r = _slide(0.01)
    assert metrics.slip_events(t, p, r, threshold=0.0045, window=0.1) == 0


def test_slip_events_mean_of_contacts_and_recontact():
    # two contacts of one region moving symmetrically about a fixed centre: the mean does not move
    n, dt = 50, 0.01
    t = np.repeat(np.arange(n) * dt, 2)
    s = np.repeat(np.arange(n) * 0.002, 2) * np.tile([1.0, -1.0], n)
    p = np.column_stack([s, np.zeros_like(s), np.zeros_like(s)])
    r = np.zeros(len(t), int)
    assert metrics.slip_events(t, p, r, threshold=0.0045, window=0.1) == 0
    # contact lost for longer than the window and re-made 5 cm away: a new contact, not a slip
    t = np.array([0.0, 0.01, 0.02, 0.5, 0.51])
    p = np.array([[0, 0, 0], [0, 0, 0], [0, 0, 0], [0.05, 0, 0], [0.05, 0, 0]], float)
    assert metrics.slip_events(t, p, np.ones(5, int), threshold=0.0045, window=0.1) == 0


# --------------------------------------------------------------------------- hold_time
def test_hold_time_constructed_drop():
    # released at 0.5 s, held until 1.0 s, then free fall z = z0 - g s^2 / 2 (s = t - 1).
    # First sample beyond 15 mm: g s^2 / 2 > 0.015 -> s > 0.0553 -> s = 0.06 (t = 1.06) -> 0.56 s.
    dt = 0.01
    t = np.arange(201) * dt
    z = np.where(t > 1.0, 0.1 - 0.5 * G * np.clip(t - 1.0, 0, None) ** 2, 0.1)
    pos = np.column_stack([np.zeros_like(t), np.zeros_like(t), z])
    assert metrics.hold_time(t, pos, t_release=0.5, max_slip=0.015) == pytest.approx(0.56, abs=1e-9)


def test_hold_time_never_drops_and_release_after_end():
    t = np.linspace(0.0, 2.0, 21)
    pos = np.zeros((21, 3))
    assert metrics.hold_time(t, pos, t_release=0.5, max_slip=0.01) == pytest.approx(1.5)
    assert metrics.hold_time(t, pos, t_release=3.0, max_slip=0.01) == 0.0


# --------------------------------------------------------------------------- tracking_rms
def test_tracking_rms_closed_form():
    # joint 0: error A sin(w t) over 3 full periods (uniform samples, endpoint excluded):
    # mean sin^2 = 1/2 -> RMS A / sqrt(2); joint 1: no error; joint 2: constant error c.
    A, c, n = 0.2, 0.05, 300
    t = np.arange(n) / n * 3.0
    q_des = np.zeros((n, 3))
    q = np.zeros((n, 3))
    q[:, 0] = A * np.sin(2 * np.pi * t)
    q[:, 2] = c
    assert metrics.tracking_rms(q, q_des, [True, False, False]) == pytest.approx(A / math.sqrt(2), rel=1e-12)
    assert metrics.tracking_rms(q, q_des, [True, True, False]) == pytest.approx(A / 2, rel=1e-12)
    assert metrics.tracking_rms(q, q_des, [False, False, True]) == pytest.approx(c, rel=1e-12)
    assert metrics.tracking_rms(q, q_des) == pytest.approx(math.sqrt((A**2 / 2 + c**2) / 3), rel=1e-12)
    assert metrics.tracking_rms(q, q_des, [False, False, False]) == 0.0


# --------------------------------------------------------------------------- smoothness, oscillation, chatter
def test_moving_average_keeps_a_constant_and_a_ramp():
    np.testing.assert_allclose(metrics.moving_average(np.full(20, 3.0), 5), 3.0)
    ramp = np.arange(20.0)
    np.testing.assert_allclose(metrics.moving_average(ramp, 5)[2:-2], ramp[2:-2])  # centred
    assert metrics.moving_average([], 5).size == 0


def test_velocity_reversals_counts_back_and_forth_not_stop_and_go():
    t = np.arange(0.0, 2.0, 0.01)
    assert metrics.velocity_reversals(t, 0.5 * t, 0.05) == 0  # steady opening
    stop_go = np.where(t < 1.0, 0.5 * t, 0.5 + 0.5 * np.clip(t - 1.5, 0, None))
    assert metrics.velocity_reversals(t, stop_go, 0.05) == 0  # a pause is not a reversal
    wobble = 0.5 * t + 0.02 * np.sin(2 * np.pi * 5 * t)  # 5 Hz wobble, peak speed 0.63 rad/s > 0.5
    assert metrics.velocity_reversals(t, wobble, 0.05) == pytest.approx(20, abs=2)  # two per period


def test_rms_jerk_of_a_cubic_and_of_a_line():
    t = np.arange(0.0, 1.0, 0.001)
    assert metrics.rms_jerk(t, 2.0 * t, smooth=1) == pytest.approx(0.0, abs=1e-6)
    assert metrics.rms_jerk(t, t**3, smooth=1) == pytest.approx(6.0, rel=1e-3)  # jerk 6 everywhere
    assert metrics.rms_jerk(t, t**3, smooth=5) == pytest.approx(6.0, rel=1e-2)


def test_high_frequency_rms_of_a_sine_on_a_trend():
    n = np.arange(2000)
    trend = 0.001 * n
    fast = 0.3 * np.sin(2 * np.pi * n / 10)  # period 10 samples, averaged out by a 50-sample window
    assert metrics.high_frequency_rms(trend, 50) < 2e-3  # only the ends of the window see the trend
    assert metrics.high_frequency_rms(trend + fast, 50) == pytest.approx(0.3 / math.sqrt(2), rel=0.05)
    assert metrics.high_frequency_rms([], 50) == 0.0


def test_short_breaks_counts_only_contacts_that_come_back_quickly():
    c = np.ones(100, bool)
    c[10:13] = False  # 3-sample break, re-forms: chatter
    c[50:90] = False  # 40-sample break: a lift-off, not chatter
    assert metrics.short_breaks(c, 20) == 1
    two = np.stack([c, np.ones(100, bool)], axis=1)
    two[30:32, 1] = False
    assert metrics.short_breaks(two, 20) == 2
    c[95:] = False  # a break that never re-forms
    assert metrics.short_breaks(c, 20) == 1


def test_fraction_in_contact_counts_samples_not_rows():
    t = np.arange(0.0, 1.0, 0.1)  # 10 samples
    rows = np.array([0.5, 0.5, 0.6, 0.7, 0.2])  # two rows at 0.5 count once; 0.2 is before the window
    assert metrics.fraction_in_contact(t, rows, 0.5) == pytest.approx(3 / 5)
    assert metrics.fraction_in_contact(t, [], 0.5) == 0.0
    assert metrics.fraction_in_contact(t, rows, 2.0) == 0.0  # empty window
