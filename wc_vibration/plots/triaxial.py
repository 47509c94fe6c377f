"""The three-axis figure of a recording: each axis weighted, its running r.m.s. and MTVV, and the ISO 2631-1
figures beside it."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .common import PAGE_WIDTH_IN, at_least, provenance_lines, save_figure, short_name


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
    from ..core import exposure as ex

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
