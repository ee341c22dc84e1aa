# One library per concern; algorithm libraries know nothing of LCM.
add_subdirectory(core)          # strict configuration, errors, logging, CSV
add_subdirectory(plot)          # PNG plots drawn with OpenCV
add_subdirectory(displacement)  # dual laser-vision kinematics, solvers, EKF, chains
add_subdirectory(sim)           # simulators with ground truth
add_subdirectory(convert)       # LCM messages <-> library types
add_subdirectory(runtime)       # the LCM program loop every program shares
# Reading estimator settings from a civnav::Config, and pairing screens into frames.
target_sources(civnav_displacement PRIVATE displacement/src/config_io.cpp displacement/src/frame_assembler.cpp)
target_link_libraries(civnav_displacement PUBLIC civnav::core)
