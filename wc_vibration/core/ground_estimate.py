"""The excitation at the tire contacts that a recorded frame motion implies, for the cushion it was recorded on.

The frame (15 kg) rides under 61 kg of occupant, so its motion depends on the cushion on it: driving every
cushion's model at the frame with one recorded frame motion is exact only for the cushion the ride was
recorded on (on the default ride: -4 % to +14 % of seat a_w for the others). Inverting the recorded-on model's
frame response ``H(f) = Z3/Z0`` (both tire contacts driven alike) gives the ground acceleration that produced
the recording; every cushion is then driven at the ground with it.

The response inverted is the one the package's integrator has at the record's rate: the exact first-order-hold
discretisation of the model (:mod:`~wc_vibration.core.stepper`), ``H_d(z) = C (zI - Phi)^-1 (G0 + z G1) + D``
at ``z = e^{j 2 pi f / fs}``, rather than the continuous ``Z3/Z0``. The two part where f nears the Nyquist
frequency (the hold's droop: 1.7 % of power at 10 Hz, 24 % at 40 Hz for a 200 Hz phone), and inverting the
continuous one left the re-driven frame 1.4-1.8 % low in a_w on the phone ride at every occupant mass.

The inversion is Tikhonov-regularised where ``|H|`` is small: ``A0 = conj(H) A3 / (|H|^2 + (lam max|H|)^2)``
with ``lam`` = :data:`REGULARISATION` (1e-3). On ROHO High Profile ``|H|`` stays above 0.07 (0.043 of its
peak) over 0.5-80 Hz (the ISO 2631-1 band), so the regularisation changes nothing there: driving each cushion
at the ground with the estimate reproduces its ground-driven seat a_w within 0.03 % (noise-free), within 0.15 %
from a noisy frame IMU (test_figures.py holds 2 %). Frequencies
where ``|H|`` falls below ``lam`` of its peak are not recovered; :class:`GroundEstimate` reports the band and
the conditioning. The record is transformed whole (its mean removed, zero-padded to twice its length so the
inverse filter's response does not wrap around), then cut back to its own length.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .records import finite_record, sample_rate
from .model import ModelParameters
from .statespace import model_statespace
from .stepper import discretize_foh

#: Tikhonov regularisation of the inversion, as a fraction of the peak of |Z3/Z0|.
REGULARISATION = 1e-3
#: The band the conditioning is reported over [Hz]: ISO 2631-1's weighted band.
ISO_BAND_HZ = (0.5, 80.0)
#: Frequencies at which the frame response is solved for a long record, interpolated between (linearly, real
#: and imaginary parts): 0.008 Hz apart at 1 kHz, against resonances over 1 Hz wide, so the interpolation
#: changes |Z3/Z0| by less than 1e-4; an hour at 1 kHz would otherwise solve 3.6 M 8x8 systems.
RESPONSE_POINTS = 65_537


@dataclass(frozen=True)
class GroundEstimate:
    """The estimated ground acceleration and how well the inversion is conditioned.

    ``accel`` (N,) [m/s^2]; ``min_gain`` the smallest |Z3/Z0| over the reported band as a fraction of its
    peak; ``band_hz`` that band (ISO 2631-1's, cut at the record's Nyquist frequency); ``recovered_hz`` the
    highest frequency up to which |Z3/Z0| stays above ``regularisation`` of its peak.
    """

    accel: np.ndarray
    min_gain: float
    band_hz: tuple[float, float]
    recovered_hz: float
    regularisation: float

    segment: str = "frame"

    def describe(self) -> str:
        """One line for the command line's notes."""
        z = "Z3" if self.segment == "frame" else "Z4"
        return (f"|{z}/Z0| of the recorded-on cushion stays >= {self.min_gain:.3f} of its peak over "
                f"{self.band_hz[0]:g}-{self.band_hz[1]:g} Hz (Tikhonov {self.regularisation:g}); recovered to "
                f"{self.recovered_hz:.1f} Hz")


def discrete_frame_response(params: ModelParameters, fs_hz: float, freqs_hz: np.ndarray,
                            segment: str = "frame") -> np.ndarray:
    """A segment's (the frame's) absolute acceleration over the ground acceleration, shape (nf,), as the
    FOH-discretised model at ``fs_hz`` gives it at ``freqs_hz`` (nf,) (modal form: one division per eigenvalue of
    Phi)."""
    ss = model_statespace(params, "ground", "acceleration")
    row = ss.output_index("acceleration", segment)
    phi, g0, g1 = discretize_foh(ss.A, ss.B, 1.0 / fs_hz)
    lam, vec = np.linalg.eig(phi)
    c = ss.C[row] @ vec
    b0, b1 = np.linalg.solve(vec, g0), np.linalg.solve(vec, g1)
    z = np.exp(2j * np.pi * np.asarray(freqs_hz, dtype=float) / fs_hz)
    return ((c * b0)[None, :] / (z[:, None] - lam[None, :])).sum(axis=1) \
        + z * ((c * b1)[None, :] / (z[:, None] - lam[None, :])).sum(axis=1) + ss.D[row]


def ground_from_frame(frame_accel: np.ndarray, fs_hz: float, recorded_on: ModelParameters,
                      regularisation: float = REGULARISATION, segment: str = "frame") -> GroundEstimate:
    """The ground (tire-contact) acceleration that makes ``recorded_on``'s frame (or another ``segment``: the
    seat, for a seat-pad record) move as ``frame_accel``.

    Parameters
    ----------
    frame_accel : ndarray, shape (N,)
        The frame's vertical acceleration [m/s^2], evenly sampled at ``fs_hz`` (gravity and offsets are
        removed with the mean).
    fs_hz : float
        Sampling rate [Hz].
    recorded_on : ModelParameters
        The model of the cushion (and occupant) the frame was recorded with.
    regularisation : float
        Tikhonov factor, a fraction of the peak of |Z3/Z0|.

    Returns
    -------
    GroundEstimate
    """
    x = finite_record(frame_accel, "the frame record")
    sample_rate(fs_hz)
    if not (np.isfinite(regularisation) and regularisation > 0):
        raise InputError(f"regularisation {regularisation!r} must be finite and > 0")
    n = 2 * x.size
    f = np.fft.rfftfreq(n, 1.0 / fs_hz)
    if f.size > RESPONSE_POINTS:  # a long record: |Z3/Z0| is smooth, interpolate it from a fine grid
        grid = np.linspace(0.0, f[-1], RESPONSE_POINTS)
        on_grid = discrete_frame_response(recorded_on, fs_hz, grid, segment)
        h = np.interp(f, grid, on_grid.real) + 1j * np.interp(f, grid, on_grid.imag)
    else:
        h = discrete_frame_response(recorded_on, fs_hz, f, segment)
    gain = np.abs(h)
    peak = float(gain.max())
    inverse = np.conj(h) / (gain ** 2 + (regularisation * peak) ** 2)
    spectrum = np.fft.rfft(x - x.mean(), n)
    accel = np.fft.irfft(spectrum * inverse, n)[:x.size]
    top = min(ISO_BAND_HZ[1], fs_hz / 2.0)
    band = (f >= ISO_BAND_HZ[0]) & (f <= top)
    weak = np.flatnonzero((gain < regularisation * peak) & (f > 0))
    recovered = float(f[weak[0]]) if weak.size else float(f[-1])
    return GroundEstimate(accel, float(gain[band].min() / peak) if np.any(band) else float("nan"),
                          (ISO_BAND_HZ[0], float(top)), recovered, float(regularisation), segment)
