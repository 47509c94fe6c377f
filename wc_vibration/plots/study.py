"""Figures of a study's results (``wc-vibration study --plot``, ``study-plot``): design maps, rankings, occupants.

Every figure carries units and a caption line saying what was simulated. Input is the results table
(:func:`wc_vibration.offline.results.read`); nothing is simulated here.
"""

from __future__ import annotations

import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import LogLocator, MaxNLocator, NullFormatter, StrMethodFormatter  # noqa: E402

from ..offline.design_map import column, deflection_limit, surface  # noqa: E402
from .common import save_figure  # noqa: E402

UNITS = {"seat_vdv": "seat VDV [m/s^1.75]", "seat_a_w": "seat a_w [m/s^2]", "t_peak": "T_peak [-]",
         "f_res_hz": "f_res [Hz]", "head_a_w": "head a_w [m/s^2]", "seat_mtvv": "seat MTVV [m/s^2]"}
MAP_METRICS = ("seat_vdv", "seat_a_w", "t_peak", "f_res_hz")


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_")


def _finish(fig, title: str, caption: str, path: Path, bottom: float = 0.05) -> bool:
    """Title, the caption line under the axes, write, close."""
    fig.suptitle(title)
    fig.tight_layout(rect=(0, bottom, 1, 1))
    fig.text(0.01, 0.005, caption, fontsize=7, ha="left", va="bottom", wrap=True)
    save_figure(fig, path)
    return True


def _named(table, set_name: str, occupant: str) -> dict[str, tuple[float, float, str]]:
    """Presets and library cushions of the study: name -> (damping, stiffness, label)."""
    kind, sets, occ = column(table, "cushion_kind"), column(table, "set"), column(table, "occupant")
    mask = ~np.isin(kind, ["grid", "optimum"]) & (sets == set_name) & (occ == occupant)
    out = {}
    for name, c, k, label in zip(column(table, "cushion")[mask], column(table, "damping")[mask],
                                 column(table, "stiffness")[mask], column(table, "cushion_label")[mask]):
        out[str(name)] = (float(c), float(k), str(label))
    return out


def _optimum(table, set_name: str, occupant: str) -> tuple[float, float, float] | None:
    """The simulated refined optimum: damping, stiffness, mean seat VDV over its rides."""
    kind, sets, occ = column(table, "cushion_kind"), column(table, "set"), column(table, "occupant")
    mask = (kind == "optimum") & (sets == set_name) & (occ == occupant) & (column(table, "status") == "ok")
    if not np.any(mask) or "seat_vdv" not in table.column_names:
        return None
    return (float(column(table, "damping")[mask][0]), float(column(table, "stiffness")[mask][0]),
            float(np.mean(column(table, "seat_vdv")[mask].astype(float))))


def design_map(table, set_name: str, occupant: str, path: Path, caption: str) -> bool:
    """Contours of seat VDV, seat a_w, T_peak and f_res over damping x stiffness; False if no grid."""
    planes = [p for p in (surface(table, set_name, occupant, m) for m in MAP_METRICS) if p is not None]
    if not planes:
        return False
    fig, axes = plt.subplots(2, 2, figsize=(11.0, 8.6), dpi=110, squeeze=False)
    named, best = _named(table, set_name, occupant), _optimum(table, set_name, occupant)
    limit = deflection_limit(table, set_name, occupant)
    for ax, plane in zip(axes.flat, planes):
        if limit is not None and limit[1] > plane.stiffness[0]:
            ax.axhspan(plane.stiffness[0], min(limit[1], plane.stiffness[-1]), facecolor="none", hatch="//",
                       edgecolor="0.85", linewidth=0, zorder=3, label=f"sinks > {1e3 * limit[0]:g} mm under the occupant")
        c, k = np.meshgrid(plane.damping, plane.stiffness, indexing="ij")
        filled = ax.contourf(c, k, plane.values, levels=14, cmap="viridis")
        ax.contour(c, k, plane.values, levels=14, colors="k", linewidths=0.3)
        fig.colorbar(filled, ax=ax, label=UNITS.get(plane.metric, plane.metric))
        for (cd, kd, label), (dx, dy, ha, va) in zip(named.values(), _label_places(list(named.values()), plane)):
            ax.plot(cd, kd, "o", color="w", markeredgecolor="k", markersize=5)
            ax.annotate(label, (cd, kd), xytext=(dx, dy), textcoords="offset points", fontsize=6, color="w",
                        ha=ha, va=va)
        i, j = np.unravel_index(int(np.argmin(planes[0].values)), planes[0].values.shape)
        ax.plot(planes[0].damping[i], planes[0].stiffness[j], "x", color="r", markersize=8, clip_on=False,
                label="grid best (unconstrained)")
        if best is not None:
            ax.plot(best[0], best[1], "*", color="r", markeredgecolor="k", markersize=13, clip_on=False,
                    label=f"optimum c4 {best[0]:.0f}, k4 {best[1]:.0f} (seat VDV {best[2]:.3f})")
        ax.set_xscale("log")
        ax.set_yscale("log")
        for axis in (ax.xaxis, ax.yaxis):  # plain numbers at 1, 2, 3, 5 x 10^n; no labels on the minor ticks
            axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 3.0, 5.0)))
            axis.set_major_formatter(StrMethodFormatter("{x:,.0f}"))
            axis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("cushion damping c4 [N*s/m]")
        ax.set_ylabel("cushion stiffness k4 [N/m]")
        title = f"{UNITS.get(plane.metric, plane.metric)}" + (f", mean of {plane.rides} rides"
                                                              if plane.metric.startswith(("seat", "head")) else "")
        ax.set_title(title, fontsize=9)
    handles, labels = axes.flat[0].get_legend_handles_labels()  # one legend for the four maps, outside them
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=7.5, bbox_to_anchor=(0.5, 0.03),
               facecolor="0.8", framealpha=1.0)
    for ax in list(axes.flat)[len(planes):]:
        ax.axis("off")
    return _finish(fig, f"Cushion design map: {set_name}, occupant {occupant}", caption, path, 0.08)


def _label_places(points: list[tuple[float, float, str]], plane) -> list[tuple[int, int, str, str]]:
    """(dx, dy [points], ha, va) for each named cushion's label: right and up by default, to the left near the
    map's right edge, below near its top, and below-left of a point whose label would sit on another's."""
    x0, x1 = np.log10(plane.damping[0]), np.log10(plane.damping[-1])
    y0, y1 = np.log10(plane.stiffness[0]), np.log10(plane.stiffness[-1])
    places, taken = [], []
    for cd, kd, _ in points:
        x, y = (np.log10(cd) - x0) / (x1 - x0), (np.log10(kd) - y0) / (y1 - y0)  # 0..1 across the map
        left, low = x > 0.72, y > 0.93
        if any(abs(x - tx) < 0.15 and abs(y - ty) < 0.05 for tx, ty in taken):
            low = True  # a neighbour's label is there already: go below the point
        taken.append((x, y))
        places.append((-3 if left else 3, -3 if low else 3, "right" if left else "left", "top" if low else "bottom"))
    return places


def rides_figure(table, set_name: str, occupant: str, path: Path, caption: str) -> bool:
    """How often each named cushion is best (lowest seat VDV) across the rides, and its spread of seat VDV."""
    kind, sets, occ, ok = (column(table, n) for n in ("cushion_kind", "set", "occupant", "status"))
    mask = ~np.isin(kind, ["grid", "optimum"]) & (sets == set_name) & (occ == occupant) & (ok == "ok")
    if "seat_vdv" not in table.column_names or not np.any(mask):
        return False
    rides, names = column(table, "excitation")[mask], column(table, "cushion")[mask]
    vdv = column(table, "seat_vdv")[mask].astype(float)
    order = sorted(set(names), key=lambda n: float(np.median(vdv[names == n])))
    if len(set(rides)) < 2 or len(order) < 2:
        return False
    wins = dict.fromkeys(order, 0)
    for ride in sorted(set(rides)):
        sel = rides == ride
        wins[str(names[sel][int(np.argmin(vdv[sel]))])] += 1
    fig, (left, right) = plt.subplots(1, 2, figsize=(11.0, 4.8), dpi=110)
    left.barh(order[::-1], [wins[n] for n in order[::-1]], color="tab:blue")
    left.set_xlabel(f"rides where the cushion has the lowest seat VDV (of {len(set(rides))})")
    left.xaxis.set_major_locator(MaxNLocator(integer=True))  # a count of rides
    right.boxplot([vdv[names == n] for n in order[::-1]], orientation="horizontal", tick_labels=order[::-1])
    right.set_xlabel(UNITS["seat_vdv"])
    for ax in (left, right):
        ax.tick_params(axis="y", labelsize=7)
        ax.grid(True, axis="x", linewidth=0.4)
    return _finish(fig, f"Cushions across the rides of {set_name}, occupant {occupant}", caption, path)


def occupants_figure(table, set_name: str, path: Path, caption: str) -> bool:
    """Seat VDV against the occupant's body mass, per named cushion (mean over the set's rides)."""
    kind, sets, ok = column(table, "cushion_kind"), column(table, "set"), column(table, "status")
    mask = ~np.isin(kind, ["grid", "optimum"]) & (sets == set_name) & (ok == "ok")
    if "seat_vdv" not in table.column_names or len(set(column(table, "occupant")[mask])) < 2:
        return False
    names, mass = column(table, "cushion")[mask], column(table, "body_mass_kg")[mask].astype(float)
    vdv = column(table, "seat_vdv")[mask].astype(float)
    fig, ax = plt.subplots(figsize=(8.0, 5.0), dpi=110)
    styles, markers = ["-", "--", "-.", ":"], ["o", "s", "^", "D", "v", "P", "X", "*"]
    for n, name in enumerate(sorted(set(names))):  # line style and marker as well as colour: equal curves show
        sel = names == name
        xs = np.unique(mass[sel])
        ax.plot(xs, [np.mean(vdv[sel & (mass == x)]) for x in xs], ls=styles[n % 4], marker=markers[n % 8],
                linewidth=1.3, markersize=9 - n, markerfacecolor="none", markeredgewidth=1.3, label=name)
    ax.set_xlabel("occupant body mass [kg] (seated mass / seated fraction, config/model.yaml)")
    ax.set_ylabel(UNITS["seat_vdv"] + ", mean over the rides")
    ax.grid(True, linewidth=0.4)
    ax.legend(fontsize=7)
    return _finish(fig, f"Effect of occupant mass: {set_name}", caption, path)


def plot_study(table, out_dir: str | Path) -> list[Path]:
    """Every figure the results support, written into ``out_dir``; returns the files written."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    version = column(table, "package_version")[0]
    sha = str(column(table, "study_sha256")[0])[:12]
    hours = float(column(table, "hours")[0])
    written = []
    for set_name in dict.fromkeys(column(table, "set").tolist()):
        sel = column(table, "set") == set_name
        rides = sorted(set(column(table, "excitation")[sel]))
        what = (f"{len(rides)} excitation(s) of '{set_name}' ({rides[0]}{', ...' if len(rides) > 1 else ''}); "
                f"8-DOF model of the paper, ISO 2631-1 Wk weighting, health guidance for {hours:g} h/day; "
                f"wc_vibration {version}, study {sha}")
        for occ in dict.fromkeys(column(table, "occupant")[sel].tolist()):
            mass = float(column(table, "body_mass_kg")[sel & (column(table, "occupant") == occ)][0])
            caption = f"Simulated: {what}; occupant {occ} ({mass:.1f} kg body mass)."
            stem = f"{_slug(set_name)}_{_slug(occ)}"
            for kind, draw in (("design_map", design_map), ("rides", rides_figure)):
                path = out_dir / f"{kind}_{stem}.png"
                if draw(table, set_name, occ, path, caption):
                    written.append(path)
        path = out_dir / f"occupants_{_slug(set_name)}.png"
        if occupants_figure(table, set_name, path, f"Simulated: {what}; occupants scaled by seated mass "
                            "(config/model.yaml)."):
            written.append(path)
    return written
