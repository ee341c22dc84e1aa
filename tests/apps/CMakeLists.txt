# civnav_add_program_test(<name> SOURCES ... DEPS ...): a test of the programs themselves, told
# where each program's executable is and built after them.
function(civnav_add_program_test name)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  civnav_add_test(${name} SOURCES ${A_SOURCES} DEPS ${A_DEPS})
  target_compile_definitions(${name} PRIVATE
    ESTIMATOR_EXE="$<TARGET_FILE:displacement-estimator>"
    SIM_EXE="$<TARGET_FILE:civnav-sim>"
    EVAL_EXE="$<TARGET_FILE:civnav-eval>"
    IMPORT_EXE="$<TARGET_FILE:civnav-import>"
    CORNERS_EXE="$<TARGET_FILE:corner-extractor>"
    STRIPE_EXE="$<TARGET_FILE:stripe-to-scan>"
    BEACON_SLAM_EXE="$<TARGET_FILE:beacon-slam>")
  add_dependencies(${name} displacement-estimator civnav-sim civnav-eval civnav-import
    corner-extractor stripe-to-scan beacon-slam)
endfunction()

# Integration tests of the programs through file:// LCM logs (and a UDP multicast smoke test in a
# private network namespace).
civnav_add_program_test(programs_test SOURCES programs_test.cpp
  DEPS civnav::runtime civnav::core civnav::convert civnav::displacement civnav::eval)

# The runtime rules seen from the programs (a ~10 s lcm-logplayer pacing run among them).
civnav_add_program_test(runtime_rules_programs_test SOURCES runtime_rules_test.cpp
  DEPS civnav::lcmtypes)

# civnav-import carmen and corner-extractor (and the Intel lab log when present).
civnav_add_program_test(corners_programs_test SOURCES corners_programs_test.cpp
  DEPS civnav::lcmtypes civnav::core civnav::datasets)

# stripe-to-scan end to end: image logs -> profile logs, bad input, the image importer, the real
# Khera images with the shipped config.
civnav_add_program_test(stripe_programs_test SOURCES stripe_test.cpp
  DEPS civnav::lcmtypes civnav::structured_light civnav::core civnav::opencv_videoio)

# The beacon importers and exporter (plaza, rawlog) on files the tests write and on real data.
find_package(mrpt-obs REQUIRED)
find_package(mrpt-io REQUIRED)
civnav_add_program_test(beacon_import_test SOURCES beacon_import_test.cpp
  DEPS civnav::runtime civnav::lcmtypes mrpt::obs mrpt::io)
target_compile_definitions(beacon_import_test PRIVATE EXPORT_EXE="$<TARGET_FILE:civnav-export>")
add_dependencies(beacon_import_test civnav-export)

# beacon-slam end to end: simulated logs scored against their ground truth, GT_* channels
# removed, bad input, --seed/--particles, and Plaza 1 through civnav-import (when present).
find_package(mrpt-maps REQUIRED)
civnav_add_program_test(beacon_slam_programs_test SOURCES beacon_slam_test.cpp
  DEPS civnav::runtime civnav::lcmtypes civnav::beacons mrpt::maps mrpt::io)
# The tag scorer of bench/beacons (tag_score.h).
target_include_directories(beacon_slam_programs_test PRIVATE ${PROJECT_SOURCE_DIR}/bench/beacons)

# civnav-sim rooms -> corner-extractor -> civnav-eval (corners) through file:// logs.
civnav_add_program_test(rooms_programs_test SOURCES rooms_programs_test.cpp DEPS civnav::core)

# civnav-sim's stripes stream -> stripe-to-scan (both paths) -> civnav-eval's stripe scoring.
civnav_add_program_test(stripes_programs_test SOURCES stripes_programs_test.cpp
  DEPS civnav::lcmtypes civnav::core)

# civnav-eval's beacon scoring: civnav-sim beacons -> beacon-slam -> civnav-eval with bounds, and
# hand-written truth and result files with known errors.
civnav_add_program_test(beacon_eval_programs_test SOURCES beacon_eval_test.cpp
  DEPS civnav::core civnav::lcmtypes)

# beacon-slam's baselines ([map] mode = ekf, rbpf) on MRPT's RO-SLAM demo (when installed) and
# on bad input the test writes.
civnav_add_program_test(beacon_baselines_programs_test SOURCES beacon_baselines_test.cpp
  DEPS civnav::runtime civnav::lcmtypes mrpt::maps mrpt::io)
