# The example's camera: a calibration in the layout ROS's camera_calibration writes (its
# ost.yaml), with the camera's pose added. It stands behind the robot's base, 0.8 m up,
# looking along the table's x and 45° down. The pose is of the optical frame (x right, y down,
# z forward); rpy [-135, 0, -90] is "looking along +x, pitched 45° down".
image_width: 1280
image_height: 720
camera_name: example_table
camera_matrix:
  rows: 3
  cols: 3
  data: [920.0, 0.0, 640.5, 0.0, 920.0, 359.5, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.05, 0.01, 0.0, 0.0, 0.0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [920.0, 0.0, 640.5, 0.0, 0.0, 920.0, 359.5, 0.0, 0.0, 0.0, 1.0, 0.0]
world_from_camera:
  position_m: [-0.15, 0.0, 0.80]
  rpy_deg: [-135.0, 0.0, -90.0]
