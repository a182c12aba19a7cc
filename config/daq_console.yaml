# joystick_mapper on the DAQ console's joystick (daq_joystick: axes [x, y], one push
# switch). Loaded after teleop.yaml when the launch file or the demo uses daq_joystick.
/**/joystick_mapper:
  ros__parameters:
    sign_sigma_x: 1.0             # trimpot x above 3 V is right (sigma_x > 0)
    sign_sigma_y: 1.0             # trimpot y above 3 V is forward
    require_enable_button: false  # the console has no deadman
    enable_button: -1
    estop_button: -1              # the driver's estop topic/service remain
    remap_next_button: 0          # press the stick: remap after a topple
    self_correct_button: -1
    top_limb_buttons: [-1, -1, -1, -1]
