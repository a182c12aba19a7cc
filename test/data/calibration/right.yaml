image_width: 320
image_height: 240
camera_name: narrow_stereo/right
camera_matrix:
  rows: 3
  cols: 3
  data: [261.95431,   0.     , 161.97322,
           0.     , 259.99457, 117.86602,
           0.     ,   0.     ,   1.     ]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.120341, 0.034528, 0.000658, -0.000576, 0.000000]
rectification_matrix:
  rows: 3
  cols: 3
  data: [ 0.99995127,  0.00131122, -0.00991044,
         -0.00132069,  0.99999887, -0.00094972,
          0.00990918,  0.00096276,  0.99995044]
projection_matrix:
  rows: 3
  cols: 4
  data: [257.06152,   0.     , 162.59926, -15.42337,
           0.     , 257.06152, 119.85022,   0.     ,
           0.     ,   0.     ,   1.     ,   0.     ]
