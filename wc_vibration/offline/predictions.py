"""Predicted cushion figures with their intervals, rank groups and the band the model was validated in.

A predicted seat figure rests on a model whose parameters are uncertain: which cushion values (Table 2, the
*simulation* set, or those that reproduce Table 4's measurements, the *measured* set, which rank the cushions
almost oppositely), which occupant (a stated mass is known to a tolerance; without one, anyone in a population
range may sit on the cushion) and, for a calibrated cushion, its fitted values. :func:`predict` evaluates every
cushion on every combination (sets x occupant at the low end, as stated and at the high end x the calibrated
cushion's interval corners) and gives each row, beside its nominal figures (the chosen set, the stated
occupant), the envelope of its seat VDV and a_w over them: ``seat_vdv_ci``, ``seat_a_w_ci`` [low, high].

Cushions whose seat-VDV envelopes overlap are not distinguishable on this ride and share a rank group
(walking the rows by nominal seat VDV, a row joins the group of the row before it when its envelope overlaps
that group's first row's; otherwise it opens the next group). A change from the current cushion is given only
where the two envelopes do not overlap.

The model was compared with measurements over 0-20 Hz (the paper's band; its transmissibility above it is the
asymptote c4 / (c4 + c5)). Where more of the input's Wk-weighted power than ``max_outside_fraction`` lies
outside the validated band (config/model.yaml ``validated_band``), no cushion is ranked.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..core import cushions, occupants
from ..core.config import load_yaml
from ..core.errors import ConfigError
from ..recordings import Record


@dataclass(frozen=True)
class Band:
    """The band the model was validated in [Hz] and the largest share of weighted power allowed outside it."""

    low_hz: float
    high_hz: float
    max_outside_fraction: float


def validated_band() -> Band:
    """config/model.yaml ``validated_band``."""
    raw = load_yaml("model.yaml").get("validated_band") or {}
    try:
        low, high = (float(v) for v in raw["band_hz"])
        return Band(low, high, float(raw["max_outside_fraction"]))
    except (KeyError, TypeError, ValueError) as err:
        raise ConfigError(f"config/model.yaml 'validated_band' needs band_hz and max_outside_fraction ({err})") \
            from None


def occupant_range(occupant: occupants.Occupant | None) -> tuple[occupants.Occupant, occupants.Occupant,
                                                                 occupants.Occupant]:
    """(low, as stated, high) occupants: a stated seated mass +- ``stated_mass_uncertainty`` (a fraction), or
    for none stated the paper's occupant within ``population_body_mass_kg`` (config/model.yaml ``occupant``)."""
    raw = load_yaml("model.yaml").get("occupant") or {}
    try:
        spread = float(raw["stated_mass_uncertainty"])
        low_kg, high_kg = (float(v) for v in raw["population_body_mass_kg"])
    except (KeyError, TypeError, ValueError) as err:
        raise ConfigError("config/model.yaml 'occupant' needs stated_mass_uncertainty and population_body_mass_kg "
                          f"({err})") from None
    if occupant is None:
        return (occupants.occupant("population_low", body_mass_kg=low_kg), occupants.paper(),
                occupants.occupant("population_high", body_mass_kg=high_kg))
    low, high = occupants.seated_mass_bounds()
    seated = occupant.seated_mass_kg
    return (occupants.occupant("stated_low", seated_mass_kg=max(low, seated * (1 - spread))), occupant,
            occupants.occupant("stated_high", seated_mass_kg=min(high, seated * (1 + spread))))


def band_shares(record: Record, band: Band) -> dict:
    """The shares of the record's Wk-weighted power below and above ``band`` (Welch, 4 s segments, per piece).

    Returns ``{"below_fraction", "above_fraction", "outside_fraction", "band_hz"}``.
    """
    import scipy.signal

    from .comparison import weighted

    x = weighted(record, "wk").values
    fs = record.rate_hz
    total = below = above = 0.0
    for part in record.pieces():
        piece = x[part]
        if piece.size < 16:
            continue
        f, p = scipy.signal.welch(piece - piece.mean(), fs, nperseg=min(piece.size, int(4 * fs)))
        weight = piece.size
        total += weight * float(np.sum(p))
        below += weight * float(np.sum(p[f < band.low_hz]))
        above += weight * float(np.sum(p[f > band.high_hz]))
    if total <= 0:
        return {"below_fraction": None, "above_fraction": None, "outside_fraction": None,
                "band_hz": [band.low_hz, band.high_hz]}
    return {"below_fraction": below / total, "above_fraction": above / total, "outside_fraction": (below + above)
            / total, "band_hz": [band.low_hz, band.high_hz]}


def _variant(cushion: cushions.Cushion, cushion_set: str) -> cushions.Cushion:
    by_set = {c.source: c for c in cushions.in_every_set(cushion)}
    return by_set.get(f"config/{cushions.SETS[cushion_set]}", cushion)


def predict(record: Record, names: Sequence[cushions.Cushion], point: str | None, input_type: str, hours: float,
            *, recorded_on: cushions.Cushion | None = None, occupant: occupants.Occupant | None = None,
            cushion_set: str = cushions.DEFAULT_SET, current: str | None = None,
            alternatives: Mapping[str, Sequence[cushions.Cushion]] | None = None, placement: str = "unknown",
            option: str = "--recorded-on") -> dict:
    """Every cushion's figures on ``record`` (:func:`~wc_vibration.offline.comparison.figures`) with their
    envelopes, rank groups, the change from ``current`` and the validated band (the module docstring).

    Parameters
    ----------
    names
        The cushions, as the chosen set has them.
    recorded_on
        The cushion a frame record was made on: each variant drives through it as that variant has it.
    placement, option
        Where the sensor was (``seat``: the record is inverted through ``recorded_on``'s seat) and the option
        the notes name for ``recorded_on`` (:func:`~wc_vibration.offline.comparison.drive`).
    alternatives
        Further values of a cushion (by name) that the envelope spans, e.g. a calibrated cushion's interval
        corners.

    Returns
    -------
    dict
        ``point``, ``recorded_on``, ``notes`` (of the nominal drive), ``band`` (:func:`band_shares` and
        ``outside_validated_band``), ``uncertainty`` (what the envelopes span) and ``rows`` sorted by nominal
        seat VDV.
    """
    from . import comparison

    band = validated_band()
    shares = band_shares(record, band)
    outside = shares["outside_fraction"] is not None and shares["outside_fraction"] > band.max_outside_fraction
    people = occupant_range(occupant)
    nominal_person = people[1]
    envelopes: dict[str, list[tuple[float, float]]] = {c.name: [] for c in names}
    rows: dict[str, dict] = {}
    nominal_how = None
    for set_name in cushions.SETS:
        for person in people:
            overrides = person.overrides() or None
            through = None if recorded_on is None else _variant(recorded_on, set_name)
            how = comparison.drive(record, point, input_type, through, overrides, placement, option)
            is_nominal = set_name == cushion_set and person is nominal_person
            if is_nominal:
                nominal_how = how
            for cushion in names:
                variants = [_variant(cushion, set_name), *((alternatives or {}).get(cushion.name, ()))]
                for i, variant in enumerate(variants):
                    f = comparison.figures(how.excitation, variant, how.point, how.input_type, hours,
                                           overrides=overrides)
                    envelopes[cushion.name].append((f["seat_vdv"], f["seat_a_w"]))
                    if is_nominal and i == 0:
                        rows[cushion.name] = f
    out_rows = sorted(rows.values(), key=lambda r: (r["seat_vdv"], r["seat_a_w"]))
    targets = load_yaml("reference.yaml")
    for row in out_rows:
        values = np.array(envelopes[row["cushion"]])
        row["seat_vdv_ci"] = [float(values[:, 0].min()), float(values[:, 0].max())]
        row["seat_a_w_ci"] = [float(values[:, 1].min()), float(values[:, 1].max())]
        row["cushion_set"] = cushion_set
        row["outside_validated_band"] = bool(outside)
        simulated = targets["table4_simulated"].get(row["cushion"])
        measured = targets["table4_measured"].get(row["cushion"])
        row["table4"] = None if measured is None else {
            "simulated": {"f_res_hz": simulated["f_res_hz"], "t_peak": simulated["t_peak"]},
            "measured": {"f_res_hz": measured["f_res_hz"], "t_peak": measured["t_peak"]}}
    _rank(out_rows, outside)
    _changes(out_rows, current)
    return {"point": nominal_how.point, "recorded_on": nominal_how.recorded_on, "notes": list(nominal_how.notes),
            "band": {**shares, "max_outside_fraction": band.max_outside_fraction, "outside_validated_band": outside},
            "uncertainty": {"cushion_sets": list(cushions.SETS), "cushion_set": cushion_set,
                            "occupants_seated_kg": [p.seated_mass_kg for p in people],
                            "occupants_body_kg": [p.body_mass_kg for p in people],
                            "occupant_stated": occupant is not None,
                            "calibrated": sorted(alternatives or {})},
            "table4": table4_summary(targets), "rows": out_rows}


def table4_summary(targets: Mapping | None = None) -> dict:
    """The model's Table 4 error (simulated against measured: the largest and mean |difference|) beside the
    measured spread between the cushions (largest - smallest), for f_res [Hz] and T_peak [-]."""
    targets = targets or load_yaml("reference.yaml")
    sim, meas = targets["table4_simulated"], targets["table4_measured"]
    out = {}
    for key in ("f_res_hz", "t_peak"):
        errors = [abs(sim[n][key] - meas[n][key]) for n in meas]
        values = [meas[n][key] for n in meas]
        out[key] = {"largest_error": max(errors), "mean_error": sum(errors) / len(errors),
                    "measured_spread": max(values) - min(values)}
    return out


def overlap(a: Sequence[float], b: Sequence[float]) -> bool:
    """Whether the intervals [a0, a1] and [b0, b1] share a point."""
    return a[0] <= b[1] and b[0] <= a[1]


def _rank(rows: list[dict], outside: bool) -> None:
    group, first = 0, None
    for rank, row in enumerate(rows, start=1):
        if outside:
            row["rank"] = row["rank_group"] = None
            continue
        if first is None or not overlap(first["seat_vdv_ci"], row["seat_vdv_ci"]):
            group, first = group + 1, row
        row["rank"] = rank
        row["rank_group"] = group


def _changes(rows: list[dict], current: str | None) -> None:
    base = next((r for r in rows if r["cushion"] == current), None)
    for row in rows:
        row["vdv_change_percent"] = row["a_w_change_percent"] = None
        if base is None or row is base:
            row["change_note"] = None if base is None else "the current cushion"
            continue
        if row["outside_validated_band"]:
            row["change_note"] = "not given: the input lies outside the model's validated band"
        elif overlap(row["seat_vdv_ci"], base["seat_vdv_ci"]):
            row["change_note"] = "within the interval: not distinguishable from the current cushion on this ride"
        else:
            row["vdv_change_percent"] = 100.0 * (row["seat_vdv"] / base["seat_vdv"] - 1.0)
            row["a_w_change_percent"] = 100.0 * (row["seat_a_w"] / base["seat_a_w"] - 1.0)
            row["change_note"] = None


def describe(result: dict) -> list[str]:
    """What the intervals span and what the ranking rests on, as lines for a terminal or a page."""
    u, band = result["uncertainty"], result["band"]
    low, mid, high = u["occupants_body_kg"]
    who = (f"the stated occupant ({mid:.0f} kg body mass) +- {100 * (high / mid - 1):.0f} %" if u["occupant_stated"]
           else f"no occupant stated: the paper's ({mid:.1f} kg) and the population range {low:.0f}-{high:.0f} kg")
    lines = [f"figures of the {u['cushion_set']} cushion set (Table 2 as published)" if u["cushion_set"] == "simulation"
             else f"figures of the {u['cushion_set']} cushion set (the c4/k4 that reproduce Table 4's measured peaks)",
             f"interval: the lowest and highest seat VDV over both cushion sets (simulation: Table 2; measured: "
             f"Table 4's measured peaks) x {who}"
             + (" x the calibrated cushion's 95 % interval" if u["calibrated"] else "")
             + "; cushions whose intervals overlap share a group: not distinguishable on this ride"]
    share = band["outside_fraction"]
    if share is not None:
        where = (f"{100 * band['above_fraction']:.1f} % of the input's Wk-weighted power is above "
                 f"{band['band_hz'][1]:g} Hz and {100 * band['below_fraction']:.1f} % below {band['band_hz'][0]:g} Hz")
        if band["outside_validated_band"]:
            lines.append(f"outside the model's validated band: {where} (more than {100 * band['max_outside_fraction']:.0f}"
                         f" % outside {band['band_hz'][0]:g}-{band['band_hz'][1]:g} Hz, where the paper compared it "
                         "with measurements); the cushions are not ranked: their difference there is the model's "
                         "high-frequency asymptote c4 / (c4 + c5), not a measured cushion property")
        else:
            lines.append(f"validated band: {where} (ranked: at most {100 * band['max_outside_fraction']:.0f} % may lie "
                         "outside)")
    return lines
