civnav_add_test(sim_test SOURCES displacement_sim_test.cpp DEPS civnav::sim)
civnav_add_test(sim_odometry_degrade_test SOURCES odometry_degrade_test.cpp DEPS civnav::sim)
civnav_add_test(sim_beacons_test SOURCES beacons_sim_test.cpp DEPS civnav::sim)
civnav_add_test(sim_rooms_test SOURCES rooms_sim_test.cpp DEPS civnav::sim civnav::features)
