civnav_add_program(civnav-export SOURCES main.cpp DEPS civnav::runtime civnav::datasets)
