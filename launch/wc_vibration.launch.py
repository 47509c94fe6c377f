"""Launch vibration_node with the shipped parameters (share/wc_vibration/config/vibration_node.yaml).

    ros2 launch wc_vibration wc_vibration.launch.py namespace:=chair1 use_sim_time:=true \
        excitation:=/imu/data input_type:=imu cushion:=roho_low_profile params_file:=/path/to/my_params.yaml

Precedence, lowest first: the shipped file, ``params_file``, then the arguments given on the command line. An
argument left out (empty) leaves the files' value, so ``params_file`` is not overridden by a default.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

#: launch argument -> node parameter, applied only when the argument is given
PARAMETERS = {"input_type": "input.type", "input_point": "input.point", "cushion": "cushion.preset"}


def _node(context):
    def given(name):
        return LaunchConfiguration(name).perform(context).strip()

    parameters = [os.path.join(get_package_share_directory("wc_vibration"), "config", "vibration_node.yaml")]
    if given("params_file"):
        parameters.append(given("params_file"))
    overrides = {parameter: given(argument) for argument, parameter in PARAMETERS.items() if given(argument)}
    sim_time = given("use_sim_time").lower()
    if sim_time:
        if sim_time not in ("true", "false"):
            raise RuntimeError(f"use_sim_time:={sim_time!r}: expected true or false")
        overrides["use_sim_time"] = sim_time == "true"
    if given("namespace"):  # two chairs on one graph: status names that an aggregator keeps apart
        overrides.setdefault("diagnostics.use_fqn", True)
    if overrides:
        parameters.append(overrides)
    return [Node(package="wc_vibration", executable="vibration_node", name="wc_vibration", output="screen",
                 namespace=given("namespace"), parameters=parameters,
                 remappings=[("excitation", given("excitation") or "excitation")])]


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("namespace", default_value="",
                              description="namespace of the node, its topics and statuses (e.g. chair1)"),
        DeclareLaunchArgument("use_sim_time", default_value="",
                              description="true | false (left out: the files' value, else false)"),
        DeclareLaunchArgument("excitation", default_value="excitation", description="excitation topic"),
        DeclareLaunchArgument("input_type", default_value="",
                              description="imu | accel | displacement | accel_array (left out: the files')"),
        DeclareLaunchArgument("input_point", default_value="", description="ground | frame (left out: the files')"),
        DeclareLaunchArgument("cushion", default_value="", description="cushion preset (left out: the files')"),
        DeclareLaunchArgument("params_file", default_value="",
                              description="a params file of your own, over the shipped one (optional)"),
        OpaqueFunction(function=_node),
    ])
