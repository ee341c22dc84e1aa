civnav_add_program(civnav-import SOURCES main.cpp DEPS civnav::runtime civnav::displacement)
