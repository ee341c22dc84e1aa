# Conversions between LCM messages (and MRPT's types) and civnav's library types: the one place
# that knows both sides.
civnav_add_library(convert
  SOURCES src/displacement.cpp src/screen.cpp src/structured_light.cpp src/mrpt_pose.cpp
          src/features.cpp
  PUBLIC_DEPS civnav::lcmtypes civnav::displacement civnav::screen civnav::structured_light
              civnav::features mrpt::poses
  PRIVATE_DEPS civnav::opencv)
