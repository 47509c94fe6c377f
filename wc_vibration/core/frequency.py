"""Frequency response, seat transmissibility, its peak, and modal analysis of the 8-DOF model."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize

from .errors import ModelError
from .model import SEGMENTS, ModelParameters, assemble

SEAT = SEGMENTS.index("seat")
FRAME = SEGMENTS.index("frame")


def _frequencies(freqs_hz: np.ndarray | float) -> np.ndarray:
    freqs = np.atleast_1d(np.asarray(freqs_hz, dtype=float))
    if freqs.ndim != 1:
        raise ModelError(f"frequencies must be a 1-D array, got shape {freqs.shape}")
    if not np.all(np.isfinite(freqs)) or np.any(freqs < 0):
        raise ModelError("frequencies must be finite and >= 0 Hz")
    return freqs


def base_frequency_response(
    mass: np.ndarray, damping: np.ndarray, stiffness: np.ndarray, freqs_hz: np.ndarray | float
) -> np.ndarray:
    """Complex displacement response of a base-excited system to a unit base displacement Z0.

    Solves ``(-w^2 M + j w C + K) Z = (K 1 + j w C 1) Z0`` vectorised over frequency; ``K 1`` and
    ``C 1`` are the springs and dampers to the base (Eq. 7 of the paper with symmetric matrices).

    Parameters
    ----------
    mass, damping, stiffness : ndarray, shape (m, m)
    freqs_hz : array_like, shape (nf,)

    Returns
    -------
    ndarray, complex, shape (nf, m)
        ``Z_i / Z0``, which is also the ratio of absolute accelerations.
    """
    freqs = _frequencies(freqs_hz)
    omega = 2.0 * np.pi * freqs
    ones = np.ones(mass.shape[0])
    impedance = (
        -(omega**2)[:, None, None] * mass
        + 1j * omega[:, None, None] * damping
        + stiffness
    )
    force = (stiffness @ ones)[None, :] + 1j * omega[:, None] * (damping @ ones)[None, :]
    return np.linalg.solve(impedance, force[..., None])[..., 0]


def frequency_response(params: ModelParameters, freqs_hz: np.ndarray | float) -> np.ndarray:
    """Complex response ``Z_i / Z0`` of the 8 :data:`SEGMENTS` to base displacement, shape (nf, 8)."""
    return base_frequency_response(*assemble(params), freqs_hz)


def seat_transmissibility(params: ModelParameters, freqs_hz: np.ndarray | float) -> np.ndarray:
    """``T_seat(f) = |Z4 / Z3|`` (Eq. 12), shape (nf,)."""
    response = frequency_response(params, freqs_hz)
    return np.abs(response[:, SEAT] / response[:, FRAME])


def frame_to_seat(params: ModelParameters, freqs_hz: np.ndarray | float) -> np.ndarray:
    """The model's complex seat-over-frame transfer ``Z4/Z3`` at ``freqs_hz`` (nf,), shape (nf,)."""
    z = frequency_response(params, freqs_hz)
    return z[:, SEAT] / z[:, FRAME]


@dataclass(frozen=True)
class Peak:
    """Resonance of T_seat: frequency (Hz) and peak transmissibility (-)."""

    f_res_hz: float
    t_peak: float


def find_peak(params: ModelParameters, fmin: float = 0.1, fmax: float = 20.0, df: float = 0.01) -> Peak:
    """Highest T_seat in [fmin, fmax], found on a grid of step ``df`` and refined below it.

    The grid maximum is refined by a bounded scalar search between its two neighbours
    (to ~1e-6 Hz), so the result does not depend on ``df`` as long as the grid resolves the peak.

    Raises
    ------
    ModelError
        If ``fmin >= fmax`` or ``df`` is not positive.
    """
    if not (np.isfinite(fmin) and np.isfinite(fmax) and 0.0 <= fmin < fmax):
        raise ModelError(f"need 0 <= fmin < fmax, got fmin={fmin:g} Hz, fmax={fmax:g} Hz")
    if not (np.isfinite(df) and 0.0 < df <= fmax - fmin):
        raise ModelError(f"df = {df:g} Hz must be > 0 and <= fmax - fmin")
    grid = np.linspace(fmin, fmax, int(round((fmax - fmin) / df)) + 1)
    values = seat_transmissibility(params, grid)
    i = int(np.argmax(values))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    result = scipy.optimize.minimize_scalar(
        lambda f: -seat_transmissibility(params, f)[0], bounds=(lo, hi), method="bounded",
        options={"xatol": 1e-7},
    )
    if -result.fun >= values[i]:
        return Peak(float(result.x), float(-result.fun))
    return Peak(float(grid[i]), float(values[i]))


@dataclass(frozen=True)
class UndampedMode:
    """An undamped natural mode: frequency (Hz) and shape (max |component| = 1) over :data:`SEGMENTS`."""

    frequency_hz: float
    shape: dict[str, float]


@dataclass(frozen=True)
class Pole:
    """A pole of the damped system (base fixed). A complex pair is listed once (positive imaginary part).

    ``frequency_hz`` is |lambda|/2pi, ``damping_ratio`` -Re(lambda)/|lambda|, ``damped_frequency_hz``
    |Im(lambda)|/2pi; a real pole is ``overdamped`` (damped frequency 0, ratio 1).
    """

    real: float
    imag: float
    frequency_hz: float
    damping_ratio: float
    damped_frequency_hz: float
    overdamped: bool


def undamped_modes(params: ModelParameters) -> list[UndampedMode]:
    """The 8 undamped natural modes (``K v = w^2 M v``), ascending in frequency."""
    mass, _, stiffness = assemble(params)
    eigenvalues, vectors = scipy.linalg.eigh(stiffness, mass)
    modes = []
    for value, vector in zip(eigenvalues, vectors.T):
        shape = vector / vector[np.argmax(np.abs(vector))]
        modes.append(UndampedMode(float(np.sqrt(value) / (2 * np.pi)), dict(zip(SEGMENTS, map(float, shape)))))
    return modes


def poles(params: ModelParameters) -> list[Pole]:
    """Every pole of the damped 8-DOF system (16 eigenvalues; complex pairs once), by |lambda|."""
    mass, damping, stiffness = assemble(params)
    n = len(SEGMENTS)
    minv = np.linalg.inv(mass)
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ stiffness, -minv @ damping]])
    eigenvalues = np.linalg.eigvals(a)
    scale = np.max(np.abs(eigenvalues))
    out = []
    for lam in sorted(eigenvalues, key=lambda v: (abs(v), v.imag)):
        is_real = abs(lam.imag) <= 1e-9 * scale
        if not is_real and lam.imag < 0:
            continue
        magnitude = abs(lam)
        out.append(
            Pole(
                real=float(lam.real),
                imag=0.0 if is_real else float(lam.imag),
                frequency_hz=float(magnitude / (2 * np.pi)),
                damping_ratio=float(-lam.real / magnitude),
                damped_frequency_hz=0.0 if is_real else float(abs(lam.imag) / (2 * np.pi)),
                overdamped=bool(is_real),
            )
        )
    return out
