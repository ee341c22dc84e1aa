foreach(t store range_model trilateration slam settings)
  civnav_add_test(beacons_${t}_test SOURCES ${t}_test.cpp DEPS civnav::beacons)
endforeach()
