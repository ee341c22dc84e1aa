civnav_add_test(datasets_common_test SOURCES restamp_test.cpp files_test.cpp DEPS civnav::datasets)
civnav_add_test(datasets_plaza_test SOURCES plaza_test.cpp DEPS civnav::datasets)
