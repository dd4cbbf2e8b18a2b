"""Simulation: sim_bridge (nav_core.World) + navigator on sim time.

Needs a full ROS 2 Jazzy install (``launch``, ``launch_ros``); not run in nav_core's CI (the
tests start the same nodes as plain processes).

    ros2 launch nav_core_robot sim.launch.py goal_place:=lobby start_place:=ward_a
"""

# ruff: noqa: I001  -- ruff takes `launch` for this folder (robot/launch), not ROS launch
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def generate_launch_description() -> LaunchDescription:
    config = PathJoinSubstitution([FindPackageShare("nav_core_robot"), "config"])
    return LaunchDescription(
        [
            DeclareLaunchArgument("start_place", default_value=""),
            DeclareLaunchArgument("goal_place", default_value=""),
            Node(
                package="nav_core_robot",
                executable="sim_bridge",
                name="sim_bridge",
                parameters=[
                    PathJoinSubstitution([config, "sim_bridge.yaml"]),
                    {
                        "start_place": LaunchConfiguration("start_place"),
                        "goal_place": LaunchConfiguration("goal_place"),
                        "publish_goal": True,
                    },
                ],
                output="screen",
            ),
            Node(
                package="nav_core_robot",
                executable="navigator",
                name="navigator",
                parameters=[
                    PathJoinSubstitution([config, "navigator.yaml"]),
                    {"use_sim_time": True},
                ],
                output="screen",
            ),
        ]
    )
