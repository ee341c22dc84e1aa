civnav_add_program(displacement-estimator
  SOURCES main.cpp estimator_node.cpp
  DEPS civnav::runtime civnav::convert civnav::displacement civnav::plot)
