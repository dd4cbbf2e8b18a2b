# Domain randomisation for a policy that must survive a real robot (docs/robustness.md):
# every training episode draws each value uniformly from its range. The ranges reach the
# robustness table's harder levels (0.2 s delay, 3 % drift, 30 % dropout).
actuation.delay_steps: [0, 2]      # control periods of 0.1 s
actuation.lag: [0.0, 0.1]          # s
actuation.velocity_noise: [0.0, 0.05]
actuation.slip: [0.0, 0.05]
odometry.drift: [0.0, 0.03]        # of the distance travelled
odometry.heading_drift: [0.0, 0.01]  # rad/m
odometry.jump_rate: [0.0, 0.02]    # 1/s
odometry.jump_std: 0.05            # m
lidar.dropout: [0.0, 0.3]
lidar.dropout_inf: [0.0, 1.0]
timing.jitter: [0.0, 0.1]
