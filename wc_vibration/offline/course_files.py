"""A generated ride written as instruments write it (``wc-vibration profile --export logger|phone FILE``).

Both files hold the ride of the course bag (:mod:`.course_bag`) with the same seed: the
frame (seat-base) and seat-pad readings, gravity included, seen by sensors mounted at an angle.

- ``logger``: a data logger's CSV with a frame and a seat-pad tri-axial accelerometer on one clock:
  ``Timestamp (ms)`` since the Unix epoch at the course rate, then ``Frame X (g)`` ... ``Seat Z (g)``. Each
  sensor's readings are the bag IMU's (x, y noise; z the model's acceleration + g + bias + noise) turned into
  its own axes: the frame sensor pitched :data:`FRAME_TILT_DEG`, the seat pad on a sloping cushion
  :data:`SEAT_TILT_DEG`. Rotating back is exact, so every figure of this file equals the bag's to the
  precision of the digits written (1e-9 g).
- ``phone``: a phone strapped to the frame, exported as phone logging apps do (``time`` in ns since the epoch,
  ``seconds_elapsed``, then ``z,y,x`` in m/s^2 with gravity): its own ~200 Hz clock whose intervals vary
  uniformly by +-20 %, its accelerometer's anti-alias filter (4th-order Butterworth at 80 Hz), its own noise,
  and its axes: lying tilted :data:`PHONE_TILT_DEG` with its top (y) pointing forward (read it with
  ``--forward y``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import scipy.interpolate
import scipy.signal

from ..core.files import atomic_path
from ..core import cushions
from ..core.profiles import Profile
from ..recordings.text import write_table
from .course_bag import G, START_NS, horizontal_noise, imu_readings

#: (roll about x, pitch about y, yaw about z) [deg] of each sensor's axes against the chair's.
FRAME_TILT_DEG = (-4.0, 12.0, 0.0)
SEAT_TILT_DEG = (3.0, -7.0, 0.0)
PHONE_TILT_DEG = (18.0, -9.0, 90.0)
PHONE_RATE_HZ = 200.0
PHONE_JITTER = 0.20  # intervals uniformly within +-20 % of the nominal
PHONE_NOISE_STD = 0.02  # m/s^2 per axis (a phone accelerometer at 200 Hz)
PHONE_FILTER_HZ = 80.0
FORMATS = ("logger", "phone")


def rotation(roll_pitch_yaw_deg: tuple[float, float, float]) -> np.ndarray:
    """R (3, 3) turning a sensor's axes into the chair's: R = Rz(yaw) Ry(pitch) Rx(roll); a vector in the
    chair's axes v reads R^T v in the sensor's."""
    r, p, y = (math.radians(a) for a in roll_pitch_yaw_deg)
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def chair_readings(profile: Profile, cushion: str | cushions.Cushion | None = None,
                   body: dict[str, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The frame and the seat-pad IMU's readings in the chair's axes, each (N, 3) [m/s^2] (the bag's), with the
    occupant's Table 1 values ``body`` (default the paper's)."""
    frame_z, seat_z = imu_readings(profile, cushion, body)
    frame_xy, seat_xy = horizontal_noise(profile)
    return np.column_stack([frame_xy, frame_z]), np.column_stack([seat_xy, seat_z])


def write_logger(profile: Profile, path: str | Path, cushion: str | cushions.Cushion | None = None,
                 body: dict[str, float] | None = None) -> int:
    """The logger CSV of ``profile`` at ``path`` (must not exist); returns the number of rows."""
    frame, seat = chair_readings(profile, cushion, body)
    frame_s = frame @ rotation(FRAME_TILT_DEG)  # row vectors: (R^T v)^T = v^T R
    seat_s = seat @ rotation(SEAT_TILT_DEG)
    dt_ns = int(round(1e9 / profile.course.rate_hz))
    stamps_ns = START_NS + dt_ns * np.arange(profile.t.size, dtype=np.int64)
    whole_ms = dt_ns % 1_000_000 == 0
    times = stamps_ns // 1_000_000 if whole_ms else stamps_ns / 1e6
    header = ["Timestamp (ms)"] + [f"{s} {a} (g)" for s in ("Frame", "Seat") for a in "XYZ"]
    columns = [times] + [c / G for c in (*frame_s.T, *seat_s.T)]
    formats = ["%d" if whole_ms else "%.3f"] + ["%.9f"] * 6
    preamble = [f"# wc_vibration course {profile.course.name}, seed {profile.course.seed}: frame (seat base) and "
                "seat-pad tri-axial accelerometers, gravity included, mounted at an angle"]
    _write(path, header, columns, formats, preamble)
    return profile.t.size


def phone_clock(duration_s: float, seed: int) -> np.ndarray:
    """Sample times [s] of a phone's jittered ~:data:`PHONE_RATE_HZ` clock over ``duration_s``."""
    rng = np.random.default_rng(seed + 3)
    n = int(duration_s * PHONE_RATE_HZ * 1.3) + 2
    t = np.cumsum((1.0 + rng.uniform(-PHONE_JITTER, PHONE_JITTER, n)) / PHONE_RATE_HZ)
    return t[t <= duration_s]


def write_phone(profile: Profile, path: str | Path, cushion: str | cushions.Cushion | None = None,
                body: dict[str, float] | None = None) -> int:
    """The phone CSV of ``profile``'s frame at ``path`` (must not exist); returns the number of rows."""
    frame, _ = chair_readings(profile, cushion, body)
    fs = profile.course.rate_hz
    sos = scipy.signal.butter(4, PHONE_FILTER_HZ, fs=fs, output="sos")
    filtered = scipy.signal.sosfilt(sos, frame - frame[0], axis=0) + frame[0]  # started at rest: no step
    t = np.arange(frame.shape[0]) / fs
    at = phone_clock(float(t[-1]), profile.course.seed)
    values = scipy.interpolate.make_interp_spline(t, filtered, k=3, axis=0)(at)
    rng = np.random.default_rng(profile.course.seed + 4)
    phone = values @ rotation(PHONE_TILT_DEG) + rng.normal(0.0, PHONE_NOISE_STD, values.shape)
    stamps_ns = START_NS + np.round(at * 1e9).astype(np.int64)
    header = ["time", "seconds_elapsed", "z", "y", "x"]
    columns = [stamps_ns, at, phone[:, 2], phone[:, 1], phone[:, 0]]
    _write(path, header, columns, ["%d", "%.9f", "%.6f", "%.6f", "%.6f"], [])
    return at.size


def _write(path: str | Path, header: list[str], columns: list[np.ndarray], formats: list[str],
           preamble: list[str]) -> None:
    with atomic_path(Path(path)) as tmp, open(tmp, "w", encoding="utf-8", newline="") as stream:
        write_table(stream, header, columns, formats, preamble=preamble)


def write(kind: str, profile: Profile, path: str | Path, cushion: str | cushions.Cushion | None = None,
          body: dict[str, float] | None = None) -> int:
    """Write the ``kind`` (``logger`` or ``phone``) export of ``profile`` for an occupant of Table 1 values
    ``body`` (default the paper's); returns the number of rows."""
    return {"logger": write_logger, "phone": write_phone}[kind](profile, path, cushion, body)
