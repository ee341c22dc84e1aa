# Readers of recorded datasets and file formats (no LCM): what the importers and tests share.
find_package(mrpt-obs REQUIRED)
find_package(mrpt-io REQUIRED)
civnav_add_library(datasets
  SOURCES
    src/files.cpp
    src/plaza.cpp
    src/pose2.cpp
    src/rawlog.cpp
    src/text_table.cpp
    src/restamp.cpp
  PRIVATE_DEPS mrpt::obs mrpt::io)
