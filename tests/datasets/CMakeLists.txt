civnav_add_test(datasets_common_test SOURCES restamp_test.cpp files_test.cpp carmen_test.cpp
  DEPS civnav::datasets)
civnav_add_test(datasets_images_test SOURCES images_test.cpp
  DEPS civnav::datasets civnav::opencv_videoio)
