cmake_minimum_required(VERSION 3.16)
project(civnav VERSION 0.1.0 DESCRIPTION "Robot navigation techniques for civil engineering" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CIVNAV_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CIVNAV_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(CIVNAV_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)
include(civnavTargets)

if(CIVNAV_SANITIZE)
  # _GLIBCXX_ASSERTIONS: bounds-checked std::vector::operator[] and friends in this build too.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
                      -D_GLIBCXX_ASSERTIONS)
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=all)
endif()
add_compile_options(-Wall -Wextra -Wpedantic)

# Installed programs and libraries find each other's shared objects.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(mrpt-config REQUIRED)
find_package(mrpt-math REQUIRED)
find_package(mrpt-poses REQUIRED)
find_package(mrpt-obs REQUIRED)
find_package(mrpt-bayes REQUIRED)
find_package(mrpt-random REQUIRED)
find_package(Threads REQUIRED)
include(civnavLcm)      # civnav::lcm import target and civnav_lcm_generate()
include(civnavOpenCV)   # civnav::opencv import target (Debian's OpenCV component packages)

if(CIVNAV_BUILD_TESTS)
  enable_testing()
endif()
add_subdirectory(lcmtypes)
add_subdirectory(libs)
add_subdirectory(apps)

if(CIVNAV_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(CIVNAV_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# Package configuration for find_package(civnav) from outside projects.
include(CMakePackageConfigHelpers)
set(CIVNAV_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/civnav)
install(EXPORT civnavTargets NAMESPACE civnav:: DESTINATION ${CIVNAV_CMAKE_DIR})
configure_package_config_file(cmake/civnavConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/civnavConfig.cmake
  INSTALL_DESTINATION ${CIVNAV_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/civnavConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/civnavConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/civnavConfigVersion.cmake
  cmake/civnavLcm.cmake DESTINATION ${CIVNAV_CMAKE_DIR})
install(DIRECTORY config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/civnav/config)
