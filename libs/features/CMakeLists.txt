civnav_add_library(features
  SOURCES
    src/noise.cpp
    src/line.cpp
    src/extractor.cpp
    src/config_io.cpp
  PUBLIC_DEPS Eigen3::Eigen civnav::core)
