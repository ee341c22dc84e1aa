civnav_add_program(corner-extractor
  SOURCES main.cpp corner_node.cpp
  DEPS civnav::runtime civnav::convert civnav::features civnav::plot)
