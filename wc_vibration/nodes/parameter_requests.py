"""The node's parameter services: rclpy's, except that a ``set_parameters`` request sets the cushion together.

rclpy's ``set_parameters`` service (what ``ros2 param load`` and ``ros2 param set`` call) applies a request's
parameters one at a time. A params file dumped from the node and edited to another ``cushion.preset`` then
applies its old cushion values after the new preset, one by one, and the node ends with a mix of both.
Here the request's cushion parameters (the vibration node's :data:`~.vibration.cushion_params.CUSHION_GROUP`) are set in one atomic step
at the place of the first of them, so the request is judged by the same rule as a params file at start-up
(:func:`~.cushion_params.resolve`: the preset wins); the other parameters are set one at a time, as rclpy
does. Every parameter of the group gets the group's result; a value the preset overrode gets the reason.
A read-only parameter given the value it has already succeeds (nothing to set), so loading a dump
again reports no failures; given another value it is refused, as by rclpy.
"""

from __future__ import annotations

from rclpy.exceptions import ParameterNotDeclaredException
from rclpy.parameter import Parameter
from rclpy.parameter_service import ParameterService
from rcl_interfaces.msg import SetParametersResult



class GroupingParameterService(ParameterService):
    """:class:`rclpy.parameter_service.ParameterService` with the cushion set as one step (module docstring).

    The node passes ``start_parameter_services=False`` to :class:`rclpy.node.Node` and creates this instead;
    after a group is set, ``take_note()`` returns ``{parameter name: reason}`` for the values the rule overrode
    (:meth:`.switching.Switching.take_note`).
    """

    def __init__(self, node, group: tuple[str, ...], take_note) -> None:
        self._group, self._take_note = frozenset(group), take_note
        super().__init__(node)

    def _set_parameters_callback(self, request, response):
        node = self._get_node()
        parameters = [Parameter.from_parameter_msg(p) for p in request.parameters]
        group = [i for i, p in enumerate(parameters) if p.name in self._group]
        if len(group) < 2:
            group = []
        results: list[SetParametersResult | None] = [None] * len(parameters)
        for i, parameter in enumerate(parameters):
            if results[i] is not None:
                continue
            if group and i == group[0]:
                result = self._set(node, [parameters[k] for k in group])
                notes = self._take_note() if result.successful else {}
                for k in group:
                    results[k] = SetParametersResult(successful=result.successful,
                                                     reason=notes.get(parameters[k].name, result.reason))
            elif self._unchanged_read_only(node, parameter):
                results[i] = SetParametersResult(successful=True)
            else:
                results[i] = self._set(node, [parameter])
        response.results = results
        return response

    @staticmethod
    def _unchanged_read_only(node, parameter: Parameter) -> bool:
        """A read-only parameter given the value it has (a dump loaded again): nothing to set, nothing refused.
        Any other value is refused by rclpy as read-only."""
        if not node.has_parameter(parameter.name) or not node.describe_parameter(parameter.name).read_only:
            return False
        current = node.get_parameter(parameter.name)
        return current.type_ == parameter.type_ and current.value == parameter.value

    @staticmethod
    def _set(node, parameters: list[Parameter]) -> SetParametersResult:
        try:
            return node.set_parameters_atomically(parameters)
        except ParameterNotDeclaredException as err:
            return SetParametersResult(successful=False, reason=str(err))


def _as_double(p: Parameter) -> Parameter:
    if p.type_ == Parameter.Type.INTEGER:
        return Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
    try:  # a STRING that is a number: YAML 1.1 (ros2 param set, -p) reads "2e8" without a dot as text
        return Parameter(p.name, Parameter.Type.DOUBLE, float(p.value.strip()))
    except ValueError:
        return p


def as_declared_types(parameters: list[Parameter], doubles: set[str]) -> list[Parameter]:
    """Numbers given as integers (``ros2 param set ... 50000`` sends an INTEGER) or as numeric text (``2e8``)
    for floating-point parameters, as doubles.

    Every other parameter is returned unchanged, so the descriptors still refuse a wrong type.
    """
    return [_as_double(p) if p.name in doubles and p.type_ in (Parameter.Type.INTEGER, Parameter.Type.STRING)
            else p for p in parameters]
