civnav_add_program(stripe-to-scan
  SOURCES main.cpp stripe_node.cpp
  DEPS civnav::runtime civnav::convert civnav::structured_light civnav::plot)
