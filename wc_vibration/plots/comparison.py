"""The cushion comparison: every cushion's predicted seat figures on one ride, with their intervals and the
transmissibility they rest on."""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .common import PAGE_WIDTH_IN, RESONANCE_BAND_HZ, at_least, save_figure


def comparison_figure(rows: Sequence[dict], caption: str, page: bool = False):
    """The figure of :func:`plot_comparison` (returned, not saved), one quantity per axis; ``page``: laid out at
    :data:`PAGE_WIDTH_IN` for a printed page (the four panels two by two), no text under
    :data:`PAGE_MIN_FONT_PT`.

    Small multiples share the cushion order (ranked by seat VDV, 1 = lowest) and one colour per cushion:
    seat VDV of the record; seat a_w over the Annex C comfort bands; the daily seat VDV for the assumed
    hours over the Annex B caution zone (8.5-17 m/s^1.75); head a_w; and the cushions' model T_seat.
    """
    from ..core import cushions as cu
    from ..core import exposure as ex
    from ..core.frequency import seat_transmissibility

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
    basis = resting_on(rows)
    if page:  # the page is narrower than the figure alone
        import textwrap

        basis = textwrap.fill(basis, 110)
    bx.set_title("Model seat transmissibility of each cushion (shaded: 3-4 Hz, the paper's resonance band)\n"
                 + basis, fontsize=8.5)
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


#: What each cushion parameter set is, for the line that says what a figure's ranking rests on.
SET_WORDS = {"simulation": "Table 2 as published", "measured": "the c4/k4 that reproduce Table 4's measured peaks"}


def resting_on(rows: Sequence[dict]) -> str:
    """What the ranking of ``rows`` rests on: the cushion parameter set its values and curves come from (that of
    each row's cushion object, a library's file, else the row's ``cushion_set``), and how the cushions are placed
    (by seat VDV; with ``rank_group``: groups of cushions whose intervals overlap)."""
    from ..core import cushions as cu

    def origin(row: dict) -> str:
        cushion = row.get("cushion_object")
        if cushion is None:  # a row that names a preset: its set, else the default set's
            if row.get("cushion_set"):
                return str(row["cushion_set"])
            cushion = cu.get(row["cushion"])
        return cu.set_of(cushion) or f"library {cushion.source}"

    sets = sorted({origin(r) for r in rows})
    said = "; ".join(f"{name} set ({SET_WORDS[name]})" if name in SET_WORDS else name for name in sets)
    placed = ("groups of seat VDV (intervals over both sets that overlap share a group)" if "rank_group" in rows[0]
              else "ranked by seat VDV")
    return f"cushion values: {said}; {placed}"


def plot_comparison(rows: Sequence[dict], path, caption: str) -> None:
    """Cushions on one excitation, ranked by seat VDV: :func:`comparison_figure` written to ``path``.

    ``rows`` are the ranked dicts of :func:`wc_vibration.offline.comparison.compare`.
    """
    fig = comparison_figure(rows, caption)
    save_figure(fig, path, dpi=110)
