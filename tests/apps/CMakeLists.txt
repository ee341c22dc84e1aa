# Integration tests of the programs through file:// LCM logs (and a UDP multicast smoke test in a
# private network namespace).
civnav_add_test(programs_test SOURCES programs_test.cpp DEPS civnav::runtime civnav::core civnav::convert civnav::displacement civnav::eval)
target_compile_definitions(programs_test PRIVATE
  ESTIMATOR_EXE="$<TARGET_FILE:displacement-estimator>"
  SIM_EXE="$<TARGET_FILE:civnav-sim>"
  EVAL_EXE="$<TARGET_FILE:civnav-eval>"
  IMPORT_EXE="$<TARGET_FILE:civnav-import>")
add_dependencies(programs_test displacement-estimator civnav-sim civnav-eval civnav-import)

# The runtime rules seen from the programs (a ~10 s lcm-logplayer pacing run among them).
civnav_add_test(runtime_rules_programs_test SOURCES runtime_rules_test.cpp DEPS civnav::lcmtypes)
target_compile_definitions(runtime_rules_programs_test PRIVATE
  ESTIMATOR_EXE="$<TARGET_FILE:displacement-estimator>"
  SIM_EXE="$<TARGET_FILE:civnav-sim>"
  EVAL_EXE="$<TARGET_FILE:civnav-eval>"
  IMPORT_EXE="$<TARGET_FILE:civnav-import>")
add_dependencies(runtime_rules_programs_test displacement-estimator civnav-sim civnav-eval civnav-import)
