"""What every figure shares: how it is saved (whole or not at all), its size and smallest font on a printed page,
the resonance band it marks, and how it names its record."""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

#: The human vertical-resonance band the paper highlights (Hz).
RESONANCE_BAND_HZ = (3.0, 4.0)


def save_figure(fig, path: str | os.PathLike[str], **options) -> None:
    """Write ``fig`` to ``path`` whole or not at all (:func:`~wc_vibration.core.files.atomic_file`: Ctrl-C or an
    error while drawing leaves no half-written picture), then close it."""
    from ..core.files import atomic_file

    try:
        with atomic_file(path) as target:
            fig.savefig(target, format=os.path.splitext(os.fspath(path))[1].lstrip(".") or None, **options)
    finally:
        plt.close(fig)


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
    """The smallest size [pt] of the texts ``fig`` draws (visible and not empty), after a draw (the layout and
    every text placed, nothing rasterised: the sizes do not depend on pixels)."""
    import matplotlib.text

    fig.draw_without_rendering()
    sizes = [t.get_fontsize() for t in fig.findobj(matplotlib.text.Text) if t.get_visible() and t.get_text().strip()]
    return float(min(sizes)) if sizes else float("nan")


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
