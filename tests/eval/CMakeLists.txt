civnav_add_test(eval_scoring_test SOURCES scoring_test.cpp DEPS civnav::eval)
civnav_add_test(eval_corners_test SOURCES corners_test.cpp DEPS civnav::eval)
civnav_add_test(eval_stripes_test SOURCES stripes_test.cpp DEPS civnav::eval)
civnav_add_test(eval_planar_test SOURCES planar_test.cpp DEPS civnav::eval)
