# Teleop nodes (README, section "Teleop nodes"). Load after config/tetrabot.yaml:
#   --ros-args --params-file config/tetrabot.yaml --params-file config/teleop.yaml
# The node keys match in any namespace (/robot1/joystick_mapper too).
# Button numbers are for an Xbox-style pad under the `joy` node
# (0 A, 1 B, 2 X, 3 Y, 4 LB, 5 RB, 6 back, 7 start); axes 0/1 are the left stick.
/**/joystick_mapper:
  ros__parameters:
    axis_sigma_x: 0               # left stick, left/right
    axis_sigma_y: 1               # left stick, up/down
    sign_sigma_x: -1.0            # Joy: +1 is left; sigma_x: negative is left
    sign_sigma_y: 1.0             # Joy: +1 is up = forward
    require_enable_button: true
    enable_button: 4              # LB, held to move (deadman)
    estop_button: 5               # RB: stop, latched until released with the stick centred
    remap_next_button: 7          # start: remap to the next of the 12 orientations
    self_correct_button: 6        # back: self-orientation correction
    top_limb_buttons: [0, 1, 2, 3]  # "this limb is on top": A, B, X, Y = limbs 1..4
    joy_timeout: 0.5              # [s] no Joy for this long commands stop once
    generator_node: gait_generator

/**/gait_generator:
  ros__parameters:
    rate_hz: 100.0                # gait timer [Hz]; the phase comes from the clock
    command_timeout: 0.5          # [s] an older command brings the gait smoothly to stop
    top_limb: 1                   # physical limb on top (body role), 1..4
    front_limb: 2                 # physical limb in front (heading), 1..4
    auto_orientation: false       # choose top_limb from the IMU
    imu_hysteresis: 0.3           # cosine margin another limb needs to become top
    imu_hold: 0.5                 # [s] it must keep that margin this long
    imu_filter_time: 0.2          # [s] low-pass of the IMU acceleration
    imu_timeout: 0.5              # [s] older IMU samples are ignored
    self_correct_rho: 0.08        # [m] gait radius of the correction turn
    self_correct_duration: 3.0    # [s] correction turn without IMU
    self_correct_timeout: 15.0    # [s] correction gives up after this with IMU
    self_correct_tolerance: 0.35  # [rad] upright when the body limb is this near up
    self_correct_direction: right # turn without IMU (left or right)
    cmd_vel_stamped: true         # cmd_vel is TwistStamped (Jazzy default) or Twist
    cmd_vel_max_linear: 0.05      # [m/s] linear.x of full forward deflection
    cmd_vel_max_angular: 0.5      # [rad/s] angular.z of full turn deflection
