# Parameters of the navigator node: defaults, units [in brackets] and valid ranges.
# Generated from PARAMETERS in nav_core_robot/navigator.py by tools/robot_parameters.py --write:
# edit the table there, not this file. Load with: --ros-args --params-file config/navigator.yaml
navigator:
  ros__parameters:
    scan_topic: /scan                # sensor_msgs/LaserScan input
    odom_topic: /odom                # nav_msgs/Odometry input: velocity, and pose unless pose_topic
    pose_topic: ''                   # PoseWithCovarianceStamped pose in map_frame (e.g. /amcl_pose); '' = odom
    plan_topic: /plan                # nav_msgs/Path global path input (map_frame)
    goal_topic: /goal_pose           # geometry_msgs/PoseStamped goal, planned with nav_core.plan
    map_topic: /map                  # nav_msgs/OccupancyGrid (transient local) used to plan to a goal
    expert_topic: ''                 # expert Twist (e.g. Nav2 DWB remapped) reported in status; '' = off
    cmd_vel_topic: /cmd_vel          # velocity command output
    status_topic: /nav_status        # std_msgs/String JSON status output
    people_topic: ''                 # visualization_msgs/MarkerArray output: the people tracked on each scan (map_frame, a cylinder and a velocity arrow each; docs/tracking.md); '' = not published (the tracker still runs when the policy, its planner or the supervisor reads people)
    map_frame: map                   # frame of goals, paths and the pose [frame id]
    base_frame: base_link            # frame of TwistStamped commands [frame id]
    use_twist_stamped: false         # publish TwistStamped instead of Twist
    policy: e2td3                    # 'e2td3' (the bundled learned policy), 'dwa' or another engine planner ('mppi', 'orca', 'social_force', 'dwa_social': those reading people get the tracked ones), or an exported actor
    supervisor_params: ''            # SupervisorParams file (yaml/json); '' = the policy's own supervisor.json, else the bundled knee (action-aware rule)
    control_rate: 10.0               # [Hz] control (and watchdog) timer rate; > 0
    trigger: timer                   # 'timer': act at control_rate; 'scan': act on every new scan
    scan_timeout: 0.5                # [s] scan older than this -> zero command; > 0
    odom_timeout: 0.5                # [s] odometry/pose older than this -> zero command; > 0
    min_valid_beam_fraction: 0.5     # scan with a smaller share of usable beams -> zero; [0, 1]
    scan_angle_offset: 0.0           # [rad] yaw of the lidar in the base frame, added to angle_min
    robot_radius: 0.25               # [m] footprint radius; the engine's robot.radius; [0.05, 2]
    inflation_radius: 0.6            # [m] costmap inflation radius (at least inscribed radius + padding, at most 90 cells); the engine's costmap.inflation_radius; [0, 10]
    costmap_size: 6.0                # [m] side of the egocentric costmap (4 to 1024 px at costmap.resolution); the engine's costmap.size_m; [0.5, 50]
    costmap_resolution: 0.1          # [m/px] costmap cell size (costmap.size_m / resolution: 4 to 1024 px); the bundled policy expects 60 x 60 px; the engine's costmap.resolution; [0.005, 1]
    waypoint_lookahead: 2.0          # [m] a new waypoint is the first path point this far ahead; the engine's task.waypoint_lookahead; [0.1, 50]
    safe_lookahead: 0.3              # [m] safe policy: pure-pursuit lookahead; the engine's pure_pursuit.lookahead; > 0
    safe_speed: 0.5                  # [m/s] safe policy: pure-pursuit speed; the engine's pure_pursuit.speed; >= 0
    goal_tolerance: 0.5              # [m] a waypoint (and the goal) counts as reached within this distance; the engine's task.waypoint_tolerance; [0.01, 10]
    v_min: -0.5                      # [m/s] lowest linear velocity (reversing below 0; at most robot.v_max); the engine's robot.v_min; [-10, 10]
    v_max: 1.5                       # [m/s] highest linear velocity; the engine's robot.v_max; [0, 10]
    w_max: 1.5                       # [rad/s] largest |angular velocity|; the engine's robot.w_max; [0, 20]
    actuation_delay_steps: 0         # [control periods] the robot's actuation delay (a command acts this many periods later); > 0: the control step decides for the state predicted after the commands in flight (task.delay_compensation; docs/robustness.md); [0, 100]
    stop_duration: 1.0               # [s] keep publishing zero this long after goal reached/cancelled; >= 0
    log_throttle: 2.0                # [s] shortest interval between two log lines of the same kind (the next one counts those held back); >= 0
    speed_limit: 0.0                 # [m/s] cap on the commanded |v|, changeable at run time; 0 = none (v_max only); >= 0
    autostart: true                  # configure and activate at start; false: wait for lifecycle transitions (a manager)
    diagnostics_topic: /diagnostics  # diagnostic_msgs/DiagnosticArray input health output
