civnav_add_library(eval
  SOURCES src/scoring.cpp src/corners.cpp src/stripes.cpp src/planar.cpp src/result_files.cpp
          src/path_plot.cpp
  PUBLIC_DEPS Eigen3::Eigen civnav::core civnav::displacement
  PRIVATE_DEPS civnav::plot)
