find_package(mrpt-maps REQUIRED)
civnav_add_program(beacon-slam
  SOURCES main.cpp beacon_node.cpp
  DEPS civnav::runtime civnav::beacons civnav::plot civnav::eval mrpt::maps)
