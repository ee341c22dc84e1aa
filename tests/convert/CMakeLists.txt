civnav_add_test(convert_test SOURCES convert_test.cpp DEPS civnav::convert)
