"""The two cushion parameter sets: Table 2 (simulation) and the one that reproduces Table 4's measured columns."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest
import yaml

from harness import REPO, run_cli
from wc_vibration.core import cushions
from wc_vibration.core.config import load_yaml
from wc_vibration.core.errors import ConfigError
from wc_vibration.core.frequency import seat_transmissibility

MEASURED = load_yaml("reference.yaml")["table4_measured"]
#: A fine grid, searched without find_peak's refinement: an independent reading of each curve's peak.
GRID = np.arange(0.5, 20.0, 0.0005)


def _peak(cushion: cushions.Cushion) -> tuple[float, float]:
    t = seat_transmissibility(cushion.parameters(), GRID)
    i = int(np.argmax(t))
    return float(GRID[i]), float(t[i])


def test_measured_set_reproduces_table4_measured_where_reachable():
    measured = cushions.presets("measured")
    assert list(measured) == list(cushions.presets())
    reached = []
    for name, cushion in measured.items():
        f, t = _peak(cushion)
        target = MEASURED[name]
        close = abs(f - target["f_res_hz"]) <= 0.05 and abs(t - target["t_peak"]) <= 0.02
        assert cushion.provenance["reproduces_measured"] is close, (name, f, t)
        if close:
            reached.append(name)
        else:  # flagged with the reason, never a silent number
            assert "nearest reachable" in cushion.provenance["reason"]
    assert len(reached) == 5
    # the T_peak below 1 (Jay J2, 0.99) is out of any cushion's reach; Vector's 1.01 out of the plausible range
    assert set(measured) - set(reached) == {"jay_j2_deep_contour", "vector_with_vicair"}
    assert "below 1" in measured["jay_j2_deep_contour"].provenance["reason"]
    # the order of T_peak is the measured order (pairs measured alike, 1.16/1.16 and 1.18/1.18, aside)
    peaks = {name: _peak(c)[1] for name, c in measured.items()}
    for a, b in itertools.combinations(MEASURED, 2):
        if MEASURED[a]["t_peak"] != MEASURED[b]["t_peak"]:
            assert (peaks[a] < peaks[b]) == (MEASURED[a]["t_peak"] < MEASURED[b]["t_peak"]), (a, b)
    # c4 and k4 within 3x of the range of Table 2's cushions (the plausible range)
    table2 = cushions.presets().values()
    for cushion in measured.values():
        assert min(c.damping for c in table2) / 3 <= cushion.damping <= 3 * max(c.damping for c in table2)
        assert min(c.stiffness for c in table2) / 3 <= cushion.stiffness <= 3 * max(c.stiffness for c in table2)


def test_simulation_set_is_table2_and_ranks_against_the_measurements():
    table2 = cushions.presets("simulation")
    assert table2 == cushions.presets()
    sim = {n: _peak(c)[1] for n, c in table2.items()}
    ranks = lambda d: np.argsort(np.argsort([d[n] for n in MEASURED]))  # noqa: E731
    rho = np.corrcoef(ranks(sim), ranks({n: MEASURED[n]["t_peak"] for n in MEASURED}))[0, 1]
    assert rho < 0  # the Spearman -0.40: Table 2 ranks the cushions against their measured order


def test_transmissibility_json_carries_the_measured_pair():
    out = run_cli(["transmissibility", "--cushion", "all", "--cushion-set", "measured", "--json"])
    assert out.returncode == 0, out.stderr
    rows = {r["cushion"]: r for r in json.loads(out.stdout)}
    for name, row in rows.items():
        assert row["cushion_set"] == "measured"
        assert row["measured_f_res_hz"] == MEASURED[name]["f_res_hz"]
        assert row["measured_t_peak"] == MEASURED[name]["t_peak"]
        if row["reproduces_measured"]:
            assert abs(row["f_res_hz"] - row["measured_f_res_hz"]) <= 0.05
            assert abs(row["t_peak"] - row["measured_t_peak"]) <= 0.02
    assert sum(r["reproduces_measured"] for r in rows.values()) == 5
    simulation = json.loads(run_cli(["transmissibility", "--cushion", "all", "--json"]).stdout)
    assert not any(r["reproduces_measured"] for r in simulation)  # Table 2 gives the simulated columns
    custom = json.loads(run_cli(["transmissibility", "--damping", "900", "--stiffness", "90000", "--json"]).stdout)
    assert custom[0]["measured_t_peak"] is None and custom[0]["reproduces_measured"] is None


def test_the_shipped_set_is_what_the_rule_derives(tmp_path):
    out = run_cli(["calibrate", "--paper", "--write-set", tmp_path / "set.yaml"])
    assert out.returncode == 0, out.stderr
    assert "5 of 7" in out.stdout
    derived = yaml.safe_load((tmp_path / "set.yaml").read_text())["presets"]
    shipped = cushions.presets("measured")
    for name, entry in derived.items():
        assert entry["damping"] == pytest.approx(shipped[name].damping, rel=2e-3)
        assert entry["stiffness"] == pytest.approx(shipped[name].stiffness, rel=2e-3)


def test_an_unknown_set_is_refused():
    with pytest.raises(ConfigError, match="unknown cushion set 'table9'; valid: simulation, measured"):
        cushions.presets("table9")
    out = run_cli(["transmissibility", "--cushion-set", "table9"])
    assert out.returncode == 2 and "invalid choice: 'table9'" in out.stderr


def test_a_preset_in_every_set_and_a_library_cushion_as_it_is():
    roho = cushions.get("roho_high_profile")
    both = cushions.in_every_set(roho)
    assert [c.damping for c in both] == [834.0, cushions.presets("measured")["roho_high_profile"].damping]
    assert cushions.in_every_set(cushions.presets("measured")["roho_high_profile"]) == both
    own = cushions.Cushion("mine", "mine", 900.0, 90000.0, 1.5, source="lib.yaml")
    assert cushions.in_every_set(own) == [own]


def test_the_documented_measured_set_is_the_shipped_one():
    """docs/calibration.md's table of the measured set holds the shipped c4 and k4 (to its rounding)."""

    text = (REPO / "docs" / "calibration.md").read_text(encoding="utf-8")
    section = text[text.index("## The two cushion parameter sets"):text.index("**A shared occupant adjustment")]
    measured = cushions.presets("measured")
    by_label = {c.label: c for c in measured.values()}
    rows = [line.split("|")[1:4] for line in section.splitlines() if line.startswith("| ") and
            line.split("|")[1].strip() in by_label]
    assert len(rows) == 7
    for label, c4, k4 in rows:
        cushion = by_label[label.strip()]
        assert float(c4.replace(",", "")) == pytest.approx(cushion.damping, abs=0.5)
        assert float(k4.replace(",", "")) == pytest.approx(cushion.stiffness, abs=0.5)
