"""The calibration figure: the measured seat transmissibility against the model's before and after a fit."""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .common import PAGE_WIDTH_IN, RESONANCE_BAND_HZ, at_least, save_figure


def plot_calibration(path: str | os.PathLike[str], *curves, **options) -> None:
    """:func:`calibration_figure` written to ``path``."""
    save_figure(calibration_figure(*curves, **options), path)


def calibration_figure(measured_f: np.ndarray, measured_t: np.ndarray,
                       coherence: np.ndarray | None, model_f: np.ndarray, start: tuple[str, np.ndarray],
                       fitted: tuple[str, np.ndarray], title: str, min_coherence: float | None = None,
                       page: bool = False):
    """Measured T_seat (markers, dotted line) against the starting and the fitted model (solid lines), with
    the coherence below, in the manner of the paper's Figures 3-6.

    Parameters
    ----------
    measured_f, measured_t, coherence : ndarray, shape (nf,)
        The measured curve [Hz], [-], [-] (coherence may be None).
    model_f : ndarray, shape (nm,)
        Frequencies of the model curves [Hz].
    start, fitted : (label, T_seat (nm,))
    """
    rows = 2 if coherence is not None else 1
    size = (PAGE_WIDTH_IN, 6.0 if rows == 2 else 4.2) if page else (8.0, 6.5 if rows == 2 else 4.5)
    fig, axes = plt.subplots(rows, 1, figsize=size, dpi=120, sharex=True,
                             gridspec_kw={"height_ratios": [3, 1]} if rows == 2 else None, squeeze=False)
    ax = axes[0, 0]
    ax.axvspan(*RESONANCE_BAND_HZ, color="0.9")
    ax.plot(measured_f, measured_t, linestyle=":", marker="o", markersize=3.5, color="k", label="measured")
    ax.plot(model_f, start[1], "-", color="0.55", linewidth=1.4, label=f"model, {start[0]}")
    ax.plot(model_f, fitted[1], "-", color="C3", linewidth=1.8, label=f"model, {fitted[0]}")
    ax.axhline(1.0, color="0.4", linewidth=0.8)
    ax.set_ylabel("T_seat = |Z4/Z3| [-]")
    ax.set_title(title, fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    if coherence is not None:
        cx = axes[1, 0]
        cx.plot(measured_f, coherence, ".-", color="k", markersize=3)
        if min_coherence is not None:
            cx.axhline(min_coherence, color="C3", linewidth=0.8, linestyle="--", label=f"min {min_coherence:g}")
            cx.legend(fontsize=8, loc="lower right")
        cx.set_ylim(0, 1.05)
        cx.set_ylabel("coherence [-]")
        cx.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel("frequency [Hz]")
    if page:
        at_least(fig)
    fig.tight_layout()
    return fig
