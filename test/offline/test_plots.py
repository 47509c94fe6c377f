"""What the figures draw: one quantity per axis, cushion labels, one colour per cushion, a caption."""

from __future__ import annotations

import numpy as np
import yaml
from matplotlib.colors import to_rgba

from wc_vibration.offline import comparison
from wc_vibration.core import profiles
from wc_vibration.plots.comparison import comparison_figure


def test_comparison_figure_has_one_quantity_per_axis_and_one_colour_per_cushion(tmp_path):
    path = tmp_path / "course.yaml"
    path.write_text(yaml.safe_dump({"course": {"name": "small", "seed": 4, "rate_hz": 200.0}, "segments": [
        {"name": "concrete", "surface": "B", "length_m": 58}, {"name": "sill", "obstacle": "threshold", "length_m": 2}]}))
    exc = comparison.course_excitation(profiles.load_course(path))  # a minute: the bands and the zone apply
    rows = comparison.compare(exc, ["meridian_wave", "comfort_mate_foam", "roho_low_profile"], daily_hours=4.0)
    fig = comparison_figure(rows, "course small; Wk; 4 h/day")
    bars, curves = fig.axes[:4], fig.axes[4]
    assert len(fig.axes) == 5  # no twin axes: every quantity has an axis of its own
    assert len({tuple(np.round(ax.get_position().bounds, 6)) for ax in fig.axes}) == 5
    xlabels = [ax.get_xlabel() for ax in bars]
    assert xlabels == ["seat VDV [m/s^1.75]", "seat a_w [m/s²]", "daily seat VDV, 4 h [m/s^1.75]", "head a_w [m/s²]"]
    ranked = [f"{r['rank']}. {r['label']}" for r in rows]
    ticks = sorted(zip(bars[0].get_yticks(), (t.get_text() for t in bars[0].get_yticklabels())), reverse=True)
    assert [text for _, text in ticks] == ranked  # labels, not ids, in rank order
    keys = ["seat_vdv", "seat_a_w", "daily_vdv", "head_a_w"]
    colours = None
    for ax, key in zip(bars, keys):
        patches = list(ax.containers[0])  # the bars (the shaded bands are patches too)
        assert [p.get_width() for p in patches] == [r[key] for r in rows]
        mine = [p.get_facecolor() for p in patches]
        colours = colours or mine
        assert mine == colours  # the same colour for a cushion in every panel
    assert len(set(colours)) == len(rows)
    lines = {line.get_label(): to_rgba(line.get_color()) for line in curves.get_lines()}
    assert [lines[label] for label in ranked] == colours
    comfort = [t.get_text().strip() for t in bars[1].texts]  # the comfort band beside the a_w it comes from
    assert comfort == [r["comfort"] for r in rows] and not bars[0].texts
    assert any(t.get_text() == "course small; Wk; 4 h/day" for t in fig.texts)
    assert curves.get_title().endswith("cushion values: simulation set (Table 2 as published); ranked by seat VDV")


def test_the_ranking_figure_says_which_cushion_values_it_rests_on():
    """Table 2's values and Table 4's measured peaks rank the cushions almost oppositely: the curves' title names
    the set the rows come from (read from the cushions themselves where a row does not say) and how the cushions
    are placed."""
    from wc_vibration.core import cushions
    from wc_vibration.plots.comparison import resting_on

    measured = cushions.presets("measured")["roho_high_profile"]
    assert resting_on([{"cushion": "x", "cushion_object": measured, "rank_group": 1}]) == (
        "cushion values: measured set (the c4/k4 that reproduce Table 4's measured peaks); groups of seat VDV "
        "(intervals over both sets that overlap share a group)")
    assert resting_on([{"cushion": "meridian_wave", "rank": 1}]) == \
        "cushion values: simulation set (Table 2 as published); ranked by seat VDV"
    own = cushions.Cushion("mine", "Mine", 1500.0, 60000.0, measured.mass, source="lib.yaml")
    assert resting_on([{"cushion": "mine", "cushion_object": own, "rank": 1}]) == \
        "cushion values: library lib.yaml; ranked by seat VDV"
