civnav_add_library(screen
  SOURCES
    src/homography.cpp
    src/detector.cpp
    src/assignment.cpp
    src/render.cpp
    src/config_io.cpp
  PUBLIC_DEPS Eigen3::Eigen civnav::core
  PRIVATE_DEPS civnav::opencv)
