# Readers of recorded datasets and file formats (no LCM): what the importers and tests share.
civnav_add_library(datasets
  SOURCES
    src/carmen.cpp
    src/files.cpp
    src/images.cpp
    src/restamp.cpp
  PRIVATE_DEPS civnav::opencv_videoio)
