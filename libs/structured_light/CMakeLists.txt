civnav_add_library(structured_light
  SOURCES
    src/board.cpp
    src/calibrate.cpp
    src/camera.cpp
    src/camera_io.cpp
    src/detect.cpp
    src/laser.cpp
    src/profile.cpp
    src/triangulate.cpp
  PUBLIC_DEPS Eigen3::Eigen civnav::core
  PRIVATE_DEPS civnav::opencv)
