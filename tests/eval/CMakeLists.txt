civnav_add_test(eval_scoring_test SOURCES scoring_test.cpp DEPS civnav::eval)
