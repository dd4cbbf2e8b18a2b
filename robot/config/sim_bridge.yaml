# Parameters of the sim_bridge node: defaults, units [in brackets] and valid ranges.
# Generated from PARAMETERS in nav_core_robot/sim_bridge.py by tools/robot_parameters.py --write:
# edit the table there, not this file. Load with: --ros-args --params-file config/sim_bridge.yaml
sim_bridge:
  ros__parameters:
    map: hospital                     # 'hospital' (built-in), 'empty_room', 'layout:<seed>' or the path of a map yaml (nav_core.map_spec.resolve_map)
    n_pedestrians: 12                 # number of pedestrians; the engine's crowd.n_pedestrians; [0, 1000]
    crowd_model: social_force         # pedestrian model: 'social_force' (Helbing-Molnar, the default), 'ttc' (time-to-collision power law) or 'orca' (the engine's crowd.model; nav_core._core.crowd_models())
    reaction_impassive: 0.0           # share of the crowd that does not react to the robot (reaction shares sum to at most 1; the rest react regularly); the engine's crowd.reaction.impassive; [0, 1]
    reaction_surprised: 0.0           # share of the crowd that stops briefly when the robot comes close in front; the engine's crowd.reaction.surprised; [0, 1]
    reaction_curious: 0.0             # share of the crowd that walks up to the robot, watches it, then walks on; the engine's crowd.reaction.curious; [0, 1]
    reaction_scared: 0.0              # share of the crowd that keeps a larger distance from the robot and hurries away; the engine's crowd.reaction.scared; [0, 1]
    reaction_threatening: 0.0         # share of the crowd that steps into the robot's path and blocks it; the engine's crowd.reaction.threatening; [0, 1]
    kind_patient: 0.0                 # share of the crowd that are slow patients with a walker or wheelchair (kind shares sum to at most 1; the rest are adults); the engine's crowd.kind.patient; [0, 1]
    kind_staff: 0.0                   # share of the crowd that are staff in a hurry; the engine's crowd.kind.staff; [0, 1]
    kind_trolley: 0.0                 # share of the crowd that are pushed beds or trolleys (wide, slow, heavy); the engine's crowd.kind.trolley; [0, 1]
    crowd_groups_fraction: 0.0        # share of the crowd's people who walk in groups (0 = none); the engine's crowd.groups.fraction; [0, 1]
    crowd_conversations: 0            # standing conversations (F-formations) drawn from the crowd at each reset; the engine's crowd.conversations.count; [0, 100]
    crowd_queues: 0                   # queues drawn at the map's places at each reset (from the crowd); the engine's crowd.queues.count; [0, 100]
    crowd_headway_time: 0.0           # [s] headway rule: a walker's desired speed is capped at (free gap to the person ahead walking its way - crowd.headway.min_gap) / this (0 = off; docs/crowd.md); the engine's crowd.headway.time; [0, 10]
    gatherings: ''                    # YAML file of conversations and queues at given spots: a scenario file (its gatherings: section) or that section alone (docs/crowd.md); '' = none
    actuation_delay_steps: 0          # actuation delay: a command applies this many control periods after it is given (0 = at once); in lockstep, a command then acts this many steps after the one it answers; the engine's actuation.delay_steps; [0, 100]
    actuation_lag: 0.0                # [s] time constant of a first-order lag from the command to the tracked velocity (0 = none); the engine's actuation.lag; [0, 10]
    actuation_velocity_noise: 0.0     # velocity-tracking noise: relative std of the achieved v and w, per control period (0 = exact); the engine's actuation.velocity_noise; [0, 1]
    actuation_slip: 0.0               # wheel slip: per control period a fraction uniform in [0, slip] of the motion is lost, unseen by the odometry; the engine's actuation.slip; [0, 0.9]
    odometry_drift: 0.0               # odometry drift: the pose the task and the policy see moves from the true one by this fraction of the distance travelled; /odom then carries the drifted pose, /sim_state the true one too; the engine's odometry.drift; [0, 1]
    odometry_heading_drift: 0.0       # [rad/m] odometry drift of the seen heading per metre travelled; the engine's odometry.heading_drift; [0, 1]
    odometry_jump_rate: 0.0           # [1/s] localisation jumps per second (Poisson; size odometry.jump_std); the engine's odometry.jump_rate; [0, 10]
    odometry_jump_std: 0.0            # [m] standard deviation of a localisation jump in x and in y; the engine's odometry.jump_std; [0, 10]
    lidar_dropout: 0.0                # fraction of lidar beams dropped per scan (NaN, REP 117's invalid reading); the engine's lidar.dropout; [0, 1]
    lidar_dropout_inf: 0.0            # share of the dropped beams that read +inf (REP 117's no return) instead of NaN; the engine's lidar.dropout_inf; [0, 1]
    timing_jitter: 0.0                # control-period jitter: each period lasts control_period * (1 + u), u uniform in [-jitter, jitter]; the engine's timing.jitter; [0, 0.9]
    seed: 0                           # world seed; >= 0
    start_pose: [6.025, 13.025, 0.0]  # [m, m, rad] robot start (x, y, yaw), unless start_place (default: the hospital lobby)
    start_place: ''                   # name of a map place to start at ('' = use start_pose)
    start_yaw: 0.0                    # [rad] heading at start_place
    goal: [18.025, 12.525]            # [m] goal (x, y), unless goal_place (default: hospital corridor)
    goal_place: ''                    # name of a map place as goal ('' = use goal)
    publish_goal: false               # publish the goal as PoseStamped on goal_topic once per second
    step_rate: 10.0                   # [Hz wall] steps per wall second; 10 = real time, 0 = no wait; >= 0
    lockstep: false                   # after each observation wait for a cmd_vel (or lockstep_timeout)
    lockstep_timeout: 0.2             # [s wall] longest wait for the cmd_vel of a step in lockstep; >= 0
    cmd_timeout: 0.5                  # [s sim] no cmd_vel for this long -> the base stops (like a real one); >= 0
    max_steps: 0                      # stop stepping after this many steps (0 = never); >= 0
    scan_topic: /scan                 # LaserScan output
    odom_topic: /odom                 # Odometry output
    cmd_vel_topic: /cmd_vel           # velocity command input
    use_twist_stamped: false          # cmd_vel input is TwistStamped instead of Twist
    map_topic: /map                   # OccupancyGrid output (transient local)
    markers_topic: /pedestrians       # MarkerArray of the pedestrians
    goal_topic: /goal_pose            # PoseStamped goal output when publish_goal
    state_topic: /sim_state           # String JSON of the world state per step
    map_frame: map                    # world frame id
    base_frame: base_link             # robot frame id (Odometry child frame)
    scan_frame: base_scan             # lidar frame id (at the robot centre)
