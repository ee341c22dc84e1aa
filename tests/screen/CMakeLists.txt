foreach(t homography detector assignment end_to_end)
  civnav_add_test(screen_${t}_test SOURCES ${t}_test.cpp DEPS civnav::screen)
endforeach()
