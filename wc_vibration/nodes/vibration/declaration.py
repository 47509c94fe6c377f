"""The vibration node's parameters declared from their one table (:mod:`.parameters`), and the settings fixed at
start-up that every part reads (:class:`Settings`).

Every descriptor carries the description, the unit and the range, which rclpy enforces before any callback
runs; the cushion values (``cushion.*``) and Table 1 (``model.*``) are declared with their bounds from
config/model.yaml.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node

from ...core import cushions
from ...core.config import load_yaml
from ...core.errors import WcVibrationError
from ...core.inputs import kind_of
from ...core.model import UNITS, bounds_from_config
from . import cushion_params as cp
from . import live_calibration as lc
from . import parameters
from ..parameter_requests import as_declared_types

#: Parameters whose value must be one of their choices (rclpy checks ranges, not choices).
CHOSEN = ("input.type", "input.point", "input.axis", "input.forward", "input.stamp_source", "input.clock",
          "input.qos_reliability", "measurement.type", "exposure.weighting")


@dataclass(frozen=True)
class Settings:
    """What is fixed for the node's life (read-only parameters), checked together at start-up."""

    input_type: str
    kind: str  # acceleration | displacement (core/inputs.kind_of)
    point: str  # ground | frame
    point_reason: str
    measurement: str  # none | imu | accel
    status_prefix: str  # diagnostic status names: '<node>' or, with diagnostics.use_fqn, '/<ns>/<node>'


def descriptor(description: str, *, low: float | None = None, high: float | None = None,
               read_only: bool = False, choices: tuple[str, ...] = ()) -> ParameterDescriptor:
    """A parameter's descriptor: its description, range (which rclpy enforces) and, for a parameter with choices,
    ``additional_constraints`` naming them (what ``ros2 param describe`` prints under "Additional constraints")."""
    out = ParameterDescriptor(description=description, read_only=read_only,
                              additional_constraints=f"one of: {', '.join(choices)}" if choices else "")
    if isinstance(low, int) and isinstance(high, int):
        out.integer_range = [IntegerRange(from_value=low, to_value=high, step=1)]
    elif low is not None and high is not None:
        out.floating_point_range = [FloatingPointRange(from_value=float(low), to_value=float(high), step=0.0)]
    return out


def start_up_overrides(node: Node) -> dict[str, Any]:
    """The values ``-p`` and params files gave at start-up, ``{name: Parameter}``. rclpy keeps them in the private
    ``Node._parameter_overrides`` and has no public accessor; this is the one place that reads it."""
    overrides = getattr(node, "_parameter_overrides", None)
    return overrides if isinstance(overrides, dict) else {}


def declare(node: Node) -> tuple[Settings, set[str], dict[str, cushions.Cushion]]:
    """Declare every parameter on ``node``; the start-up settings (checked: WcVibrationError naming the value),
    the names of the floating-point parameters (which take integers too) and the cushions of ``cushion.library``
    and ``cushion.set`` (read once)."""
    doubles: set[str] = set()
    overrides = start_up_overrides(node)

    def declare_double(name: str, default: float, desc: ParameterDescriptor) -> None:
        doubles.add(name)
        if name in overrides:  # an integer given for a double: as the double it means
            overrides[name] = as_declared_types([overrides[name]], {name})[0]
        node.declare_parameter(name, float(default), desc)

    model = load_yaml("model.yaml")
    bounds = bounds_from_config()
    node.declare_parameter(cp.LIBRARY, "", ParameterDescriptor(
        description="user cushion library file(s) (the form of config/cushions.yaml; a path or a list of paths): "
                    "their cushions are cushion.preset names too; setting it at run time reads the files again",
        dynamic_typing=True))
    node.declare_parameter(cp.SET, cushions.DEFAULT_SET, descriptor(
        "the presets' parameter set: simulation (Table 2, the paper's model as published) or measured (the c4/k4 "
        "that reproduce Table 4's measured f_res and T_peak; docs/calibration.md); setting it at run time gives "
        "the preset in use that set's values", choices=tuple(cushions.SETS)))
    catalog = cushions.catalog(cp.library_paths(node.get_parameter(cp.LIBRARY).value),
                               node.get_parameter(cp.SET).value)
    default = cushions.get(cushions.default_preset())
    node.declare_parameter(cp.PRESET, default.name, descriptor(
        f"cushion preset ({', '.join(catalog)}) or 'custom'; a preset sets the three cushion values",
        choices=(*catalog, cp.CUSTOM)))
    for name, key, symbol in (("cushion.damping", "damping", "c4"), ("cushion.stiffness", "stiffness", "k4"),
                              ("cushion.mass", "mass", "m4")):
        low, high = bounds.for_symbol(symbol)
        declare_double(name, getattr(default, key), descriptor(
            f"cushion {key} [{UNITS[symbol[0]]}] ({symbol}); setting it makes the preset 'custom'; "
            f"bounds from config/model.yaml", low=low, high=high))
    table1 = {**model["masses"], **model["damping"], **model["stiffness"]}
    for name, symbol in cp.MODEL_PARAMS.items():
        low, high = bounds.for_symbol(symbol)
        declare_double(name, table1[symbol], descriptor(
            f"Table 1 value {symbol} [{UNITS[symbol[0]]}]; bounds from config/model.yaml", low=low, high=high))
    for param in parameters.PARAMETERS:  # the table: descriptors with the unit, choices and range
        desc = descriptor(param.text(), low=param.low, high=param.high, read_only=param.read_only,
                          choices=param.choices)
        if isinstance(param.default, float):
            declare_double(param.name, param.default, desc)
        else:
            node.declare_parameter(param.name, param.default, desc)
    return settings_of(node), doubles, catalog


def settings_of(node: Node) -> Settings:
    """The start-up settings of a node whose parameters are declared, checked together."""
    value = lambda name: node.get_parameter(name).value  # noqa: E731 - a short reader
    for name in CHOSEN:
        choices = parameters.get(name).choices
        if value(name) not in choices:
            raise WcVibrationError(f"{name} {value(name)!r} unknown; valid: {', '.join(choices)}")
    input_type = value("input.type")
    point, reason = parameters.input_point(value("input.point"), input_type)
    measurement = value("measurement.type")
    if measurement != "none" and (point != "frame" or input_type not in ("imu", "accel")):
        raise WcVibrationError(
            f"measurement.type {measurement} needs input.point frame and input.type imu or accel (got "
            f"{point}, {input_type}): the measured transmissibility is seat over frame, so the "
            "excitation must be the measured frame acceleration")
    lc.fit_names(value("calibration.fit"))
    prefix = node.get_fully_qualified_name() if value("diagnostics.use_fqn") else node.get_name()
    return Settings(input_type, kind_of(input_type), point, reason, measurement, prefix)
