"""The measured cushion set written to a file (``wc-vibration calibrate --paper --write-set FILE``)."""

from __future__ import annotations

import os
from pathlib import Path

import yaml

from ..core import cushion_sets, cushions
from ..core.config import load_yaml

HEADER = """\
# The *measured* cushion parameter set: for each cushion of Table 2, the c4 [N*s/m] and k4 [N/m] that reproduce
# the paper's measured Table 4 pair (f_res [Hz], T_peak [-]; config/reference.yaml table4_measured), Table 1's
# occupant unchanged, m4 as Table 2. The rule (wc_vibration/core/cushion_sets.py, docs/calibration.md): the
# measured pair within 0.05 Hz and 0.02 with the least change from Table 2 in log space, c4 and k4 within 3x of
# the range of the seven Table 2 cushions. Where the pair is out of reach there, the cushion carries the nearest
# reachable values with reproduces_measured: false and the reason. provenance.model is the model's own peak with
# these values (T_seat over 0.5-20 Hz).
# Written by: wc-vibration calibrate --paper --write-set config/cushions_measured.yaml (do not edit by hand).
"""


def build() -> dict:
    """The file's content: ``presets`` with each cushion's values and provenance."""
    table2 = cushions.presets(cushions.DEFAULT_SET)
    measured = load_yaml("reference.yaml")["table4_measured"]
    fitted = cushion_sets.derive({n: c.parameters() for n, c in table2.items()}, measured)
    out = {}
    for name, cushion in table2.items():
        fit = fitted[name]
        provenance = {
            "table2": {"damping": cushion.damping, "stiffness": cushion.stiffness},
            "measured": {"f_res_hz": float(measured[name]["f_res_hz"]), "t_peak": float(measured[name]["t_peak"])},
            "model": {"f_res_hz": round(fit["f_res_hz"], 4), "t_peak": round(fit["t_peak"], 4)},
            "reproduces_measured": fit["reproduces_measured"],
        }
        if "reason" in fit:
            provenance["reason"] = fit["reason"]
        out[name] = {"label": cushion.label, "damping": round(fit["damping"], 1),
                     "stiffness": round(fit["stiffness"], 0), "mass": cushion.mass, "provenance": provenance}
    return {"presets": out}


def write(path: str | os.PathLike[str]) -> dict:
    """Write :func:`build` to ``path`` (YAML with the header); returns what was written."""
    data = build()
    Path(path).write_text(HEADER + yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return data
