foreach(t store range_model trilateration slam calibration settings tags ekf_slam rbpf_reference noise)
  civnav_add_test(beacons_${t}_test SOURCES ${t}_test.cpp DEPS civnav::beacons)
endforeach()
target_link_libraries(beacons_slam_test PRIVATE mrpt::bayes mrpt::random)  # MRPT's systematic resampling
find_package(mrpt-maps REQUIRED)
target_link_libraries(beacons_tags_test PRIVATE mrpt::maps)  # writes a CBeaconMap file
