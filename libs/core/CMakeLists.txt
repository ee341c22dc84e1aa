civnav_add_library(core
  SOURCES
    src/config.cpp
    src/csv.cpp
    src/log.cpp
    src/time.cpp
  PRIVATE_DEPS
    mrpt::config)
