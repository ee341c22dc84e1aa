civnav_add_test(core_config_test SOURCES config_test.cpp DEPS civnav::core)
civnav_add_test(core_log_test SOURCES log_test.cpp DEPS civnav::core)
civnav_add_test(core_csv_test SOURCES csv_test.cpp time_test.cpp DEPS civnav::core)
civnav_add_test(core_chi2_test SOURCES chi2_test.cpp DEPS civnav::core)
