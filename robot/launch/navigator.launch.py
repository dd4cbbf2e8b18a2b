"""Robot bring-up: the navigator (and, with trial:=true, the trial logger).

Needs a full ROS 2 Jazzy install (``launch``, ``launch_ros``); not run in nav_core's CI.

    ros2 launch nav_core_robot navigator.launch.py params:=/path/navigator.yaml trial:=true
"""

# ruff: noqa: I001  -- ruff takes `launch` for this folder (robot/launch), not ROS launch
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def generate_launch_description() -> LaunchDescription:
    config = PathJoinSubstitution([FindPackageShare("nav_core_robot"), "config"])
    params = LaunchConfiguration("params")
    trial_params = LaunchConfiguration("trial_params")
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "params", default_value=PathJoinSubstitution([config, "navigator.yaml"])
            ),
            DeclareLaunchArgument(
                "trial_params", default_value=PathJoinSubstitution([config, "trial_logger.yaml"])
            ),
            DeclareLaunchArgument("trial", default_value="false"),
            Node(
                package="nav_core_robot",
                executable="navigator",
                name="navigator",
                parameters=[params],
                output="screen",
            ),
            Node(
                package="nav_core_robot",
                executable="trial_logger",
                name="trial_logger",
                parameters=[trial_params],
                output="screen",
                condition=IfCondition(LaunchConfiguration("trial")),
            ),
        ]
    )
