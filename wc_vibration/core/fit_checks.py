"""Checks of a record fit that do not rest on the fit itself: is the model adequate, and does it predict?

**Adequacy.** A fit's own residuals cannot tell whether the model explains the record: whatever they hold
(noise, or a body the model does not have) is taken for noise, and a reduced chi-square built on them is 1 by
construction. Here the noise comes from the records alone, by the local polynomial method (Pintelon and
Schoukens, *System Identification: A Frequency Domain Approach*, ch. 7): around each DFT bin, the seat's
spectrum over :data:`LOCAL_BINS` neighbouring bins is regressed on the frame's with a transfer that is a
polynomial of degree :data:`LOCAL_DEGREE` in frequency, whatever the model; what the regression leaves, over
its degrees of freedom, is the noise variance of that bin. (A Welch coherence does not serve: its leakage at
the frame's sharp peaks reads as incoherence, 10-50 times the noise at 2-4 Hz on the default ride.) The
statistic is the residual power of the fitted model over that noise power, summed over the fitted bins. A model
that explains the record leaves the noise and gives about 1; one that cannot (a cushion fitted under another
occupant's body) leaves a misfit on top of it. Above :func:`adequacy_limit` the model is not adequate: the
cushion and the occupant are not told apart by the fit.

**Held out.** :func:`~wc_vibration.core.transfer_fit.held_out` fits the first part of a ride and predicts the
seat of the rest from its frame: the error of the predicted seat a_w and VDV against the measured ones.
"""

from __future__ import annotations

import numpy as np

from .frequency import frame_to_seat
from .model import ModelParameters

#: The residual-over-noise ratio above which the fitted model does not explain the record: this floor, or
#: 1 + ADEQUACY_SPREAD / sqrt(bins) where fewer bins make the ratio less certain (docs/calibration.md: 0.956-1.008
#: on pads the model made of every preset, 1.061-1.361 for a cushion fitted under a 65 or 100 kg body it was not
#: told of, ~175 for c5 x 1.5).
ADEQUACY_FLOOR = 1.05
ADEQUACY_SPREAD = 1.5
#: Bins of each local regression (odd) and the degree of its polynomial transfer.
LOCAL_BINS = 15
LOCAL_DEGREE = 2
#: Body values to suggest fitting beside the cushion's when the model is not adequate: the seat-lower torso link,
#: which carries the occupant on the cushion.
BODY_SUGGESTION = ("c5", "k5")


def local_noise(x: np.ndarray, y: np.ndarray, bins: np.ndarray) -> np.ndarray:
    """The noise variance E|E_k|^2 of ``y = H x + E`` at each of ``bins`` (indices into the full spectra ``x``
    and ``y``, complex (n,)), by the local polynomial method (the module docstring), shape (len(bins),)."""
    half = LOCAL_BINS // 2
    q = LOCAL_DEGREE + 1
    centre = np.clip(np.asarray(bins), half, x.size - half - 1)
    offsets = np.arange(-half, half + 1)
    idx = centre[:, None] + offsets[None, :]
    powers = (offsets / half)[None, :, None] ** np.arange(q)[None, None, :]
    a = x[idx][:, :, None] * powers  # (nb, w, q)
    b = y[idx]
    ah = np.conj(np.swapaxes(a, 1, 2))
    coef = np.linalg.solve(ah @ a + 1e-300 * np.eye(q), (ah @ b[:, :, None]))
    residual = b - (a @ coef)[:, :, 0]
    return np.sum(np.abs(residual) ** 2, axis=1) / (LOCAL_BINS - q)


def adequacy_limit(bins: int) -> float:
    """The statistic's limit for a fit of ``bins`` DFT bins: :data:`ADEQUACY_FLOOR` or more for few bins."""
    return max(ADEQUACY_FLOOR, 1.0 + ADEQUACY_SPREAD / np.sqrt(max(bins, 1)))


def adequacy(residual_power: np.ndarray, noise_power: np.ndarray) -> dict:
    """``model_adequate`` and its statistic (the module docstring): ``residual_power`` ``|Y - H X|^2`` of each
    fitted bin (nb,) over its :func:`local_noise` ``noise_power`` (nb,)."""
    statistic = float(np.sum(residual_power) / max(float(np.sum(noise_power)), np.finfo(float).tiny))
    limit = adequacy_limit(residual_power.size)
    ok = statistic <= limit
    return {"model_adequate": bool(ok),
            "adequacy": {"statistic": statistic, "limit": limit,
                         "noise": f"local polynomial method ({LOCAL_BINS} bins, degree {LOCAL_DEGREE}), "
                                  "independent of the fit",
                         "reason": None if ok else (
                             f"the fitted model leaves {statistic:.3g} times the noise the records hold (limit "
                             f"{limit:.3g}): it does not explain the seat, so the cushion and the occupant "
                             "are not told apart by this fit and its intervals are not the cushion's; fit the "
                             f"occupant's seat-pelvis link too (wc-vibration calibrate --fit damping,stiffness,{','.join(BODY_SUGGESTION)}) "
                             "or state the occupant (--occupant-mass)")}}


def predict_seat(params: ModelParameters, fs_hz: float, frame: np.ndarray) -> np.ndarray:
    """The seat acceleration [m/s^2] (n,) the model gives for a frame acceleration (n,) at ``fs_hz`` (mean
    removed; by the transfer Z4/Z3 in the frequency domain, zero-padded by 4 s against wrap-around)."""
    pad = int(4 * fs_hz)
    n = frame.size + 2 * pad
    spectrum = np.fft.rfft(np.pad(frame - frame.mean(), pad), n)
    f = np.fft.rfftfreq(n, 1.0 / fs_hz)
    return np.fft.irfft(spectrum * frame_to_seat(params, f), n)[pad:pad + frame.size]
