"""ROS 2 Jazzy bridge of nav_core: message conversions and three nodes.

* ``navigator``    -- the supervised controller (scan + odom + path/goal -> /cmd_vel)
* ``sim_bridge``   -- a nav_core.World behind ROS topics (scan, odom, clock, map, people)
* ``trial_logger`` -- physical-trial metrics (paper Table II) in the recording format

The message <-> numpy conversions are in :mod:`nav_core_robot.convert`, the ROS-free control
chain in :mod:`nav_core_robot.controller`, trial statistics in :mod:`nav_core_robot.trials`.
"""

__version__ = "0.1.0"
