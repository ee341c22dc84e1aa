find_package(mrpt-maps REQUIRED)  # map_file.cpp: saved CBeaconMap files
find_package(mrpt-slam REQUIRED)  # rbpf_reference.cpp: CMetricMapBuilderRBPF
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
    src/ekf_slam.cpp
    src/rbpf_reference.cpp
  PUBLIC_DEPS civnav::core
  PRIVATE_DEPS civnav::datasets mrpt::bayes mrpt::obs mrpt::poses mrpt::random mrpt::maps
    mrpt::slam)
