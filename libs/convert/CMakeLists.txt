# Conversions between LCM messages and library types (the one place that knows both).
civnav_add_library(convert
  SOURCES src/displacement.cpp src/screen.cpp
  PUBLIC_DEPS civnav::lcmtypes civnav::displacement civnav::screen)
