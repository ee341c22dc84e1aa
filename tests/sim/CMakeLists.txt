civnav_add_test(sim_test SOURCES displacement_sim_test.cpp DEPS civnav::sim)
