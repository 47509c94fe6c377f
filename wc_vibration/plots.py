"""Matplotlib figures (Agg backend, written to files; no ROS imports)."""

from __future__ import annotations

import os
from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

#: The human vertical-resonance band the paper highlights (Hz).
RESONANCE_BAND_HZ = (3.0, 4.0)


def plot_transmissibility(
    curves: Sequence[tuple[str, np.ndarray, np.ndarray]], path: str | os.PathLike[str], title: str | None = None
) -> None:
    """Seat transmissibility curves in the manner of the paper's Figure 2.

    Parameters
    ----------
    curves
        ``(label, frequency_hz (nf,), T_seat (nf,))`` per cushion.
    path
        PNG file to write.
    """
    fig, ax = plt.subplots(figsize=(8.0, 5.0), dpi=120)
    ax.axvspan(*RESONANCE_BAND_HZ, color="0.85", label="3-4 Hz biodynamic band")
    styles = ["-", "--", "-.", ":"]
    markers = ["o", "s", "^", "v", "D", "x", "+", "*"]
    fmax = 20.0
    for i, (label, freqs, values) in enumerate(curves):
        every = max(len(freqs) // 20, 1)
        ax.plot(freqs, values, linestyle=styles[i % len(styles)], marker=markers[i % len(markers)],
                markevery=every, markersize=4, linewidth=1.4, label=label)
        fmax = max(fmax, float(freqs[-1]))
    ax.axhline(1.0, color="0.4", linewidth=0.8)
    ax.set_xlim(0.0, fmax)
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel("Frequency f [Hz]")
    ax.set_ylabel("Seat transmissibility T_seat = |Z4/Z3| [-]")
    ax.set_title(title or "8-DOF occupant-wheelchair model: seat transmissibility")
    ax.grid(True, linewidth=0.4)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
