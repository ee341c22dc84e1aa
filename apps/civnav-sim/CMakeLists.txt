civnav_add_program(civnav-sim SOURCES main.cpp DEPS civnav::runtime civnav::convert civnav::sim)
