"""core/gravity.py: the up direction from the readings (a tilted sensor, a ramp) or from the IMU's orientation,
the basicentric axes, the chunked rotation, and the live tracker."""

from __future__ import annotations

import math

import numpy as np
import pytest

from harness.instruments import broadband
from wc_vibration.core import exposure as ex
from wc_vibration.core import gravity as grav
from wc_vibration.core.units import G
from wc_vibration.offline.course_files import rotation


def figures(values: np.ndarray, fs: float) -> tuple[float, float]:
    e = ex.exposure(values, fs, "wk")
    return e.a_w, e.vdv


def test_the_chunked_rotation_is_the_rotation_less_the_expanded_gravity_estimate():
    """gravity._rotate works in passes of CHUNK_ROWS rows: over many passes and a tail past the last whole
    block, it equals the plain product less the block estimates expanded by gravity._expand."""
    rng = np.random.default_rng(12)
    block = 100
    n = 7 * grav.CHUNK_ROWS + 4321  # not a whole number of blocks
    a = np.asfortranarray(rng.normal(size=(n, 3)) + [0.5, -0.3, 9.8])
    frame = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    coarse = rng.normal(size=(n // block, 3))
    expected = a @ frame.T - grav._expand(coarse, block, n)
    np.testing.assert_allclose(grav._rotate(a, frame, coarse, block), expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(grav._rotate(a, frame), a @ frame.T, rtol=0, atol=1e-12)


@pytest.mark.parametrize("angles", [(0.0, 0.0, 0.0), (20.0, 0.0, 0.0), (-8.0, 30.0, 45.0), (15.0, -25.0, 170.0)])
def test_a_tilted_sensor_gives_back_the_vertical_record(angles):
    """A known vertical excitation, seen by a sensor rotated by known angles with gravity, comes back as the
    same vertical record (a_w within 1 %; here much closer)."""
    fs = 500.0
    t = np.arange(int(90 * fs)) / fs
    vertical = broadband(t)
    chair = np.column_stack([0.05 * broadband(t, seed=8), 0.05 * broadband(t, seed=9), G + vertical])
    sensor = chair @ rotation(angles)
    axes, up = grav.align(sensor, fs, forward="x")
    expected = figures(vertical, fs)
    assert figures(axes[:, 2], fs)[0] == pytest.approx(expected[0], rel=1e-3)
    assert grav.tilt_deg(up) == pytest.approx(math.degrees(math.acos(rotation(angles)[2, 2])), abs=0.2)


def test_the_imus_orientation_gives_the_same_vertical_as_the_estimate():
    fs = 400.0
    t = np.arange(int(60 * fs)) / fs
    vertical = broadband(t)
    angles = (12.0, -18.0, 30.0)
    r = rotation(angles)
    sensor = np.column_stack([np.zeros_like(t), np.zeros_like(t), G + vertical]) @ r
    from scipy.spatial.transform import Rotation

    q = np.tile(Rotation.from_matrix(r).as_quat(), (t.size, 1))  # sensor -> chair (world), (x, y, z, w)
    from_q, up_q = grav.align(sensor, fs, up=grav.up_from_quaternions(q))
    estimated, up_e = grav.align(sensor, fs)
    np.testing.assert_allclose(up_q[0], up_e[len(up_e) // 2], atol=1e-3)
    assert figures(from_q[:, 2], fs)[0] == pytest.approx(figures(estimated[:, 2], fs)[0], rel=1e-4)


def test_a_ramp_is_tracked():
    """The chair pitches from 0 to 10 deg over 20 s (a ramp): the vertical stays the vertical."""
    fs = 500.0
    t = np.arange(int(80 * fs)) / fs
    vertical = broadband(t)
    pitch = np.radians(np.clip((t - 30.0) / 20.0, 0, 1) * 10.0)
    chair = np.column_stack([np.zeros_like(t), np.zeros_like(t), G + vertical])
    sensor = np.column_stack([chair[:, 0] * np.cos(pitch) - chair[:, 2] * np.sin(pitch), chair[:, 1],
                              chair[:, 0] * np.sin(pitch) + chair[:, 2] * np.cos(pitch)])
    axes, _ = grav.align(sensor, fs)
    assert figures(axes[:, 2], fs)[0] == pytest.approx(figures(vertical, fs)[0], rel=0.005)
    assert np.max(np.abs(axes[:, 2] - vertical)[5000:-5000]) < 0.05  # no offset during the ramp


def test_forward_axis_and_the_live_tracker():
    with pytest.raises(Exception, match="within .* deg of the vertical"):
        grav.align(np.tile([0.0, 0.0, G], (1000, 1)) + 1e-3 * np.arange(1000)[:, None] % 1, 100.0, forward="z")
    fs = 500.0
    t = np.arange(int(60 * fs)) / fs
    vertical = broadband(t)
    sensor = np.column_stack([np.zeros_like(t), np.zeros_like(t), G + vertical]) @ rotation((20.0, 0.0, 0.0))
    tracker = grav.TrackingGravity()
    live = np.array([tracker.vertical(int(ti * 1e9), *row) for ti, row in zip(t, sensor)])
    settled = t > 20.0
    assert figures(live[settled], fs)[0] == pytest.approx(figures(vertical[settled], fs)[0], rel=0.01)
