# Nominal right camera of the Hotpet side-by-side stereo camera (320x240 halves,
# baseline 60 mm; fx = 260 px is a guess, not a measurement). camera_calibration_parsers
# format. Replace with the right.yaml written by `tetrabot calibrate`.
image_width: 320
image_height: 240
camera_name: tetrabot_stereo_nominal/right
camera_matrix:
  rows: 3
  cols: 3
  data: [260.0, 0.0, 160.0, 0.0, 260.0, 120.0, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0.0, 0.0, 0.0, 0.0, 0.0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [260.0, 0.0, 160.0, -15.6, 0.0, 260.0, 120.0, 0.0, 0.0, 0.0, 1.0, 0.0]
