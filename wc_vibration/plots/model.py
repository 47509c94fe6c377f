"""The model's figures: the seat transmissibility of cushions, a ride integrated through one cushion, a replay
into the live node."""

from __future__ import annotations

import os
from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .common import RESONANCE_BAND_HZ, save_figure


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
    save_figure(fig, path)


def plot_analysis(path, cushion, segments: Sequence[str], exc, accel: np.ndarray, summary: dict) -> None:
    """Seat and head acceleration over time with the course segments marked, and model vs estimated
    T_seat (when the frame acceleration is known) for one cushion (a name or Cushion) of ``analyze``."""
    from ..core.cushions import resolve
    from ..core.frequency import seat_transmissibility

    cushion = resolve(cushion)

    t = (exc.stamps_ns - exc.stamps_ns[0]) / 1e9
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(10, 7), gridspec_kw={"height_ratios": [3, 2]})
    step = max(1, t.size // 20000)  # plot at most ~20k points per curve
    for name, colour in (("seat", "C0"), ("head_neck", "C3")):
        ax.plot(t[::step], accel[::step, list(segments).index(name)], colour, lw=0.6, label=name)
    for stamp, label in exc.segments:
        x = (stamp - exc.stamps_ns[0]) / 1e9
        ax.axvline(x, color="0.6", lw=0.6, ls="--")
        ax.text(x, 1.0, f" {label}", rotation=90, va="top", ha="left", fontsize=7, transform=ax.get_xaxis_transform())
    ax.set_xlabel("time [s]")
    ax.set_ylabel("vertical acceleration [m/s²]")
    weighted = (f"; ISO 2631-1 Wk a_w: seat {summary['seat_a_w']:.3f}, head {summary['head_a_w']:.3f} m/s²"
                if summary.get("seat_a_w") is not None else "")
    ax.set_title(f"{cushion.label}: unweighted r.m.s. seat {summary['seat_rms']:.3f}, head {summary['head_rms']:.3f} "
                 f"m/s²{weighted}", fontsize=9)
    ax.legend(loc="lower right")
    f = np.linspace(0.1, 20.0, 400)
    bx.plot(f, seat_transmissibility(cushion.parameters(), f), "k", label="model T_seat")
    est = summary.get("estimate")
    if est is not None:
        good = (est.coherence > 0.9) & (est.frequency_hz > 0)  # 0 Hz is the detrended mean: no estimate there
        bx.plot(est.frequency_hz, np.where(good, est.magnitude, np.nan), "C1o", ms=3, label="estimate (coherence > 0.9)")
    bx.set_xlabel("frequency [Hz]")
    bx.set_ylabel("|Z4/Z3|")
    bx.legend()
    bx.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


def plot_replay(path, t: np.ndarray, seat: np.ndarray, head: np.ndarray, switch_s: float,
                markers: Sequence[tuple[float, str]], first: str, second: str) -> None:
    """Live seat and head acceleration (N,) over time t [s] from a bag replay, the cushion switch marked."""
    fig, ax = plt.subplots(figsize=(11, 4.8))
    step = max(1, t.size // 20000)
    ax.plot(t[::step], seat[::step], "C0", lw=0.6, label="seat")
    ax.plot(t[::step], head[::step], "C3", lw=0.6, alpha=0.8, label="head_neck")
    ax.axvline(switch_s, color="k", lw=1.5)
    ax.text(switch_s, 0.02, f" switch: {first} -> {second}", transform=ax.get_xaxis_transform(), fontsize=8)
    for x, label in markers:
        ax.axvline(x, color="0.6", lw=0.6, ls="--")
        ax.text(x, 1.0, f" {label}", rotation=90, va="top", ha="left", fontsize=7, transform=ax.get_xaxis_transform())
    ax.set_xlabel("time [s]")
    ax.set_ylabel("vertical acceleration [m/s²]")
    ax.set_title("vibration_node live outputs during bag_replay of the course")
    ax.legend(loc="lower left")
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
