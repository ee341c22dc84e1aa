civnav_add_test(runtime_test SOURCES decode_guard_test.cpp validate_test.cpp program_test.cpp
  runtime_rules_test.cpp
  DEPS civnav::runtime)
