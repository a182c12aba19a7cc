# Channel map and scaling for the pressure driver (tetrabot_ros.hardware.channels).
#
# Physical channel (limb 1..4, muscle 1..3) -> backend channel: for nidaqmx the
# index into nidaqmx.ao_channels (Dev1/ao0:11: channel 5 is Dev1/ao5), for can
# the board's channel (frame channel // 3, slot channel % 3).
# Scaling: a regulator gives full_scale_pa at input_max_v and 0 Pa at
# input_min_v (SMC ITV3050-3x: 0.9 MPa at 10 V); its monitor output spans
# monitor_min_v..monitor_max_v over 0..full scale (1..5 V). Any channel entry
# may override the defaults, e.g. {limb: 2, muscle: 1, channel: 3, full_scale_pa: 500000.0}.
defaults:
  full_scale_pa: 900000.0
  input_min_v: 0.0
  input_max_v: 10.0
  monitor_min_v: 1.0
  monitor_max_v: 5.0
channels:
  - {limb: 1, muscle: 1, channel: 0}
  - {limb: 1, muscle: 2, channel: 1}
  - {limb: 1, muscle: 3, channel: 2}
  - {limb: 2, muscle: 1, channel: 3}
  - {limb: 2, muscle: 2, channel: 4}
  - {limb: 2, muscle: 3, channel: 5}
  - {limb: 3, muscle: 1, channel: 6}
  - {limb: 3, muscle: 2, channel: 7}
  - {limb: 3, muscle: 3, channel: 8}
  - {limb: 4, muscle: 1, channel: 9}
  - {limb: 4, muscle: 2, channel: 10}
  - {limb: 4, muscle: 3, channel: 11}
