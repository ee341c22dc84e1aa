civnav_add_test(datasets_common_test SOURCES restamp_test.cpp files_test.cpp carmen_test.cpp
  DEPS civnav::datasets)
civnav_add_test(datasets_images_test SOURCES images_test.cpp
  DEPS civnav::datasets civnav::opencv_videoio)
civnav_add_test(datasets_plaza_test SOURCES plaza_test.cpp DEPS civnav::datasets)
find_package(mrpt-core REQUIRED)
civnav_add_test(datasets_rawlog_test SOURCES rawlog_test.cpp DEPS civnav::datasets mrpt::core)
