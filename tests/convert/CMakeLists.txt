civnav_add_test(convert_test SOURCES convert_test.cpp DEPS civnav::convert)
civnav_add_test(convert_structured_light_test SOURCES structured_light_test.cpp
  DEPS civnav::convert civnav::runtime civnav::opencv)
