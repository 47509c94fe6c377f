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
from .units import G

#: Cut-off of the tracking estimate [Hz]: 2nd order zero-phase passes 0.16 % of the motion at 0.5 Hz (the
#: lowest frequency ISO 2631-1 weights) into the gravity estimate, and follows tilts that take over ~5 s.
CUTOFF_HZ = 0.1
#: Rate [Hz] the readings are averaged down to before the zero-phase low pass (far above CUTOFF_HZ; keeps an
#: hour at 1 kHz cheap).
DECIMATED_HZ = 10.0
#: Up directions that stay within this angle [deg] of their mean over the whole record are one fixed mount:
#: one rotation for the record (the vibration loses 1 - cos 0.25 deg = 1e-5, an axis takes 0.4 % of another's);
#: a ramp or a chair that tilts more is followed block by block.
FIXED_MOUNT_DEG = 0.25
#: A forward axis closer than this to the vertical leaves no horizontal direction to call forward [deg].
MIN_FORWARD_ANGLE_DEG = 10.0
AXIS_VECTORS = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


def forward_vector(axis: str) -> np.ndarray:
    """The sensor axis ``x``, ``y``, ``z`` or its negative (``-x``...) as a unit vector (3,)."""
    sign, name = (-1.0, axis[1:]) if axis.startswith("-") else (1.0, axis.lstrip("+"))
    if name not in AXIS_VECTORS:
        raise InputError(f"forward axis {axis!r} unknown; valid: x, y, z, -x, -y, -z")
    return sign * np.array(AXIS_VECTORS[name])


def _blocks(n: int, rate_hz: float) -> int:
    """Samples per block of the decimated estimate (:data:`DECIMATED_HZ`)."""
    return max(int(rate_hz // DECIMATED_HZ), 1)


def _smooth(values: np.ndarray, rate_hz: float, cutoff_hz: float) -> tuple[np.ndarray, int] | None:
    """Block means of ``values`` (N, k) low-passed zero-phase at the decimated rate: (M, k) and the block
    length, or None for a record of under 8 blocks."""
    n = values.shape[0]
    block = _blocks(n, rate_hz)
    m = n // block
    if m < 8:
        return None
    if values.flags.c_contiguous:  # (M, block, k) is a view of the rows: no copy
        means = values[:m * block].reshape(m, block, -1).mean(axis=1)
    else:  # column by column: each a contiguous run
        means = np.column_stack([values[:m * block, j].reshape(m, block).mean(axis=1)
                                 for j in range(values.shape[1])])
    fs = rate_hz / block
    sos = scipy.signal.butter(2, min(cutoff_hz, 0.4 * fs), fs=fs, output="sos")
    return scipy.signal.sosfiltfilt(sos, means, axis=0, padtype="even",
                                    padlen=min(3 * int(fs / cutoff_hz), m - 1)), block


def low_pass(values: np.ndarray, rate_hz: float, cutoff_hz: float = CUTOFF_HZ) -> np.ndarray:
    """Zero-phase 2nd-order low pass of ``values`` (N, k) sampled at ``rate_hz``: block means down to
    :data:`DECIMATED_HZ`, filtered forwards and backwards there, and linearly interpolated back."""
    smooth = _smooth(values, rate_hz, cutoff_hz)
    if smooth is None:  # a record of under a second: its mean is the best estimate there is
        return np.broadcast_to(values.mean(axis=0), values.shape).copy()
    return _expand(*smooth, values.shape[0])


def _expand(coarse: np.ndarray, block: int, n: int) -> np.ndarray:
    """The block estimates ``coarse`` (M, k) as N samples (N, k), linear through the block centres."""
    m = coarse.shape[0]
    # linear through the block centres with each block's central-difference slope (steps between blocks are
    # second-order small for a 0.1 Hz estimate sampled at 10 Hz); the tail past the last whole block extends it
    padded = np.vstack([2 * coarse[:1] - coarse[1:2], coarse, 2 * coarse[-1:] - coarse[-2:-1]])
    slope = (padded[2:] - padded[:-2]) / (2.0 * block)
    offsets = np.arange(block, dtype=np.float64) - (block - 1) / 2.0
    out = np.empty((n, coarse.shape[1]), order="F")
    for j in range(coarse.shape[1]):  # column by column: contiguous runs, no (M, block, k) temporaries
        column = out[:m * block, j].reshape(m, block)
        np.multiply(slope[:, j][:, None], offsets[None, :], out=column)
        column += coarse[:, j][:, None]
    if m * block < n:
        tail = np.arange(m * block, n, dtype=np.float64) - (m - 0.5) * block + 0.5
        out[m * block:] = coarse[-1] + slope[-1] * tail[:, None]
    return out


#: Rows per pass of :func:`_rotate`: each pass's columns stay in the cache, so a record is read once and written
#: once instead of once per multiply and add (measured on an hour at 1 kHz: 0.10 s -> 0.03 s).
CHUNK_ROWS = 16_384


def _slopes(coarse: np.ndarray, block: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-block central-difference slopes (M, k) of the block estimates ``coarse`` (M, k) and the offsets of a
    block's samples from its centre (block,): see :func:`_expand`."""
    m = coarse.shape[0]
    padded = np.vstack([2 * coarse[:1] - coarse[1:2], coarse, 2 * coarse[-1:] - coarse[-2:-1]]) if m > 1 else \
        np.vstack([coarse] * 3)
    return (padded[2:] - padded[:-2]) / (2.0 * block), np.arange(block, dtype=np.float64) - (block - 1) / 2.0


def _rotate(a: np.ndarray, frame: np.ndarray, coarse: np.ndarray | None = None, block: int = 1,
            out: np.ndarray | None = None) -> np.ndarray:
    """``a`` (N, 3) in the axes of ``frame`` (3 axes, 3 components), column-major (N, 3), less the expanded
    block estimates ``coarse`` (M, 3) of the result when given (:func:`_expand`); into ``out`` when given
    (``a`` itself may be it: a fresh (N, 3) costs more in page faults than the products). Done in passes of
    :data:`CHUNK_ROWS` rows, every step of a pass on cache-resident columns (numpy's matmul of the whole (N, 3)
    by the (3, 3) is several times slower here; per pass it is the fastest way; threads gain nothing)."""
    n = a.shape[0]
    out = np.empty((n, 3), order="F") if out is None else out
    whole = 0
    if coarse is not None:
        slope, offsets = _slopes(coarse, block)
        whole = min(coarse.shape[0] * block, n)
    step = max(CHUNK_ROWS // block, 1) * block  # whole blocks per pass
    term = np.empty((step // block, block))
    components = np.asfortranarray(frame.T)
    for lo in range(0, n, step):
        hi = min(lo + step, n)
        np.matmul(a[lo:hi], components, out=out[lo:hi])  # (rows, 3) by (3, 3): one BLAS call per pass
        blocks = (min(hi, whole) - lo) // block if lo < whole else 0
        b0 = lo // block
        for j in range(3 if blocks else 0):
            view = out[lo:lo + blocks * block, j].reshape(blocks, block)
            view -= coarse[b0:b0 + blocks, j][:, None]
            t = term[:blocks]
            np.multiply(slope[b0:b0 + blocks, j][:, None], offsets[None, :], out=t)
            view -= t
    if coarse is not None and whole < n:  # past the last whole block: the last block's line, extended
        m = coarse.shape[0]
        tail = np.arange(whole, n, dtype=np.float64) - (m - 0.5) * block + 0.5
        out[whole:] -= coarse[-1] + slope[-1] * tail[:, None]
    return out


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


#: With no forward axis named, the sensor's x is taken unless another axis is this much nearer the
#: horizontal [deg]: x is where makers and users mark forward; a phone standing on its end is not left with it.
AUTO_FORWARD_MARGIN_DEG = 15.0
_NEXT_AXIS = {"x": "y", "y": "z", "z": "x"}


def auto_forward(up: np.ndarray) -> tuple[str, str]:
    """The sensor axis to call forward when none is named, and why, from a mean up direction ``up`` (3,).

    The axis most perpendicular to gravity, x preferred unless another is :data:`AUTO_FORWARD_MARGIN_DEG`
    nearer the horizontal; always its positive direction (at the seat x and y share Wd and k, so neither the
    health assessment nor a_v depends on which horizontal axis is called forward)."""
    u = np.abs(np.asarray(up, dtype=float)) / float(np.linalg.norm(up))
    elevation = np.degrees(np.arcsin(np.clip(u, 0.0, 1.0)))  # each axis's angle above the horizontal
    best = int(np.argmin(elevation))
    axis = "x" if elevation[0] - elevation[best] <= AUTO_FORWARD_MARGIN_DEG else "xyz"[best]
    k = "xyz".index(axis)
    return axis, f"chosen: {elevation[k]:.0f} deg off the horizontal" + (
        f"; x is {elevation[0]:.0f} deg off it" if axis != "x" else "")


def sensor_axes(readings: np.ndarray, vertical: str = "z", forward: str | None = None) -> tuple[np.ndarray, str]:
    """Readings without gravity (N, 3) in the sensor's axes, turned into fore-aft, lateral, vertical taking the
    sensor axis ``vertical`` (``z``, ``-y``, ...) as up and ``forward`` (default: the next axis, x after z, y
    after x, z after y) as forward: (axes (N, 3), the forward axis)."""
    e = forward_vector(vertical)
    name = vertical.lstrip("+-")
    forward = forward or _NEXT_AXIS[name]
    if forward.lstrip("+-") == name:
        raise InputError(f"the forward axis {forward} is the vertical axis {vertical}: name another with --forward")
    frame = np.stack(basis(e[None, :], forward), axis=1)[0]  # (3 axes, 3 components)
    return np.asarray(readings, dtype=float) @ frame.T, forward


def align(readings: np.ndarray, rate_hz: float, forward: str = "x", up: np.ndarray | None = None,
          scale: float = 1.0, overwrite: bool = False) -> tuple[np.ndarray, np.ndarray]:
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
    scale : float
        Factor from the readings' unit to m/s^2 (9.80665 for g), applied with the rotation.
    overwrite : bool
        The readings may be overwritten by the result (a column-major float64 array the caller no longer
        needs): the alignment then allocates no (N, 3) of its own.

    Returns
    -------
    axes : ndarray, shape (N, 3)
        Fore-aft, lateral, vertical [m/s^2], gravity and sensor offsets removed.
    up : ndarray, shape (M, 3)
        The unit up direction used in each block of :data:`DECIMATED_HZ` (M = N / block), in the sensor's axes.
    """
    a = np.asarray(readings, dtype=float)
    if a.ndim != 2 or a.shape[1] != 3:
        raise InputError(f"tri-axial readings must have shape (N, 3), got {a.shape}")
    n = a.shape[0]
    smooth = _smooth(a if up is None else up, rate_hz, CUTOFF_HZ)
    if smooth is None:
        coarse, block = (a if up is None else up).mean(axis=0, keepdims=True), n
    else:
        coarse, block = smooth
    if up is None and np.any(scale * np.linalg.norm(coarse, axis=1) < 0.1 * G):
        raise InputError("the readings carry no gravity (a low-passed magnitude under 0.1 g): they are "
                         "linear acceleration already; read them without gravity alignment")
    f, lat, u = basis(coarse, forward)
    mean_up = u.mean(axis=0) / np.linalg.norm(u.mean(axis=0))
    spread = float(np.degrees(np.arccos(np.clip((u @ mean_up).min(), -1.0, 1.0))))
    if spread <= FIXED_MOUNT_DEG:  # one frame for the whole record: one matrix product
        frame = scale * np.stack(basis(mean_up[None, :], forward), axis=1)[0]  # (3 axes, 3 components)
        if up is None and smooth is not None:  # the low pass is linear: rotate the block estimates instead
            reuse = overwrite and a is readings and a.flags.f_contiguous
            return _rotate(a, frame, coarse @ frame.T, block, out=a if reuse else None), u
        rotated = _rotate(a, frame)
        rotated -= low_pass(rotated, rate_hz)
        return rotated, u
    # The up direction moves (a ramp): the basis is built per block of the decimated estimate (0.1 s) and held
    # over the block; a tilt changing by 10 deg over 20 s steps by 0.05 deg per block.
    frames = scale * np.stack([f, lat, u], axis=1)  # (M, 3 axes, 3 sensor components)
    m = frames.shape[0]
    rotated = np.empty((n, 3), order="F")  # column-major: each axis one contiguous run
    whole = min(m * block, n)
    term = np.empty((m, block))
    for j in range(3):  # per axis: the sum of three components, each times its block's coefficient
        out = rotated[:whole, j].reshape(m, block)
        np.multiply(a[:whole, 0].reshape(m, block), frames[:, j, 0][:, None], out=out)
        for k in (1, 2):
            np.multiply(a[:whole, k].reshape(m, block), frames[:, j, k][:, None], out=term)
            out += term
    if whole < n:
        rotated[whole:] = a[whole:] @ frames[-1].T
    rotated -= low_pass(rotated, rate_hz)
    return rotated, u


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

    def axes(self, t_ns: int, ax: float, ay: float, az: float,
             forward: tuple[float, float, float] = (1.0, 0.0, 0.0)) -> tuple[float, float, float]:
        """Fore-aft, lateral and vertical [m/s^2] of one reading: :meth:`vertical`, and the reading along the
        ``forward`` sensor axis made horizontal and along up x forward (right-handed, REP 103)."""
        z = self.vertical(t_ns, ax, ay, az)
        g = self.g
        norm = math.sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2])
        if norm == 0.0:
            return 0.0, 0.0, z
        return (*horizontal(ax, ay, az, g[0] / norm, g[1] / norm, g[2] / norm, forward), z)


def horizontal(ax: float, ay: float, az: float, ux: float, uy: float, uz: float,
               forward: tuple[float, float, float]) -> tuple[float, float]:
    """The reading (ax, ay, az) along the fore-aft and lateral directions of up (ux, uy, uz) and a forward
    sensor axis (a unit vector); (0, 0) when forward is vertical."""
    ex_, ey_, ez_ = forward
    dot = ex_ * ux + ey_ * uy + ez_ * uz
    fx, fy, fz = ex_ - dot * ux, ey_ - dot * uy, ez_ - dot * uz
    n = math.sqrt(fx * fx + fy * fy + fz * fz)
    if n < 1e-9:
        return 0.0, 0.0
    fx, fy, fz = fx / n, fy / n, fz / n
    lx, ly, lz = uy * fz - uz * fy, uz * fx - ux * fz, ux * fy - uy * fx  # up x forward: lateral (left)
    return ax * fx + ay * fy + az * fz, ax * lx + ay * ly + az * lz
