civnav_add_program(sl-calibrate SOURCES main.cpp
  DEPS civnav::structured_light civnav::datasets civnav::runtime civnav::opencv)
