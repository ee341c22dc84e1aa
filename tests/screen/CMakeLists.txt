foreach(t homography detector assignment end_to_end config_io)
  civnav_add_test(screen_${t}_test SOURCES ${t}_test.cpp DEPS civnav::screen)
endforeach()
