civnav_add_test(displacement_io_test SOURCES frame_assembler_test.cpp config_io_test.cpp
  module_tracker_test.cpp
  DEPS civnav::displacement civnav::core)
