"""The vibration node's cushion and model switching: the parameter callbacks that expand a preset, check the
model a request would give and switch to it (rclpy's pre-set, on-set and post-set callbacks).

Every model a request needs (state space, poles, peak, curve) is built and checked in the on-set callback, so a
refused request changes nothing and the post-set callback only assigns. Every callback refuses or logs instead of
raising: rclpy does not catch what a post-set callback raises, and whatever escapes a callback would end the
executor and the node with it. The rules themselves are rclpy-free (:mod:`.cushion_params`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

from ...core import cushions
from ...core.errors import WcVibrationError
from . import cushion_params as cp
from . import live_calibration as lc
from .declaration import Settings, start_up_overrides
from ..parameter_requests import as_declared_types

#: The model curve's frequency step [Hz] (~/transmissibility/model).
CURVE_STEP_HZ = 0.05


class Switching:
    """The cushion catalogue and the model requests of a node; registered on ``node`` before its parameters are
    declared. ``on_switch(model)`` and ``on_applied(parameters)`` are called once a request is accepted (set
    by the node's wiring; nothing is switched before :meth:`start`).

    Parameters
    ----------
    node : rclpy.node.Node
        The node whose parameters these are (its ``param``, ``callback_failed`` and logger are used).
    """

    def __init__(self, node: Node) -> None:
        self.node = node
        self.catalog: dict[str, cushions.Cushion] = {}
        self.doubles: set[str] = set()
        self.on_switch: Callable[[cp.Candidate], None] = lambda _model: None
        self.on_applied: Callable[[list[Parameter]], None] = lambda _parameters: None
        self._ready = False
        self._pending: cp.Candidate | None = None  # the checked model of the request being set
        self._pending_catalog: dict[str, cushions.Cushion] | None = None  # a new cushion.library's cushions
        self._notes: dict[str, str] = {}  # {parameter: reason} of the values the preset overrode (take_note)
        self._request_catalog: tuple[Any, dict[str, cushions.Cushion]] | None = None  # (key, its cushions)
        node.add_pre_set_parameters_callback(self._pre_set)
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._post_set)

    def start(self, catalog: dict[str, cushions.Cushion], doubles: set[str], settings: Settings) -> cp.Candidate:
        """The start-up model, by the rule a request at run time follows (cushion_params.resolve): a preset's
        values replace the cushion values not given at start-up; the values are set on the node."""
        self.catalog, self.doubles, self.settings = catalog, doubles, settings
        values = self.owned_values()
        overrides = start_up_overrides(self.node)
        given = {name: values[name] for name in cp.CUSHION_FIELDS if name in overrides}
        resolved, ignored = cp.resolve({cp.PRESET: values[cp.PRESET], **given}, values, self.catalog)
        if values[cp.PRESET] != cp.CUSTOM:
            cushions.get(values[cp.PRESET], self.catalog)  # an unknown name: the error lists the valid ones
            for name in cp.CUSHION_FIELDS:
                if values[name] != resolved[name]:
                    self.node.set_parameters([Parameter(name, value=float(resolved[name]))])
            if ignored:
                self.node.get_logger().warning(cp.preset_note(values[cp.PRESET], ignored))
            values = self.owned_values()
        return cp.build_candidate(values, {}, settings.point, settings.kind, self.model_grid(), self.catalog)

    def ready(self) -> None:
        """From now on requests are checked and switched (before: declarations, judged by their descriptors)."""
        self._ready = True

    def owned_values(self) -> dict[str, Any]:
        return {name: self.node.param(name) for name in cp.OWNED}

    def model_grid(self) -> np.ndarray:
        """The model curve's frequencies [Hz]: 0 to transmissibility.fmax_hz every CURVE_STEP_HZ."""
        fmax = self.node.param("transmissibility.fmax_hz")
        return np.linspace(0.0, fmax, int(fmax / CURVE_STEP_HZ) + 1)

    def cushion_label(self) -> str:
        """The cushion in use: its preset name, or ``custom(c4=..,k4=..,m4=..)``."""
        preset = self.node.param(cp.PRESET)
        if preset != cp.CUSTOM:
            return preset
        p = self.node.param
        return f"custom(c4={p('cushion.damping'):g},k4={p('cushion.stiffness'):g},m4={p('cushion.mass'):g})"

    def current_cushion(self) -> cushions.Cushion:
        """The cushion in use as a :class:`~wc_vibration.core.cushions.Cushion` (a preset, or the values set)."""
        preset = self.node.param(cp.PRESET)
        if preset != cp.CUSTOM:
            return cushions.get(preset, self.catalog)
        p = self.node.param
        return cushions.Cushion(name="custom", label=self.cushion_label(), damping=p("cushion.damping"),
                                stiffness=p("cushion.stiffness"), mass=p("cushion.mass"),
                                source="the node's parameters")

    def take_note(self) -> dict[str, str]:
        """``{parameter name: reason}`` for the values the last request's preset overrode, then forgotten."""
        notes, self._notes = self._notes, {}
        return notes

    def _catalog_key(self, requested: dict[str, Parameter]) -> tuple[Any, str]:
        """(cushion.library, cushion.set) after a request: the requested values, else those in use."""
        p = self.node.param
        library = requested[cp.LIBRARY].value if cp.LIBRARY in requested else p(cp.LIBRARY)
        return library, requested[cp.SET].value if cp.SET in requested else p(cp.SET)

    def _pre_set(self, parameters: list[Parameter]) -> list[Parameter]:
        try:
            parameters = as_declared_types(parameters, self.doubles)
            if not self._ready:
                return parameters
            self._notes = {}
            self._request_catalog = None
            requested = {p.name: p for p in parameters}  # the last of a name wins, as rclpy sets them in order
            table = self.catalog
            if cp.LIBRARY in requested or cp.SET in requested:
                key = self._catalog_key(requested)
                try:
                    table = cushions.catalog(cp.library_paths(key[0]), key[1])
                except WcVibrationError:
                    return parameters  # refused with the reason by _on_set
                self._request_catalog = (key, table)  # read once per request: _on_set takes it from here
                if cp.PRESET not in requested:  # the cushion in use, as the files now define it
                    requested[cp.PRESET] = Parameter(cp.PRESET, value=self.node.param(cp.PRESET))
            given = {name: p.value for name, p in requested.items() if name in cp.CUSHION_GROUP}
            resolved, ignored = cp.resolve(given, self.owned_values(), table)
            for name, value in resolved.items():
                if name not in given or given[name] is not value:
                    requested[name] = Parameter(name, value=float(value) if name in cp.CUSHION_FIELDS else value)
            if ignored:  # logged once the request is accepted (_apply), and answered by the service (take_note)
                note = cp.preset_note(given[cp.PRESET], ignored)
                self._notes = {name.split()[0]: note for name in ignored}
            return list(requested.values())
        except Exception as err:  # noqa: BLE001 - the request goes on unexpanded and is judged by _on_set
            self.node.callback_failed("pre_set", err)
            return parameters

    def _on_set(self, parameters: list[Parameter]) -> SetParametersResult:
        if not self._ready:  # declaration: ranges are checked by the descriptors, the model by start()
            return SetParametersResult(successful=True)
        self._pending = self._pending_catalog = None
        try:
            table = self.catalog
            for p in parameters:
                if p.name == "calibration.fit":
                    lc.fit_names(p.value)  # CalibrationError lists the valid names
            if any(p.name in (cp.LIBRARY, cp.SET) for p in parameters):
                key = self._catalog_key({p.name: p for p in parameters})
                read = self._request_catalog
                # what pre_set could not read (a file, a set) is read again here: its error is the reason
                table = read[1] if read is not None and read[0] == key else \
                    cushions.catalog(cp.library_paths(key[0]), cushions.check_set(key[1]))
                self._pending_catalog = table
            changes = {p.name: p.value for p in parameters
                       if p.name in cp.OWNED and p.value != self.node.param(p.name)}
            preset = next((p.value for p in parameters if p.name == cp.PRESET), self.node.param(cp.PRESET))
            if self._pending_catalog is not None and preset != cp.CUSTOM and preset not in table:
                raise WcVibrationError(
                    f"{cp.LIBRARY}: the cushion in use, {preset!r}, is not a preset nor in the new files; set "
                    f"{cp.PRESET} with it (valid: {', '.join(table)})")
            if not changes:  # nothing owned changes (or only to the values it has): no new model
                return SetParametersResult(successful=True)
            self._pending = cp.build_candidate(self.owned_values(), changes, self.settings.point,
                                               self.settings.kind, self.model_grid(), table)
        except WcVibrationError as err:
            self._pending = self._pending_catalog = None
            self._notes = {}
            return SetParametersResult(successful=False, reason=str(err))
        except Exception as err:  # noqa: BLE001 - an unexpected failure refuses the request
            self._pending = self._pending_catalog = None
            self._notes = {}
            self.node.callback_failed("on_set", err)
            return SetParametersResult(successful=False, reason=f"refused: {type(err).__name__}: {err}")
        return SetParametersResult(successful=True)

    def _post_set(self, parameters: list[Parameter]) -> None:
        if not self._ready:
            return
        try:
            self._apply(parameters)
        except Exception as err:  # noqa: BLE001 - rclpy would let this end the process
            self.node.callback_failed("post_set", err)

    def _apply(self, parameters: list[Parameter]) -> None:
        log = self.node.get_logger()
        for note in dict.fromkeys(self._notes.values()):
            log.warning(note)
        if self._pending_catalog is not None:
            changed = self._pending_catalog != self.catalog
            self.catalog, self._pending_catalog = self._pending_catalog, None
            if changed:
                log.info(f"cushions ({self.node.param(cp.SET)} set) read: {len(self.catalog)} cushions "
                         f"({', '.join(self.catalog)})")
        if self._pending is not None:
            model, self._pending = self._pending, None
            self.on_switch(model)
            params = model.params
            log.info(f"model switched: cushion {self.node.param(cp.PRESET)} "
                     f"(c4 {params['c4']:g} N*s/m, k4 {params['k4']:g} N/m, m4 {params['m4']:g} kg): "
                     f"f_res {model.peak.f_res_hz:.2f} Hz, T_peak {model.peak.t_peak:.3f}")
        self.on_applied(parameters)
