civnav_add_test(plot_test SOURCES plot_test.cpp DEPS civnav::plot civnav::opencv)
