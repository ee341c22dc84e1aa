foreach(t camera camera_io laser triangulate detect profile calibrate)
  civnav_add_test(structured_light_${t}_test SOURCES ${t}_test.cpp DEPS civnav::structured_light)
endforeach()
# The real images are JPEG files: the profile test reads them with OpenCV.
target_link_libraries(structured_light_profile_test PRIVATE civnav::opencv)
target_link_libraries(structured_light_calibrate_test PRIVATE civnav::opencv)
# sl-calibrate end to end (runs the executable); the real boards from Debian's opencv-doc.
civnav_add_test(structured_light_sl_calibrate_test SOURCES sl_calibrate_test.cpp
  DEPS civnav::structured_light civnav::opencv)
target_compile_definitions(structured_light_sl_calibrate_test PRIVATE
  SL_CALIBRATE_EXE="$<TARGET_FILE:sl-calibrate>")
add_dependencies(structured_light_sl_calibrate_test sl-calibrate)
