# Parameters of the navigator node (nav_core_robot/navigator.py declares each one).
# Units in brackets. Load with: --ros-args --params-file config/navigator.yaml
navigator:
  ros__parameters:
    # topics
    scan_topic: /scan                 # sensor_msgs/LaserScan
    odom_topic: /odom                 # nav_msgs/Odometry: velocity (and pose unless pose_topic)
    pose_topic: ""                    # PoseWithCovarianceStamped in map_frame, e.g. /amcl_pose
    plan_topic: /plan                 # nav_msgs/Path, map_frame
    goal_topic: /goal_pose            # geometry_msgs/PoseStamped, planned on /map
    map_topic: /map                   # nav_msgs/OccupancyGrid, transient local
    expert_topic: ""                  # Twist of an expert planner (Nav2 DWB remapped); "" = off
    cmd_vel_topic: /cmd_vel
    status_topic: /nav_status         # std_msgs/String, JSON
    # frames (no tf is used: pose, path and goal must share map_frame)
    map_frame: map
    base_frame: base_link
    use_twist_stamped: false          # Nav2 in Jazzy can be set to TwistStamped
    # controller
    policy: e2td3                     # "e2td3" (bundled), "dwa", or an exported actor folder
    supervisor_params: ""             # tuned SupervisorParams file; "" = the policy's own, else the bundled knee
    control_rate: 10.0                # [Hz]
    trigger: timer                    # timer | scan
    scan_timeout: 0.5                 # [s]
    odom_timeout: 0.5                 # [s]
    min_valid_beam_fraction: 0.5      # share of beams that must hold a reading
    scan_angle_offset: 0.0            # [rad] lidar yaw in the base frame
    robot_radius: 0.25                # [m]
    inflation_radius: 0.6             # [m] (as the simulator the policy was trained in)
    costmap_size: 6.0                 # [m]
    costmap_resolution: 0.1           # [m/px] (the policy expects 60 x 60)
    waypoint_lookahead: 2.0           # [m]
    safe_lookahead: 0.3               # [m]
    safe_speed: 0.5                   # [m/s]
    goal_tolerance: 0.5               # [m]
    v_min: -0.5                       # [m/s]
    v_max: 1.5                        # [m/s]
    w_max: 1.5                        # [rad/s]
    stop_duration: 1.0                # [s] zero commands after goal reached / cancel
    log_throttle: 2.0                 # [s]
