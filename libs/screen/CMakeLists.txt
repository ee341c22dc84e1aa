civnav_add_library(screen
  SOURCES
    src/homography.cpp
    src/detector.cpp
    src/assignment.cpp
    src/render.cpp
  PUBLIC_DEPS Eigen3::Eigen
  PRIVATE_DEPS civnav::opencv)
