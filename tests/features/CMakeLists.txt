foreach(t noise line extractor config_io)
  civnav_add_test(features_${t}_test SOURCES ${t}_test.cpp DEPS civnav::features)
endforeach()
civnav_add_test(features_intel_test SOURCES intel_test.cpp DEPS civnav::features civnav::datasets civnav::core)
