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


def save_figure(fig, path: str | os.PathLike[str], **options) -> None:
    """Write ``fig`` to ``path`` whole or not at all (:func:`~wc_vibration.bags.io.atomic_file`: Ctrl-C or an
    error while drawing leaves no half-written picture), then close it."""
    from .bags.io import atomic_file

    try:
        with atomic_file(path) as target:
            fig.savefig(target, format=os.path.splitext(os.fspath(path))[1].lstrip(".") or None, **options)
    finally:
        plt.close(fig)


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
    from .core.cushions import resolve
    from .core.frequency import seat_transmissibility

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


#: The width [in] of a figure made for a page (``page=True``): A4's 186 mm between 12 mm margins, so that the
#: printed page carries the figure at its own size, and every text in it at its own size: :data:`PAGE_MIN_FONT_PT`.
PAGE_WIDTH_IN = 7.3
PAGE_MIN_FONT_PT = 7.0


def at_least(fig, size_pt: float = PAGE_MIN_FONT_PT) -> float:
    """Raise every text of ``fig`` to ``size_pt`` (tick labels included) and return the smallest size left [pt]."""
    import matplotlib.text

    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                for label in (tick.label1, tick.label2):
                    label.set_fontsize(max(label.get_fontsize(), size_pt))
        ax.tick_params(labelsize=max(size_pt, ax.xaxis.get_ticklabels()[0].get_fontsize()
                                     if ax.xaxis.get_ticklabels() else size_pt))
    for text in fig.findobj(matplotlib.text.Text):
        if text.get_fontsize() < size_pt:
            text.set_fontsize(size_pt)
    return smallest_font(fig)


def smallest_font(fig) -> float:
    """The smallest size [pt] of the texts ``fig`` draws (visible and not empty), after a draw."""
    import matplotlib.text

    fig.canvas.draw()
    sizes = [t.get_fontsize() for t in fig.findobj(matplotlib.text.Text) if t.get_visible() and t.get_text().strip()]
    return float(min(sizes)) if sizes else float("nan")


def comparison_figure(rows: Sequence[dict], caption: str, page: bool = False):
    """The figure of :func:`plot_comparison` (returned, not saved), one quantity per axis; ``page``: laid out at
    :data:`PAGE_WIDTH_IN` for a printed page (the four panels two by two), no text under
    :data:`PAGE_MIN_FONT_PT`.

    Small multiples share the cushion order (ranked by seat VDV, 1 = lowest) and one colour per cushion:
    seat VDV of the record; seat a_w over the Annex C comfort bands; the daily seat VDV for the assumed
    hours over the Annex B caution zone (8.5-17 m/s^1.75); head a_w; and the cushions' model T_seat.
    """
    from .core import cushions as cu
    from .core import exposure as ex
    from .core.frequency import seat_transmissibility

    def place(r: dict) -> str:  # the rank group where the rows have one (- : not ranked), else the rank
        value = r["rank_group"] if "rank_group" in r else r["rank"]
        return "–" if value is None else str(value)

    labels = [f"{place(r)}. {r['label']}" for r in rows]
    colours = [f"C{i % 10}" for i in range(len(rows))]
    y = np.arange(len(rows))[::-1]
    if page:
        fig = plt.figure(figsize=(PAGE_WIDTH_IN, 9.6), layout="constrained")
        grid = fig.add_gridspec(3, 2, height_ratios=[1.0, 1.0, 1.5])
        cells = [grid[0, 0], grid[0, 1], grid[1, 0], grid[1, 1]]
    else:
        fig = plt.figure(figsize=(13.5, 7.5))
        grid = fig.add_gridspec(2, 4, height_ratios=[1.0, 1.1], hspace=0.45, wspace=0.12, left=0.17, right=0.98,
                                top=0.91, bottom=0.1)
        cells = [grid[0, i] for i in range(4)]
    panels = [("seat_vdv", "seat VDV [m/s^1.75]", "Seat VDV of the record, with its interval"),
              ("seat_a_w", "seat a_w [m/s²]", "Seat a_w, Annex C comfort bands"),
              ("daily_vdv", "daily seat VDV" + ("" if rows[0]["daily_hours"] is None else f", {rows[0]['daily_hours']:g} h")
               + " [m/s^1.75]", "Daily VDV, Annex B health guidance"),
              ("head_a_w", "head a_w [m/s²]", "Head a_w")]
    axes = []
    for i, (key, xlabel, title) in enumerate(panels):
        ax = fig.add_subplot(cells[i], sharey=axes[0] if axes else None)
        assessed = all(r[key] is not None for r in rows)
        values = [r[key] if assessed else 0.0 for r in rows]
        top = 1.15 * max(values) if assessed else 1.0
        if key == "seat_a_w":  # Annex C bands behind the bars (they overlap: shades add up), named on top
            top = 2.6 * max(max(values), *((r.get("seat_a_w_ci") or [0, 0])[1] for r in rows))
            starts, names = [], []
            for k, (name, lo, hi) in enumerate(ex.COMFORT_BANDS):
                if lo < top:
                    ax.axvspan(lo, min(hi, top), color="0.5", alpha=0.07 * (1 + k % 2), lw=0)
                    starts.append(lo)
                    names.append(name.replace(" uncomfortable", "") if name != "uncomfortable" else "uncomf.")
            band_axis = ax.secondary_xaxis("top")
            band_axis.set_xticks(starts, names, fontsize=6, rotation=40, ha="left", color="0.3")
            band_axis.tick_params(length=2, pad=1)
            for r, yi in zip(rows, y):
                if r["comfort"]:
                    ax.text(max(r["seat_a_w"], (r.get("seat_a_w_ci") or [0, 0])[1]), yi, f" {r['comfort']}", va="center", fontsize=6.5)
        if key == "daily_vdv" and not assessed:  # no daily time given, or the 60 s rule: no day from a short record
            why = ("n/a: no daily exposure\ntime given (--hours)" if rows[0]["daily_hours"] is None
                   else "n/a: the record is\nshorter than 60 s")
            ax.text(0.5, 0.5, why, transform=ax.transAxes, ha="center", va="center", fontsize=8, color="0.35")
            ax.set_xticks([])
        elif key == "daily_vdv":
            top = max(top, 1.1 * ex.CAUTION_VDV[1])
            ax.axvspan(*ex.CAUTION_VDV, color="C3", alpha=0.12, lw=0, label="Annex B caution zone")
            ax.legend(fontsize=6.5, loc="lower right")
        ax.barh(y, values, 0.7, color=colours)
        interval = {"seat_vdv": "seat_vdv_ci", "seat_a_w": "seat_a_w_ci"}.get(key)
        if assessed and interval and all(r.get(interval) for r in rows):  # the interval of each nominal figure
            low = [r[key] - r[interval][0] for r in rows]
            high = [r[interval][1] - r[key] for r in rows]
            ax.errorbar(values, y, xerr=[low, high], fmt="none", ecolor="k", elinewidth=1.0, capsize=3)
            top = max(top, 1.08 * max(r[interval][1] for r in rows))
        ax.set_xlim(0, top)
        ax.set_title(title, fontsize=8.5, y=1.17 if not page or key == "seat_a_w" else 1.0)
        ax.set_xlabel(xlabel, fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(axis="x", alpha=0.3)
        if axes and (not page or i % 2):
            ax.tick_params(labelleft=False)
        axes.append(ax)
    axes[0].set_yticks(y, labels, fontsize=7.5)
    bx = fig.add_subplot(grid[2, :] if page else grid[1, 0:3])
    f = np.linspace(0.1, 20.0, 400)
    bx.axvspan(*RESONANCE_BAND_HZ, color="0.92")
    styles = ["-", "--", "-.", ":"]
    markers = ["o", "s", "^", "D", "v", "P", "X", "*"]
    for n, (r, colour, label) in enumerate(zip(rows, colours, labels)):
        cushion = r.get("cushion_object") or cu.get(r["cushion"])
        body = r.get("model_overrides")  # an occupant's Table 1 values, where the rows are for one
        bx.plot(f, seat_transmissibility(cushion.parameters(body), f), color=colour, lw=1.4, ls=styles[n % 4],
                marker=markers[n % 8], markevery=(n * 7, 50), markersize=4, label=label)
    bx.set_xlim(0, 20.0)
    bx.set_title("Model seat transmissibility of each cushion (shaded: 3-4 Hz, the paper's resonance band)",
                 fontsize=8.5)
    bx.set_xlabel("frequency [Hz]", fontsize=8)
    bx.set_ylabel("model T_seat = |Z4/Z3| [-]", fontsize=8)
    bx.grid(alpha=0.3)
    legend_title = "cushion (group)" if "rank_group" in rows[0] else "cushion (rank)"
    if page:
        import textwrap

        bx.legend(fontsize=7, loc="upper right", title=legend_title, title_fontsize=7.5, ncol=1)
        fig.suptitle(textwrap.fill(caption, 120), fontsize=7.5, y=0.0, va="bottom")
        fig.get_layout_engine().set(rect=(0, 0.03, 1, 0.97))
        at_least(fig)
        return fig
    bx.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), title=legend_title, title_fontsize=7.5)
    fig.text(0.5, 0.015, caption, ha="center", fontsize=8.5)
    return fig


def plot_comparison(rows: Sequence[dict], path, caption: str) -> None:
    """Cushions on one excitation, ranked by seat VDV: :func:`comparison_figure` written to ``path``.

    ``rows`` are the ranked dicts of :func:`wc_vibration.offline.comparison.compare`.
    """
    fig = comparison_figure(rows, caption)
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


def short_name(record, width: int = 72) -> str:
    """A record's name for a figure's title: its file's name without the folders (an export's zip and the file
    read in it; a bag's name and topic), no columns, shortened in the middle beyond ``width`` characters."""
    from pathlib import Path

    source, base = record.source, record.path
    text = Path(base).name + source[len(base):] if base and source.startswith(base) else source
    text = text.split(" [")[0]
    return text if len(text) <= width else text[:width // 2 - 2] + "..." + text[-(width // 2 - 1):]


def provenance_lines(record, width: int = 230, most: int = 3) -> list[str]:
    """The footer of a figure drawn from ``record``: its full source and what was read or assumed, wrapped at
    ``width`` characters, at most ``most`` lines (the command's output has every note)."""
    import textwrap

    keep = ("export:", "layout:", "workbook:", "TDMS:", "WAV:", "time:", "acceleration unit", "resampled",
            "gravity", "linear", "dropped")
    text = f"source: {record.source}; " + "; ".join(n for n in record.notes if n.startswith(keep))
    lines = textwrap.wrap(text, width)
    if len(lines) > most:
        lines = lines[:most]
        lines[-1] = lines[-1][:width - 40].rstrip() + " ... (every note: the command's output)"
    return lines


def plot_triaxial(path, *figures, **options) -> None:
    """:func:`triaxial_figure` written to ``path``."""
    save_figure(triaxial_figure(*figures, **options), path, dpi=110)


def triaxial_figure(weighted: np.ndarray, fs_hz: float, three: dict, daily_hours: float | None, title: str,
                    provenance=None, page: bool = False, mtvv_method: str = "linear"):
    """One figure of a tri-axial ISO 2631-1 assessment a clinician can hand over.

    Left: each axis weighted (x fore-aft, y lateral, z vertical), its 1 s running r.m.s. and the MTVV marked.
    Right: k a_w and k VDV per axis beside the vector sum, and the Annex B health guidance chart (both rules'
    caution zones over the daily duration) with the dominant axis' point.

    Parameters
    ----------
    weighted : ndarray, shape (N, 3)
        The weighted axes [m/s^2] at ``fs_hz``.
    three : dict
        :func:`wc_vibration.core.triaxial.assess` of them.
    title : str
        Where the sensor measured (``seat``, ...), or any short label.
    provenance : Record, optional
        The record drawn: its file's name goes in the title, its full source and notes in the footer.
    page : bool
        Stacked at :data:`PAGE_WIDTH_IN` for a printed page, no text under :data:`PAGE_MIN_FONT_PT`.
    mtvv_method : str
        The running r.m.s. drawn (``linear`` or ``exponential``, as the MTVV was taken).
    """
    from .core import exposure as ex

    footer = provenance_lines(provenance) if provenance is not None else []
    if page:  # stacked for a printed page: the axes over the full width, the bars side by side, then the chart
        fig = plt.figure(figsize=(PAGE_WIDTH_IN, 9.6), layout="constrained")
        grid = fig.add_gridspec(5, 2, height_ratios=[1.0, 1.0, 1.0, 1.0, 1.9])
        trace_cells = [grid[i, :] for i in range(3)]
        bar_cells = [grid[3, 0], grid[3, 1]]
        chart_cell = grid[4, :]
    else:
        fig = plt.figure(figsize=(13.0, 8.0))
        grid = fig.add_gridspec(3, 3, width_ratios=[2.2, 1.0, 1.0], hspace=0.45, wspace=0.35, left=0.06, right=0.98,
                                top=0.9, bottom=0.08 + 0.016 * len(footer))
        trace_cells = [grid[i, 0] for i in range(3)]
        bar_cells = [grid[0, 1], grid[0, 2]]
        chart_cell = grid[1:, 1:]
    t = np.arange(weighted.shape[0]) / fs_hz
    step = max(1, t.size // 20000)
    names = {"x": "x fore-aft", "y": "y lateral", "z": "z vertical"}
    for row, axis in enumerate(("x", "y", "z")):  # each axis on its own scale: the titles give the figures
        ax = fig.add_subplot(trace_cells[row])
        a = three["axes"][axis]
        running = ex.running_rms(weighted[:, row], fs_hz, method=mtvv_method)
        ax.plot(t[::step], weighted[::step, row], color="0.6", lw=0.5, label=f"weighted ({a['weighting'].upper()})")
        ax.plot(t[::step], running[::step], color="C0", lw=1.4, label=f"1 s running r.m.s. ({mtvv_method})")
        peak = int(np.argmax(running))
        ax.plot(t[peak], running[peak], "v", color="C3", markersize=8, label=f"MTVV {a['mtvv']:.3g} m/s²")
        top = 1.15 * float(np.max(np.abs(weighted[:, row]))) or 1.0
        ax.set_ylim(-top, top)
        ax.set_ylabel(f"{names[axis]} [m/s²]", fontsize=8)
        ax.set_title(f"{names[axis]}: a_w {a['a_w']:.3f} m/s², VDV {a['vdv']:.2f} m/s^1.75, crest "
                     f"{a['crest_factor']:.1f}", fontsize=8.5)
        ax.legend(fontsize=7, loc="upper right", ncol=3)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    ax.set_xlabel("time [s]", fontsize=8)
    labels = ["x", "y", "z", "vector\nsum"]
    k_aw = [three["axes"][a]["k_comfort"] * three["axes"][a]["a_w"] for a in "xyz"] + [three["vector_sum"]["a_v"]]
    k_vdv = [three["axes"][a]["k_comfort"] * three["axes"][a]["vdv"] for a in "xyz"] + [three["vector_sum"]["vdv"]]
    colours = ["C0", "C1", "C2", "0.3"]
    for col, (values, what) in enumerate(((k_aw, "k a_w [m/s²] (comfort k)"), (k_vdv, "k VDV [m/s^1.75]"))):
        bx = fig.add_subplot(bar_cells[col])
        bx.bar(labels, values, color=colours)
        for x, v in enumerate(values):
            bx.text(x, v, f"{v:.3g}", ha="center", va="bottom", fontsize=7)
        bx.set_ylim(0, 1.2 * max(values) if max(values) > 0 else 1.0)
        bx.set_title(what, fontsize=8.5)
        bx.tick_params(labelsize=7)
        bx.grid(axis="y", alpha=0.3)
    hx = fig.add_subplot(chart_cell)
    hours = np.geomspace(10 / 60, 24, 200)
    rms_lo, rms_hi = (v * np.sqrt(8.0 / hours) for v in ex.CAUTION_RMS_8H)
    vdv_lo, vdv_hi = (v / (1.4 * (hours * 3600.0) ** 0.25) for v in ex.CAUTION_VDV)
    hx.fill_between(hours, rms_lo, rms_hi, color="C3", alpha=0.18, lw=0, label="caution zone, r.m.s. rule (B.1)")
    hx.fill_between(hours, vdv_lo, vdv_hi, color="C1", alpha=0.18, lw=0, label="caution zone, VDV rule (B.2)")
    for curve, style in ((rms_lo, "-"), (rms_hi, "-"), (vdv_lo, "--"), (vdv_hi, "--")):
        hx.plot(hours, curve, color="0.35", lw=0.7, ls=style)
    health = three.get("health")
    if health is not None:
        hx.plot(daily_hours, health["k_a_w"], "o", color="k", markersize=8,
                label=f"axis {health['axis']}: k a_w {health['k_a_w']:.2f} m/s² (r.m.s. rule: {health['rms_rule']})")
        # the VDV rule on the same axes: the a_w whose estimated VDV (1.4 a_w T^1/4) equals the measured daily
        # VDV; above a_w when shocks make the VDV larger than the r.m.s. suggests (crest factors above ~6)
        equivalent = health["daily_vdv"] / (1.4 * (daily_hours * 3600.0) ** 0.25)
        hx.plot(daily_hours, equivalent, "s", color="C1", markeredgecolor="k", markersize=7,
                label=f"its daily VDV {health['daily_vdv']:.1f} as an a_w (VDV rule: {health['vdv_rule']})")
        both = three.get("vector_sum_health")
        if both is not None:
            hx.plot(daily_hours, both["a_v"], "D", color="C4", markersize=7, markerfacecolor="none",
                    label=f"vector sum (axes comparable): {both['a_v']:.2f} m/s²: {both['zone']}")
        hx.set_title(f"Annex B health guidance, {daily_hours:g} h/day: {health['zone']} (seated adults; not "
                     "established for wheelchair users)", fontsize=8)
    elif daily_hours is None and three["position"] == "seat" and not three.get("note"):
        axis = max(three["axes"], key=lambda a: three["axes"][a]["k_health"] * three["axes"][a]["a_w"])
        level = three["axes"][axis]["k_health"] * three["axes"][axis]["a_w"]
        hx.axhline(level, color="k", lw=1.2, label=f"axis {axis}: k a_w {level:.2f} m/s² at any daily time")
        hx.set_title("Annex B health guidance: no daily exposure time given (--hours), so no zone; the line is this "
                     "ride's level", fontsize=8)
    elif three.get("note") == ex.NOT_A_SUPPORT:  # a frame sensor: the seat base, which nobody sits on
        hx.set_title("Annex B health guidance: n/a, the sensor is on the frame (the seat base), no support of the "
                     "body", fontsize=8.5)
    elif three["position"] == "seat" and three.get("note"):  # the 60 s rule: no day from a short record
        hx.set_title(f"Annex B health guidance: n/a, the record ({three['duration_s']:.0f} s) is shorter than 60 s",
                     fontsize=8.5)
    else:
        hx.set_title(f"Annex B health guidance: no health factors at the {three['position']} (seat only)", fontsize=8.5)
    hx.set_xscale("log")
    hx.set_yscale("log")
    from matplotlib.ticker import FixedLocator, NullFormatter, StrMethodFormatter

    hx.xaxis.set_major_locator(FixedLocator([0.25, 0.5, 1, 2, 4, 8, 16, 24]))
    hx.yaxis.set_major_locator(FixedLocator([0.1, 0.2, 0.3, 0.5, 1, 2, 3, 5, 10]))
    for axis in (hx.xaxis, hx.yaxis):
        axis.set_major_formatter(StrMethodFormatter("{x:g}"))
        axis.set_minor_formatter(NullFormatter())
    hx.set_xlabel("daily exposure [h]", fontsize=8)
    hx.set_ylabel("weighted r.m.s. acceleration [m/s²]", fontsize=8)
    hx.set_xlim(hours[0], hours[-1])
    hx.grid(alpha=0.3, which="both")
    hx.legend(fontsize=7, loc="upper right")
    comfort = three["vector_sum"]["comfort"] or ("n/a (the seat base)" if three.get("note") == ex.NOT_A_SUPPORT
                                                 else "n/a (under 60 s)")
    name = f" of {short_name(provenance)}" if provenance is not None else ""
    heading = (f"ISO 2631-1 on three axes{name}, {title}; comfort on a_v {three['vector_sum']['a_v']:.3f} m/s²: "
               f"{comfort}")
    if page:
        import textwrap

        lines = textwrap.fill(heading, 100)
        fig.text(0.5, 0.997, lines, fontsize=9, ha="center", va="top")
        bottom = 0.0
        if footer:
            small = textwrap.fill(" ".join(footer), 135)
            fig.text(0.01, 0.0, small, fontsize=7, color="0.3", va="bottom", ha="left")
            bottom = 0.014 * (1 + small.count("\n"))
        fig.get_layout_engine().set(rect=(0, bottom, 1, 0.995 - 0.018 * (1 + lines.count("\n")) - bottom))
        at_least(fig)
        return fig
    fig.suptitle(heading, fontsize=10)
    if footer:
        fig.text(0.01, 0.006, "\n".join(footer), fontsize=6.5, color="0.3", va="bottom", ha="left")
    return fig

