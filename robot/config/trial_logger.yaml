# Parameters of the trial_logger node (nav_core_robot/trial_logger.py declares each one).
trial_logger:
  ros__parameters:
    status_topic: /nav_status
    odom_topic: /odom
    joy_topic: /joy
    dissatisfied_button: 0            # Joy button held while the person is dissatisfied
    intervention_button: -1           # deadman/takeover button (-1 = none)
    abort_button: -1                  # ends a trial as unsuccessful (-1 = none)
    teleop_topic: /cmd_vel_teleop     # Twist stream of a teleop override ("" = none)
    teleop_gap: 0.5                   # [s]
    max_trial_time: 300.0             # [s]
    finalize_timeout: 1.0             # [s wall]
    output_dir: trials
    summary_topic: /trial_summary
    map_name: ""
    policy_name: ""
    robot_radius: 0.25                # [m]
