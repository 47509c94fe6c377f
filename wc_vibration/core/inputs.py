"""What an excitation is and where it acts: input types, input points, the ``auto`` rule and Imu validity.

One home for rules that the offline commands (recordings, offline/analysis) and the live node both apply, so a
record gives the same figures read from a file and streamed into the node. numpy only.
"""

from __future__ import annotations

import numpy as np

from .statespace import POINTS as MODEL_POINTS

#: Input types: a sensor_msgs/Imu, a geometry_msgs/AccelStamped, a geometry_msgs/PointStamped (the road's
#: displacement), or (the node only) blocks of accelerations in a std_msgs/Float64MultiArray.
INPUT_TYPES = ("imu", "accel", "displacement", "accel_array")
#: Input types a bag topic is read as -> (message types it may come in, fields read: the three axes, the
#: integrator's input kind).
TOPIC_INPUTS = {
    "imu": (("sensor_msgs/msg/Imu",), ("linear_acceleration.x", "linear_acceleration.y", "linear_acceleration.z"),
            "acceleration"),
    "accel": (("geometry_msgs/msg/AccelStamped",), ("accel.linear.x", "accel.linear.y", "accel.linear.z"),
              "acceleration"),
    "displacement": (("geometry_msgs/msg/PointStamped",), ("point.z",), "displacement"),
}
#: Where the model may be driven: the tire contacts (``ground``) or the frame (``frame``: z3 prescribed), or
#: by the rule of :func:`auto_point` (``auto``).
AUTO = "auto"
POINTS = (AUTO, *MODEL_POINTS)
#: The frame_id that marks an excitation of the ground itself (the course bags' ground topics).
GROUND_FRAME_ID = "ground"
#: sensor_msgs/Imu's mark of a field the sensor does not give: covariance[0] = -1 (its message definition).
NOT_GIVEN = -1.0
#: A quaternion is an orientation when its norm is within this of 1 (a unit quaternion, REP 145).
UNIT_QUATERNION_TOLERANCE = 0.1


def kind_of(input_type: str) -> str:
    """The integrator's input kind of ``input_type``: ``displacement`` or ``acceleration``."""
    return "displacement" if input_type == "displacement" else "acceleration"


def auto_point(input_type: str, frame_id: str | None = None) -> tuple[str, str]:
    """Where an excitation acts when none is named, and why: (``ground`` | ``frame``, reason).

    A sensor on a chair measures its frame (or its seat); only a road profile, a course or a stream stamped in
    the ground's frame acts at the tire contacts. So a displacement and a record whose frame_id is ``ground``
    drive the ground; every other acceleration drives the frame. ``frame_id`` None: not known (the node decides
    at start-up, before any sample).
    """
    if input_type == "displacement":
        return "ground", "a displacement is the road under the tires"
    if frame_id == GROUND_FRAME_ID:
        return "ground", f"its samples are in frame {GROUND_FRAME_ID!r} (a course's ground excitation)"
    return "frame", "an acceleration: a sensor on the chair measures its frame (the seat base)"


def resolve_point(point: str | None, input_type: str, frame_id: str | None = None) -> tuple[str, str]:
    """``point`` as given (reason ``as given``), or :func:`auto_point` for ``auto`` / None; ValueError naming the
    valid points for another."""
    if point in (None, AUTO):
        return auto_point(input_type, frame_id)
    if point not in POINTS:
        raise ValueError(f"point {point!r} unknown; valid: {', '.join(POINTS)}")
    return point, "as given"


def has_orientation(covariance0: float, norm2: float) -> bool:
    """Whether one Imu message carries an orientation: its orientation_covariance[0] is not -1 and its quaternion
    (squared norm ``norm2``) is a unit one."""
    low, high = (1.0 - UNIT_QUATERNION_TOLERANCE) ** 2, (1.0 + UNIT_QUATERNION_TOLERANCE) ** 2
    return covariance0 != NOT_GIVEN and low < norm2 < high


def oriented(covariance0: np.ndarray, quaternions: np.ndarray) -> np.ndarray:
    """:func:`has_orientation` of many messages: covariance[0] (N,), quaternions (N, 4) -> (N,) bool."""
    norm2 = np.einsum("ij,ij->i", quaternions, quaternions)
    low, high = (1.0 - UNIT_QUATERNION_TOLERANCE) ** 2, (1.0 + UNIT_QUATERNION_TOLERANCE) ** 2
    return (covariance0 != NOT_GIVEN) & (norm2 > low) & (norm2 < high)


def up_of(qx: float, qy: float, qz: float, qw: float) -> tuple[float, float, float]:
    """The up direction in the sensor's axes of one orientation (x, y, z, w; rotating sensor axes into a z-up
    world, REP 145): the third row of R(q), normalised by the quaternion's norm. The scalar form of
    :func:`wc_vibration.core.gravity.up_from_quaternions`, for the node's per-sample path."""
    norm2 = qx * qx + qy * qy + qz * qz + qw * qw
    return (2 * (qx * qz - qw * qy) / norm2, 2 * (qy * qz + qw * qx) / norm2, 1 - 2 * (qx * qx + qy * qy) / norm2)
