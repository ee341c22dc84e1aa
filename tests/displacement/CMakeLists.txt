foreach(t kinematics jacobian solver montecarlo observability ekf chain outlier)
  civnav_add_test(displacement_${t}_test SOURCES ${t}_test.cpp DEPS civnav::displacement)
endforeach()
