foreach(t noise line extractor config_io intel)
  civnav_add_test(features_${t}_test SOURCES ${t}_test.cpp DEPS civnav::features)
endforeach()
