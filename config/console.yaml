# Operator console (README, section "Operator console"). Load after config/tetrabot.yaml:
#   --ros-args --params-file config/tetrabot.yaml --params-file config/console.yaml
# Off loopback (host: 0.0.0.0) a token is required: -p token:=SOMETHING-LONG.
/**/operator_console:
  ros__parameters:
    # host (127.0.0.1), port (8080) and token ('') are best given with -p: rcl lets a
    # params file entry for the node outrank -p. Off loopback a token is required.
    jpeg_quality: 80
    max_fps: 30.0                 # [Hz] per image stream
    camera_topic: stereo/left/image_raw
    depth_topic: stereo/depth/preview
    input_rate: 60.0              # [Hz] page messages, at most
    mapper_node: joystick_mapper
    generator_node: gait_generator
    driver_node: pressure_driver
