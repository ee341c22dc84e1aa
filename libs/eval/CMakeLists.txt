civnav_add_library(eval SOURCES src/scoring.cpp src/corners.cpp src/stripes.cpp PUBLIC_DEPS Eigen3::Eigen civnav::core civnav::displacement)
