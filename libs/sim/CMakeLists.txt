civnav_add_library(sim
  SOURCES src/displacement_sim.cpp
  PUBLIC_DEPS civnav::displacement)
