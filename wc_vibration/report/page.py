"""The ride report's page: the figures of :func:`wc_vibration.offline.report.ride` drawn (matplotlib, embedded as
PNG data) and rendered from ``templates/report.html.j2`` (Jinja2): one self-contained HTML page, one inline style
sheet with a print style, nothing fetched when it is opened. The command line (``wc-vibration report``) and the
node's ``~/report`` (:mod:`.live`) both render through here.
"""

from __future__ import annotations

import base64
import io
from collections.abc import Mapping, Sequence

import numpy as np

from ..core import triaxial
from ..offline.report import public, record_name

#: Resolution of the embedded figures [dpi]: they are drawn at the printed page's width (plots.common.PAGE_WIDTH_IN),
#: 1,095 px across at this resolution, sharp on a laptop and on A4.
FIGURE_DPI = 150


def _png(fig) -> str:
    """The figure as base64 PNG, carrying its smallest text size [pt] at its own size (``min_font_pt``) and its
    width [in] in the PNG's text chunks: a printed page shows what its fonts become."""
    from matplotlib import pyplot as plt

    from ..plots.common import smallest_font

    buffer = io.BytesIO()
    try:
        metadata = {"min_font_pt": f"{smallest_font(fig):g}", "width_in": f"{fig.get_figwidth():g}"}
        fig.savefig(buffer, format="png", dpi=FIGURE_DPI, metadata=metadata)
    finally:
        plt.close(fig)
    return base64.b64encode(buffer.getvalue()).decode("ascii")


def figures(data: dict) -> dict[str, str]:
    """The page's figures as base64 PNG: the measured tri-axial figure, the cushions' ranking and T_seat curves,
    and the seat pad's measured and calibrated transmissibility."""
    from ..core.frequency import seat_transmissibility
    from ..plots.calibration import calibration_figure
    from ..plots.comparison import comparison_figure
    from ..plots.triaxial import triaxial_figure

    frame, seat = data["_records"]
    shown = seat if seat is not None else frame
    out = {}
    three = data["measured"]["three"]
    if three is not None:
        axes = triaxial.weighted_axes(shown.axes, shown.rate_hz, "seat", shown.pieces())
        where = "seat pad" if seat is not None else "frame (seat base)"
        out["measured"] = _png(triaxial_figure(axes, shown.rate_hz, three, data["settings"]["hours"], where,
                                               provenance=shown, page=True, mtvv_method=data["settings"]["mtvv"]))
    rows = data["predicted"]["rows"]
    by_name = data["_cushions"]
    occupant = data["_occupant"]
    body = occupant.overrides() if occupant is not None else None
    objects = [{**r, "cushion_object": by_name[r["cushion"]], "model_overrides": body or None} for r in rows]
    driven = (f"ground from the frame, recorded on {data['predicted']['recorded_on']}"
              if data["predicted"]["recorded_on"] else f"acceleration at the {data['predicted']['point']}")
    hours = data["settings"]["hours"]
    out["cushions"] = _png(comparison_figure(objects, f"{record_name(frame)}, input {driven}; ISO 2631-1 Wk; "
                                             + ("no daily time given" if hours is None else f"{hours:g} h/day"),
                                             page=True))
    pad = data["seat_pad"]
    if pad is not None:
        curve, result, start = pad["_curve"], pad["_result"], pad["_start"]
        model_f = np.linspace(0.0, 20.0, 401)
        out["seat_pad"] = _png(calibration_figure(
            curve.frequency_hz, curve.magnitude, curve.coherence, model_f,
            (start.label, seat_transmissibility(start.parameters(pad["_body"] or None), model_f)),
            ("calibrated: " + ", ".join(f"{k} {v:.4g}" for k, v in result.fitted.items()),
             seat_transmissibility(result.params, model_f)),
            f"seat pad / frame: Deviation {result.deviation_percent_before:.1f} % -> "
            f"{result.deviation_percent_after:.1f} %", page=True))
    return out


def render(data: dict, images: Mapping[str, str]) -> str:
    """The page (HTML text) of one report from the template."""
    return _environment().get_template("report.html.j2").render(r=public(data), images=images)


def render_index(pages: Sequence[tuple[str, dict | None, str | None]], command: str) -> str:
    """The index page of several reports: (page file, figures or None, the failure's reason or None) each."""
    from .. import __version__

    rows = [{"page": page, "r": None if data is None else public(data), "error": error} for page, data, error in pages]
    return _environment().get_template("index.html.j2").render(rows=rows, command=command, version=__version__)


def _environment():
    """The templates' Jinja2 environment: the package's ``templates/`` (installed as package data), HTML
    escaped, an undefined name an error, and the ``num`` filter."""
    import jinja2

    env = jinja2.Environment(loader=jinja2.PackageLoader("wc_vibration", "templates"),
                             autoescape=jinja2.select_autoescape(["html", "j2"]), undefined=jinja2.StrictUndefined,
                             trim_blocks=True, lstrip_blocks=True)
    env.filters["num"] = _num
    return env


def _num(value, fmt: str = ".3f", missing: str = "–") -> str:
    """A number for the page (``missing`` for None)."""
    if value is None:
        return missing
    return format(value, fmt)
