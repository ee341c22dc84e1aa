%YAML:1.0
---
# The simulated stripe camera of config/stripes_*_scenario.ini (docs/stripe.md, "Simulator"):
# 640x480, fx = fy = 500 px, principal point at the image centre, mild barrel distortion
# (plumb_bob, OpenCV order k1 k2 p1 p2 k3). stripe-to-scan reads it with --camera.
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 500., 0., 319.5, 0., 500., 239.5, 0., 0., 1. ]
distortion_model: plumb_bob
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.12, 0.03, 0.0005, -0.0004, 0. ]
