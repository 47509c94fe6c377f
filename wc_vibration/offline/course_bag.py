"""Writing a generated course into a rosbag2 bag (``wc-vibration profile``).

Topics (header stamps equal bag times):

- ``/wrc/ground_accel`` geometry_msgs/AccelStamped, ``accel.linear.z`` = base acceleration [m/s^2]
- ``/wrc/ground_displacement`` geometry_msgs/PointStamped, ``point.z`` = base displacement [m]
- ``/wrc/frame_imu`` sensor_msgs/Imu: what an IMU bolted to the frame would record: the model's frame
  acceleration (default cushion, ground input) plus +g on z, plus white noise of ``IMU_NOISE_STD`` and a
  constant bias of ``IMU_BIAS`` (a MEMS accelerometer of ~120 ug/sqrt(Hz) over a 500 Hz band gives
  ~0.026 m/s^2 r.m.s.; a 5 mg zero-g offset is typical); x and y carry the same noise only (the model is
  vertical). Orientation and angular velocity are marked
  absent (covariance[0] = -1); the linear-acceleration covariance diagonal is the noise variance.
- ``/wrc/seat_imu`` sensor_msgs/Imu: a seat-pad accelerometer between cushion and occupant (ISO 10326-1):
  the model's seat acceleration plus +g, its own white noise of ``IMU_NOISE_STD`` and a bias of
  ``SEAT_IMU_BIAS``. With ``/wrc/frame_imu`` it is the pair ``wc-vibration calibrate`` measures T_seat from.
- ``/wrc/segment`` std_msgs/String at the start of each course segment (its name); recorded as reliable
  transient-local, so a replayer delivers the current segment to late subscribers.

The course file's text and the seed are stored in the bag's metadata (``custom_data``:
``wc_vibration.course``, ``wc_vibration.seed``, ``wc_vibration.imu``).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..bags.cdr import StampedEncoder
from ..bags.io import BagWriter, qos_profile
from ..core import cushions
from ..core.profiles import Profile
from ..core.statespace import model_statespace
from ..core.stepper import StreamingIntegrator

from ..core.units import G
IMU_NOISE_STD = 0.026  # m/s^2
IMU_BIAS = 0.049  # m/s^2 (5 mg)
SEAT_IMU_BIAS = -0.029  # m/s^2 (-3 mg): another sensor, another offset
START_NS = 1_700_000_000 * 1_000_000_000  # bag start: a fixed instant, so a seed gives the same bag
TOPICS = {
    "/wrc/ground_accel": "geometry_msgs/msg/AccelStamped",
    "/wrc/ground_displacement": "geometry_msgs/msg/PointStamped",
    "/wrc/frame_imu": "sensor_msgs/msg/Imu",
    "/wrc/seat_imu": "sensor_msgs/msg/Imu",
    "/wrc/segment": "std_msgs/msg/String",
}


def imu_readings(profile: Profile, cushion: str | cushions.Cushion | None = None,
                 body: dict[str, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """What a frame IMU and a seat-pad IMU read along z [m/s^2], each shape (N,): the model's frame and seat
    accelerations (``cushion``, default the config default; ``body``: Table 1 values of the occupant, default
    the paper's; ground input) + g + each sensor's noise and bias.
    (:func:`horizontal_noise` gives their x and y: noise only, the model being vertical.)"""
    params = cushions.resolve(cushion or cushions.default_preset()).parameters(body)
    ss = model_statespace(params, "ground", "acceleration")
    dt_ns = int(round(1e9 / profile.course.rate_hz))
    rows = [ss.output_index("acceleration", "frame"), ss.output_index("acceleration", "seat")]
    out = StreamingIntegrator(ss, max_gap_s=1.0).step_block(START_NS, dt_ns, profile.a, np.array(rows))
    rng = np.random.default_rng(profile.course.seed + 1)
    frame = out[:, 0] + G + IMU_BIAS + rng.normal(0.0, IMU_NOISE_STD, out.shape[0])
    seat = out[:, 1] + G + SEAT_IMU_BIAS + rng.normal(0.0, IMU_NOISE_STD, out.shape[0])
    return frame, seat


def horizontal_noise(profile: Profile) -> tuple[np.ndarray, np.ndarray]:
    """The x and y readings [m/s^2] of the frame and the seat-pad IMU, each shape (N, 2): white noise of
    ``IMU_NOISE_STD`` (a tri-axial sensor's own noise on the axes the vertical model does not move), drawn
    after :func:`imu_readings`' z noise from a generator of its own."""
    rng = np.random.default_rng(profile.course.seed + 2)
    n = profile.t.size
    return rng.normal(0.0, IMU_NOISE_STD, (n, 2)), rng.normal(0.0, IMU_NOISE_STD, (n, 2))


def frame_imu(profile: Profile, cushion: str | cushions.Cushion | None = None) -> np.ndarray:
    """What a frame IMU reads along z [m/s^2], shape (N,) (see :func:`imu_readings`)."""
    return imu_readings(profile, cushion)[0]


def stamps_ns(profile: Profile) -> np.ndarray:
    """Bag times of the samples [ns], int64 (N,)."""
    dt_ns = int(round(1e9 / profile.course.rate_hz))
    return START_NS + dt_ns * np.arange(profile.t.size, dtype=np.int64)


def write_profile_bag(profile: Profile, out: str | Path, storage: str = "mcap", course_text: str = "",
                      cushion: str | cushions.Cushion | None = None,
                      body: dict[str, float] | None = None) -> dict[str, int]:
    """Write ``profile`` as a bag at ``out`` (must not exist); returns message counts per topic."""
    from rosbags.typesys.stores.ros2_jazzy import std_msgs__msg__String as String

    stamps = stamps_ns(profile)
    cushion = cushions.resolve(cushion or cushions.default_preset())
    imu, seat_imu = imu_readings(profile, cushion, body)
    imu_xy, seat_xy = horizontal_noise(profile)
    writer = BagWriter(out, storage)
    try:
        sensor = qos_profile(reliable=False, depth=100)
        for topic, msgtype in TOPICS.items():
            writer.add(topic, msgtype, qos_profile(True, transient_local=True, depth=1)
                       if topic == "/wrc/segment" else sensor)
        writer.set_custom_data("wc_vibration.course", course_text)
        writer.set_custom_data("wc_vibration.seed", str(profile.course.seed))
        writer.set_custom_data("wc_vibration.imu", json.dumps({"noise_std_m_s2": IMU_NOISE_STD,
                                                               "bias_m_s2": IMU_BIAS, "gravity_m_s2": G,
                                                               "seat_bias_m_s2": SEAT_IMU_BIAS,
                                                               "cushion": cushion.name, "damping": cushion.damping,
                                                               "stiffness": cushion.stiffness, "mass": cushion.mass}))
        accel = StampedEncoder(TOPICS["/wrc/ground_accel"], "ground")
        disp = StampedEncoder(TOPICS["/wrc/ground_displacement"], "ground")
        covariances = {"orientation_covariance[0]": -1.0, "angular_velocity_covariance[0]": -1.0,
                       "linear_acceleration_covariance[0]": IMU_NOISE_STD ** 2,
                       "linear_acceleration_covariance[4]": IMU_NOISE_STD ** 2,
                       "linear_acceleration_covariance[8]": IMU_NOISE_STD ** 2}
        imu_enc = StampedEncoder(TOPICS["/wrc/frame_imu"], "frame_imu", covariances)
        seat_enc = StampedEncoder(TOPICS["/wrc/seat_imu"], "seat_imu", covariances)
        segments = [(name, int(START_NS + round(t0 * 1e9))) for name, t0 in profile.segment_starts]
        marks = [(t, writer.serialize(String(data=name), TOPICS["/wrc/segment"])) for name, t in segments]
        for t, raw in marks:
            writer.write("/wrc/segment", [t], [raw])
        window = 200_000  # samples per block: bounded memory, chunks of every topic close together in time
        for lo in range(0, stamps.size, window):
            hi = min(lo + window, stamps.size)
            s = stamps[lo:hi]
            for topic, enc, values in (("/wrc/ground_accel", accel, {"accel.linear.z": profile.a[lo:hi]}),
                                       ("/wrc/ground_displacement", disp, {"point.z": profile.z[lo:hi]}),
                                       ("/wrc/frame_imu", imu_enc, {"linear_acceleration.x": imu_xy[lo:hi, 0],
                                                                    "linear_acceleration.y": imu_xy[lo:hi, 1],
                                                                    "linear_acceleration.z": imu[lo:hi]}),
                                       ("/wrc/seat_imu", seat_enc, {"linear_acceleration.x": seat_xy[lo:hi, 0],
                                                                    "linear_acceleration.y": seat_xy[lo:hi, 1],
                                                                    "linear_acceleration.z": seat_imu[lo:hi]})):
                writer.write_block(topic, s, enc.encode_block(s, values))
        writer.close()
    except BaseException:
        writer.abort()
        raise
    return {"/wrc/ground_accel": int(stamps.size), "/wrc/ground_displacement": int(stamps.size),
            "/wrc/frame_imu": int(stamps.size), "/wrc/seat_imu": int(stamps.size), "/wrc/segment": len(segments)}
