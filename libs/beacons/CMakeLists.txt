find_package(mrpt-maps REQUIRED)  # map_file.cpp: saved CBeaconMap files
civnav_add_library(beacons
  SOURCES
    src/store.cpp
    src/range_model.cpp
    src/trilateration.cpp
    src/settings.cpp
    src/slam.cpp
    src/tags.cpp
    src/align.cpp
    src/map_file.cpp
  PUBLIC_DEPS civnav::core
  PRIVATE_DEPS mrpt::bayes mrpt::obs mrpt::poses mrpt::random mrpt::maps)
