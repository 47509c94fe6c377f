"""Gravity and tilt of a tri-axial accelerometer: the vertical, fore-aft and lateral axes of its readings.

An accelerometer reads specific force: at rest +g along the up direction, in its own axes, however it is
mounted. A wheelchair frame sensor is bolted at an angle, a seat pad lies on a sloping cushion, a phone is
strapped where it fits, and the chair itself tilts on a ramp. The standard's basicentric axes (ISO 2631-1:
x fore-aft, y lateral, z vertical) are found here from the readings themselves:

- the up direction u (unit vector in the sensor's axes) is the readings' low-passed direction, a slowly
  tracking estimate (zero-phase, :data:`CUTOFF_HZ`): a mount at 30 deg or a ramp taken over seconds is
  followed, the vibration (ISO 2631-1 weights from 0.5 Hz) is not. An IMU that reports its orientation gives
  u directly (:func:`up_from_quaternions`);
- fore-aft is the sensor axis named forward (``x`` by default; ``-y`` etc. allowed) with its vertical part
  taken out; lateral completes the right-handed set (x forward, y left, z up: REP 103);
- the readings projected on (fore-aft, lateral, up) less their own low-passed values are the three axes
  without gravity (the sensors' offsets go with it).

Offline the estimate is zero-phase over the whole record; the live node (:class:`TrackingGravity`) tracks it
causally with a one-pole filter of the same cut-off. numpy/scipy only.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.signal

from .errors import InputError

#: Cut-off of the tracking estimate [Hz]: 2nd order zero-phase passes 0.16 % of the motion at 0.5 Hz (the
#: lowest frequency ISO 2631-1 weights) into the gravity estimate, and follows tilts that take over ~5 s.
CUTOFF_HZ = 0.1
#: Rate [Hz] the readings are averaged down to before the zero-phase low pass (far above CUTOFF_HZ; keeps an
#: hour at 1 kHz cheap).
DECIMATED_HZ = 10.0
#: A forward axis closer than this to the vertical leaves no horizontal direction to call forward [deg].
MIN_FORWARD_ANGLE_DEG = 10.0
AXIS_VECTORS = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


def forward_vector(axis: str) -> np.ndarray:
    """The sensor axis ``x``, ``y``, ``z`` or its negative (``-x``...) as a unit vector (3,)."""
    sign, name = (-1.0, axis[1:]) if axis.startswith("-") else (1.0, axis.lstrip("+"))
    if name not in AXIS_VECTORS:
        raise InputError(f"forward axis {axis!r} unknown; valid: x, y, z, -x, -y, -z")
    return sign * np.array(AXIS_VECTORS[name])


def low_pass(values: np.ndarray, rate_hz: float, cutoff_hz: float = CUTOFF_HZ) -> np.ndarray:
    """Zero-phase 2nd-order low pass of ``values`` (N, k) sampled at ``rate_hz``: block means down to
    :data:`DECIMATED_HZ`, filtered forwards and backwards there, and linearly interpolated back."""
    n = values.shape[0]
    block = max(int(rate_hz // DECIMATED_HZ), 1)
    m = n // block
    if m < 8:  # a record of under a second: its mean is the best estimate there is
        return np.broadcast_to(values.mean(axis=0), values.shape).copy()
    means = values[:m * block].reshape(m, block, -1).mean(axis=1)
    fs = rate_hz / block
    sos = scipy.signal.butter(2, min(cutoff_hz, 0.4 * fs), fs=fs, output="sos")
    smooth = scipy.signal.sosfiltfilt(sos, means, axis=0, padtype="even", padlen=min(3 * int(fs / cutoff_hz), m - 1))
    centres = (np.arange(m) + 0.5) * block - 0.5
    idx = np.arange(n, dtype=np.float64)
    return np.column_stack([np.interp(idx, centres, smooth[:, j]) for j in range(values.shape[1])])


def up_from_quaternions(q: np.ndarray) -> np.ndarray:
    """The up direction in the sensor's axes (N, 3) from orientation quaternions ``q`` (N, 4) as (x, y, z, w),
    each rotating sensor axes into a z-up world frame (sensor_msgs/Imu, REP 145): the third row of R(q)."""
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    x, y, z, w = q.T
    return np.column_stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)])


def basis(up: np.ndarray, forward: str = "x") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit fore-aft, lateral and up vectors (each (N, 3)) in the sensor's axes from up directions ``up``."""
    u = up / np.linalg.norm(up, axis=1, keepdims=True)
    e = forward_vector(forward)
    f = e - (u @ e)[:, None] * u
    norm = np.linalg.norm(f, axis=1)
    if np.any(norm < math.sin(math.radians(MIN_FORWARD_ANGLE_DEG))):
        worst = math.degrees(math.asin(min(float(norm.min()), 1.0)))
        raise InputError(f"the forward axis {forward} is within {worst:.1f} deg of the vertical: name a horizontal "
                         "sensor axis with --forward")
    f /= norm[:, None]
    return f, np.cross(u, f), u


def align(readings: np.ndarray, rate_hz: float, forward: str = "x",
          up: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Basicentric axes without gravity from tri-axial readings.

    Parameters
    ----------
    readings : ndarray, shape (N, 3)
        Specific force in the sensor's x, y, z [m/s^2] (gravity included).
    rate_hz : float
        Sampling rate [Hz].
    forward : str
        The sensor axis closest to the chair's forward direction (``x``, ``-y``, ...).
    up : ndarray, shape (N, 3), optional
        Known up directions (from an IMU's orientation); default: estimated from the readings.

    Returns
    -------
    axes : ndarray, shape (N, 3)
        Fore-aft, lateral, vertical [m/s^2], gravity and sensor offsets removed.
    up : ndarray, shape (N, 3)
        The unit up direction used, in the sensor's axes.
    """
    a = np.asarray(readings, dtype=float)
    if a.ndim != 2 or a.shape[1] != 3:
        raise InputError(f"tri-axial readings must have shape (N, 3), got {a.shape}")
    if up is None:
        up = low_pass(a, rate_hz)
        if np.any(np.linalg.norm(up, axis=1) < 0.1 * 9.80665):
            raise InputError("the readings carry no gravity (a low-passed magnitude under 0.1 g): they are "
                             "linear acceleration already; read them without gravity alignment")
    f, lat, u = basis(up, forward)
    rotated = np.column_stack([np.einsum("ij,ij->i", a, f), np.einsum("ij,ij->i", a, lat),
                               np.einsum("ij,ij->i", a, u)])
    return rotated - low_pass(rotated, rate_hz), u


def tilt_deg(up: np.ndarray) -> float:
    """Mean angle [deg] between the sensor's z axis and the up direction ``up`` (N, 3)."""
    u = np.mean(up, axis=0)
    return float(np.degrees(np.arccos(np.clip(u[2] / np.linalg.norm(u), -1.0, 1.0))))


class TrackingGravity:
    """The live counterpart of :func:`align` for one sample at a time: a one-pole low pass of the readings
    with time constant 1 / (2 pi cutoff) gives the up direction; the vertical is the reading along it less
    the filtered magnitude.

    Parameters
    ----------
    cutoff_hz : float
        Cut-off of the tracking estimate [Hz].
    """

    def __init__(self, cutoff_hz: float = CUTOFF_HZ) -> None:
        self.tau_s = 1.0 / (2.0 * math.pi * cutoff_hz)
        self.reset()

    def reset(self) -> None:
        self.g: list[float] | None = None
        self.last_ns: int | None = None

    def vertical(self, t_ns: int, ax: float, ay: float, az: float) -> float:
        """The vertical acceleration [m/s^2] of one reading (x, y, z [m/s^2]) at ``t_ns``."""
        g = self.g
        if g is None:
            self.g, self.last_ns = [ax, ay, az], t_ns
            return 0.0
        dt = (t_ns - self.last_ns) * 1e-9 if self.last_ns is not None else 0.0
        self.last_ns = t_ns
        alpha = 1.0 - math.exp(-dt / self.tau_s) if dt > 0 else 0.0
        g[0] += alpha * (ax - g[0])
        g[1] += alpha * (ay - g[1])
        g[2] += alpha * (az - g[2])
        norm = math.sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2])
        if norm == 0.0:
            return 0.0
        return (ax * g[0] + ay * g[1] + az * g[2]) / norm - norm
