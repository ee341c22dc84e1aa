civnav_add_program(civnav-sim SOURCES main.cpp beacons.cpp rooms.cpp stripes.cpp DEPS civnav::runtime civnav::convert civnav::sim civnav::structured_light)
