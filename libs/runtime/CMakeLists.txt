civnav_add_library(runtime
  SOURCES src/program.cpp src/validate.cpp
  PUBLIC_DEPS civnav::core civnav::lcmtypes)
target_compile_definitions(civnav_runtime PRIVATE CIVNAV_VERSION="${PROJECT_VERSION}")
