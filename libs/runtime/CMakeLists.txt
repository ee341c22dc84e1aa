civnav_add_library(runtime
  SOURCES src/program.cpp src/validate.cpp src/version.cpp
  PUBLIC_DEPS civnav::core civnav::lcmtypes)

# The version, from `git describe` at build time when available (cmake/civnavVersion.cmake).
set(CIVNAV_VERSION_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/civnav_version.h)
add_custom_target(civnav_version
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${CIVNAV_VERSION_HEADER}
          -DPROJECT_VERSION=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/civnavVersion.cmake
  BYPRODUCTS ${CIVNAV_VERSION_HEADER}
  COMMENT "civnav version (git describe)")
add_dependencies(civnav_runtime civnav_version)
target_include_directories(civnav_runtime PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
