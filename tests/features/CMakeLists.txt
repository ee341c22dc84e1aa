foreach(t noise line extractor config_io)
  civnav_add_test(features_${t}_test SOURCES ${t}_test.cpp DEPS civnav::features civnav::sim)
endforeach()
civnav_add_test(features_intel_test SOURCES intel_test.cpp DEPS civnav::features civnav::sim civnav::datasets civnav::core)
