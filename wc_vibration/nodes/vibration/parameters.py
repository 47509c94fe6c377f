"""The vibration node's parameters as one table: name, default, range, unit, whether read-only, description.

The node declares every entry of :data:`PARAMETERS` from here (its descriptor carries the description, the
unit and the range, which rclpy enforces before any callback runs); the cushion values (``cushion.*``) and
Table 1 (``model.*``) are declared beside them with their bounds from ``config/model.yaml``. docs/node.md
holds :func:`markdown_table` between its ``parameters`` markers, and a test keeps the two equal.
rclpy-free.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ...core import calibration as cal
from ...core import weighting as wt
from ...core.inputs import AUTO, INPUT_TYPES, POINTS, auto_point
from ...core.units import G

#: ``input.axis`` values: a sensor axis, or the vertical along gravity (core/gravity.py).
GRAVITY = "gravity"
AXES = ("x", "y", "z", GRAVITY)
#: ``measurement.type`` values: no measured seat input, or its message type.
MEASUREMENT_TYPES = ("none", "imu", "accel")
#: ``input.stamp_source`` values: the message's header stamp, or the node's clock when the sample arrives.
STAMP_SOURCES = ("header", "receipt")
#: ``input.clock`` values: the sensor's sample clock recovered from the stamps (core/clock.py), or the stamps.
CLOCKS = ("recovered", "stamps")
RELIABILITIES = ("best_effort", "reliable")


def input_point(point: str, input_type: str) -> tuple[str, str]:
    """Where the excitation acts, and why: ``input.point`` as given, or for ``auto`` by the rule every command
    follows (:func:`wc_vibration.core.inputs.auto_point`), before any sample, so with no frame_id known."""
    if point != AUTO:
        return point, f"input.point {point}"
    where, why = auto_point(input_type)
    hint = "; input.point ground for a ground excitation" if where == "frame" else ""
    return where, f"input.point auto: {why}{hint}"
FORWARD_AXES = ("x", "y", "z", "-x", "-y", "-z")


@dataclass(frozen=True)
class Param:
    """One parameter: its default gives its type (float: DOUBLE, taking integers and numeric text too)."""

    name: str
    default: Any
    description: str
    unit: str = ""
    low: float | int | None = None
    high: float | int | None = None
    read_only: bool = False
    choices: tuple[str, ...] = ()

    def text(self) -> str:
        """The descriptor's description: what it does, its unit and its choices."""
        unit = f" [{self.unit}]" if self.unit else ""
        choices = f" ({' | '.join(self.choices)})" if self.choices else ""
        return f"{self.description}{unit}{choices}"


PARAMETERS: tuple[Param, ...] = (
    Param("input.type", "imu", "excitation message type", choices=INPUT_TYPES, read_only=True),
    Param("input.point", "auto", "where the excitation acts: auto = the frame for imu, accel and accel_array (a "
          "sensor on the chair), the tire contacts (ground) for displacement", choices=POINTS, read_only=True),
    Param("input.axis", "z", "imu: the vertical: a sensor axis (less input.gravity) or 'gravity' (the reading along "
          "the IMU's orientation when it carries one, else along a tracking gravity estimate; tilted mounts, "
          "ramps; the three axes are then assessed too)", choices=AXES, read_only=True),
    Param("input.forward", "x", "imu with input.axis gravity: the sensor axis closest to the chair's forward "
          "direction (the fore-aft axis of the tri-axial exposure)", choices=FORWARD_AXES, read_only=True),
    Param("input.remove_gravity", True, "imu with a sensor axis: subtract input.gravity from the vertical reading "
          "(an IMU at rest reads +g)", read_only=True),
    Param("input.gravity", G, "gravity", "m/s^2", 0.0, 20.0, read_only=True),
    Param("input.sample_rate_hz", 1000.0, "accel_array: sample rate of the blocks", "Hz", 1.0, 1e6, read_only=True),
    Param("input.stamp_source", "header", "sample time: the message's header.stamp, or the node's clock on "
          "arrival (for sources that do not stamp)", choices=STAMP_SOURCES, read_only=True),
    Param("input.clock", "recovered", "the times the model is integrated on and ~/accel/* are stamped with: the "
          "sensor's sample clock recovered from the stamps (receipt stamps, USB bursts and jitter absorbed; "
          "docs/node.md, The sample clock), or the stamps as they come (a source that does not sample on a "
          "steady clock)", choices=CLOCKS, read_only=True),
    Param("input.clock_settle_s", 1.0, "input.clock recovered: the arrivals a stream whose stamps are not already "
          "on one period is held for while its clock is fitted (at start and after a time jump or a change of "
          "rate); stamps on one period settle after 10 samples", "s", 0.1, 60.0, read_only=True),
    Param("input.max_gap_s", 0.1, "an interval between samples longer than this restarts the model from rest", "s",
          1e-6, 3600.0),
    Param("input.jump_confirm_samples", 10, "samples in a row, in line with each other and arriving over at least "
          "0.25 s, that make a stamp more than input.max_gap_s off the stream a new timeline (a jump back ends "
          "the record); fewer are refused as stamp_out_of_line and the record kept", "", 1, 10000, read_only=True),
    Param("input.qos_reliability", "best_effort", "excitation QoS reliability (best_effort: sensor data)",
          choices=RELIABILITIES, read_only=True),
    Param("input.qos_depth", 100, "excitation QoS history depth", "", 1, 100000, read_only=True),
    Param("output.qos_depth", 100, "history depth of the reliable ~/accel/* and ~/accel_array publishers: how many "
          "samples a subscriber may fall behind (or a lost packet wait for repair) before it misses one; deeper "
          "histories cost latency (1000 gave ~10 ms stalls every ~0.7 s at 1 kHz)", "", 1, 100000, read_only=True),
    Param("output.frame_id", "", "header.frame_id of ~/accel/*: empty = the input's own frame_id (the model's "
          "vertical is the input's z, or the up of input.axis gravity); name a gravity-aligned frame tf knows "
          "to publish in it", read_only=True),
    Param("output.gravity_frame_id", "", "input.axis gravity: header.frame_id of ~/accel/* (their z is along "
          "gravity, not the sensor's z): empty = the input's frame_id with '_gravity' appended (imu_link_gravity); "
          "output.frame_id, when set, wins", read_only=True),
    Param("transmissibility.window_s", 30.0, "sliding window of the estimate", "s", 1.0, 600.0, read_only=True),
    Param("transmissibility.segment_s", 4.0, "Welch segment of the estimate (resolution 1/segment_s Hz)", "s",
          0.25, 60.0, read_only=True),
    Param("transmissibility.overlap", 0.5, "Welch segment overlap", "-", 0.0, 0.95, read_only=True),
    Param("transmissibility.period_s", 1.0, "estimate publication period", "s", 0.05, 60.0, read_only=True),
    Param("transmissibility.fmax_hz", 20.0, "highest frequency of both transmissibility topics", "Hz", 1.0, 500.0,
          read_only=True),
    Param("diagnostics.window_s", 10.0, "the model status reports rejected samples and time jumps of the last this "
          "many seconds (totals since start are kept as values)", "s", 1.0, 3600.0),
    Param("diagnostics.no_input_after_s", 5.0, "the model status turns ERROR when no sample has arrived this long "
          "after start-up (publishers seen and incompatible-QoS events named)", "s", 0.1, 3600.0, read_only=True),
    Param("diagnostics.lost_warn_percent", 1.0, "the model status turns WARN when more than this share of the "
          "samples of the last diagnostics.window_s were lost on the way (counted against the sample clock)", "%",
          0.0, 100.0),
    Param("diagnostics.use_fqn", False, "status names as diagnostic_updater's use_fqn: '/<namespace>/<node>: "
          "<task>' instead of its default '<node>: <task>' (hardware_id is the fully qualified name either way; "
          "the launch file sets it with a namespace, so two chairs keep apart in an aggregator)", read_only=True),
    Param("exposure.weighting", "wk", "ISO 2631-1 frequency weighting of the model's exposure figures",
          choices=tuple(wt.WEIGHTINGS), read_only=True),
    Param("exposure.daily_hours", 0.0, "the daily exposure time: the ISO 2631-1 Annex B health guidance zone, A(8) "
          "and the day's VDV (0: not given, no daily verdict; the times at the level so far to the Directive's "
          "values are published either way)", "h", 0.0, 24.0),
    Param("exposure.reset_on_switch", False, "restart the cumulative exposure on a cushion switch (default: keep "
          "it; figures are also kept per cushion)"),
    Param("measurement.type", "none", "measured seat-pad input on 'measured_seat' (needs input.point frame; the "
          "excitation is then the measured frame, as in ISO 10326-1)", choices=MEASUREMENT_TYPES, read_only=True),
    Param("calibration.window_s", 60.0, "measured transmissibility and fits use the last this many seconds of both "
          "inputs", "s", 1.0, 3600.0, read_only=True),
    Param("calibration.fit", "damping,stiffness", "what ~/calibrate fits: comma-separated damping, stiffness, mass "
          "or Table 1 symbols (c5, k5, ...)"),
    Param("calibration.fmin_hz", cal.DEFAULT_BAND_HZ[0], "lower end of the calibration band (the upper is "
          "transmissibility.fmax_hz)", "Hz", 0.0, 100.0),
    Param("calibration.min_coherence", cal.DEFAULT_MIN_COHERENCE, "bins below this coherence get no weight in "
          "Deviation and fits", "-", 0.0, 1.0),
    Param("calibration.max_deviation_percent", 10.0, "~/calibration is WARN when the fitted Deviation exceeds this",
          "%", 0.0, 1000.0),
    Param("calibration.apply", False, "apply a successful fit as a custom cushion (through the same checks as ros2 "
          "param set)"),
    Param("report.dir", "", "the folder ~/report writes its pages into, given at start-up (empty: "
          "$ROS_HOME/wc_vibration/reports, ~/.ros by default); each page is named after the node and the time, and "
          "none is overwritten", read_only=True),
    Param("report.window_s", 3600.0, "~/report covers the record so far, at most its last this many seconds (kept in "
          "memory: 16 bytes a sample, 40 with the three axes: 144 MB for an hour of three axes at 1 kHz)", "s", 1.0, 86400.0, read_only=True),
    Param("report.cushions", "all", "the cushions ~/report predicts: all, or comma-separated names", read_only=True),
    Param("calibration.auto_period_s", 0.0, "refit every this many seconds and report the drift against the first "
          "fit; 0 = off", "s", 0.0, 86400.0, read_only=True),
)


def get(name: str) -> Param:
    """The table entry called ``name``."""
    return next(p for p in PARAMETERS if p.name == name)


def _range(p: Param) -> str:
    if p.low is None:
        return ", ".join(p.choices) if p.choices else ""
    return f"{p.low:g} – {p.high:g}"


def markdown_table() -> str:
    """The table as docs/node.md shows it (one row per parameter, in declaration order)."""
    rows = ["| parameter | default | range | unit | read-only | what it does |", "|---|---|---|---|---|---|"]
    for p in PARAMETERS:
        default = str(p.default).lower() if isinstance(p.default, bool) else f"{p.default:g}" \
            if isinstance(p.default, float) else str(p.default)
        rows.append(f"| `{p.name}` | {default} | {_range(p)} | {p.unit} | {'yes' if p.read_only else ''} | "
                    f"{p.description} |")
    return "\n".join(rows)
