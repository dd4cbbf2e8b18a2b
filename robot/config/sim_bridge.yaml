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
