# Readers of recorded datasets and file formats (no LCM): what the importers and tests share.
civnav_add_library(datasets
  SOURCES
    src/files.cpp
    src/plaza.cpp
    src/pose2.cpp
    src/restamp.cpp)
