# Parameters of the sim_bridge node (nav_core_robot/sim_bridge.py declares each one).
sim_bridge:
  ros__parameters:
    map: hospital                     # "hospital" or the path of a map yaml
    n_pedestrians: 12
    seed: 0
    start_pose: [6.025, 13.025, 0.0]  # [m, m, rad], used when start_place is "" (hospital lobby)
    start_place: ""                   # a name from the map's places
    start_yaw: 0.0                    # [rad] heading at start_place
    goal: [18.025, 12.525]            # [m], used when goal_place is "" (hospital corridor)
    goal_place: ""
    publish_goal: false               # publish the goal on goal_topic once a second
    step_rate: 10.0                   # [Hz wall] 10 = real time; 0 = no waiting
    lockstep: false                   # wait for each step's cmd_vel (with step_rate 0: fast)
    lockstep_timeout: 0.2             # [s wall]
    cmd_timeout: 0.5                  # [s sim] base stops without fresh commands
    max_steps: 0                      # 0 = unlimited
    scan_topic: /scan
    odom_topic: /odom
    cmd_vel_topic: /cmd_vel
    use_twist_stamped: false
    map_topic: /map
    markers_topic: /pedestrians
    goal_topic: /goal_pose
    state_topic: /sim_state
    map_frame: map
    base_frame: base_link
    scan_frame: base_scan
