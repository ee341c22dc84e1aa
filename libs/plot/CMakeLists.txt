civnav_add_library(plot SOURCES src/plot.cpp PRIVATE_DEPS civnav::opencv)
