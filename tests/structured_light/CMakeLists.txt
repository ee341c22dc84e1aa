foreach(t camera camera_io laser triangulate detect profile)
  civnav_add_test(structured_light_${t}_test SOURCES ${t}_test.cpp DEPS civnav::structured_light)
endforeach()
