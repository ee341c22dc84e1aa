find_package(GTest REQUIRED)
include(GoogleTest)

# Where the real recordings live (tests skip with a printed reason when absent).
set(CIVNAV_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "civnav shared data folder")

# civnav_add_test(<name> SOURCES ... DEPS ...): one GoogleTest program, each TEST counted by ctest.
function(civnav_add_test name)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  target_link_libraries(${name} PRIVATE ${A_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    CIVNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    CIVNAV_BINARY_DIR="${PROJECT_BINARY_DIR}"
    CIVNAV_DATA_DIR="${CIVNAV_DATA_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT
    "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1;UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1;LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/lsan.supp")
endfunction()

foreach(d core plot displacement displacement_io screen structured_light features beacons datasets convert sim eval runtime apps)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${d}/CMakeLists.txt)
    add_subdirectory(${d})
  endif()
endforeach()
