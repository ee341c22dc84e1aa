civnav_add_library(sim
  SOURCES src/displacement_sim.cpp src/odometry_degrade.cpp src/beacons_sim.cpp src/rooms_sim.cpp
          src/stripes_sim.cpp
  PUBLIC_DEPS civnav::displacement civnav::structured_light)
