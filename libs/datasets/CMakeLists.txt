# Readers of recorded datasets and file formats (no LCM): what the importers and tests share.
find_package(mrpt-obs REQUIRED)
find_package(mrpt-io REQUIRED)
civnav_add_library(datasets
  SOURCES
    src/carmen.cpp
    src/files.cpp
    src/images.cpp
    src/plaza.cpp
    src/pose2.cpp
    src/rawlog.cpp
    src/restamp.cpp
    src/text_table.cpp
  PRIVATE_DEPS civnav::opencv_videoio mrpt::obs mrpt::io)
