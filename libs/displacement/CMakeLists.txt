civnav_add_library(displacement
  SOURCES
    src/kinematics.cpp
    src/solver.cpp
    src/ekf.cpp
    src/chain.cpp
    src/config_io.cpp
    src/frame_assembler.cpp
    src/module_tracker.cpp
  PUBLIC_DEPS Eigen3::Eigen civnav::core)
