"""Launch vibration_node with the shipped parameters (share/wc_vibration/config/vibration_node.yaml).

    ros2 launch wc_vibration wc_vibration.launch.py excitation:=/imu/data input_type:=imu \
        input_point:=ground cushion:=roho_low_profile params_file:=/path/to/my_params.yaml

``params_file`` (optional) is applied after the shipped file, so it overrides any of its values.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node


def generate_launch_description():
    shipped = os.path.join(get_package_share_directory("wc_vibration"), "config", "vibration_node.yaml")
    arguments = [
        DeclareLaunchArgument("excitation", default_value="excitation", description="excitation topic"),
        DeclareLaunchArgument("input_type", default_value="imu", description="imu | accel | displacement | accel_array"),
        DeclareLaunchArgument("input_point", default_value="ground", description="ground | frame"),
        DeclareLaunchArgument("cushion", default_value="roho_high_profile", description="cushion preset"),
        DeclareLaunchArgument("params_file", default_value="", description="a params file of your own (optional)"),
    ]
    overrides = {
        "input.type": LaunchConfiguration("input_type"),
        "input.point": LaunchConfiguration("input_point"),
        "cushion.preset": LaunchConfiguration("cushion"),
    }
    own = PythonExpression(["'", LaunchConfiguration("params_file"), "' != ''"])

    def node(params, condition):
        return Node(package="wc_vibration", executable="vibration_node", name="wc_vibration", output="screen",
                    parameters=params, remappings=[("excitation", LaunchConfiguration("excitation"))],
                    condition=condition)

    return LaunchDescription(arguments + [
        node([shipped, overrides, LaunchConfiguration("params_file")], IfCondition(own)),
        node([shipped, overrides], UnlessCondition(own)),
    ])
