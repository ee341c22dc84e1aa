civnav_add_program(civnav-eval SOURCES main.cpp corners.cpp stripes.cpp beacons.cpp DEPS civnav::runtime civnav::convert civnav::plot civnav::eval)
