foreach(t camera camera_io laser triangulate detect profile calibrate)
  civnav_add_test(structured_light_${t}_test SOURCES ${t}_test.cpp DEPS civnav::structured_light)
endforeach()
# The real images are JPEG files: the profile test reads them with OpenCV.
target_link_libraries(structured_light_profile_test PRIVATE civnav::opencv)
