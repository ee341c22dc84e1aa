# Extraction rate (docs/corners.md): constructed rooms of tests/features/rooms.h, and the real
# Intel lab scans (read from CIVNAV_DATA_DIR when present).
set(CIVNAV_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "civnav shared data folder")
add_executable(civnav_corners_bench corners_bench.cpp)
target_include_directories(civnav_corners_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/features)
target_compile_definitions(civnav_corners_bench PRIVATE CIVNAV_DATA_DIR="${CIVNAV_DATA_DIR}"
  CIVNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(civnav_corners_bench PRIVATE civnav::features civnav::sim civnav::datasets
  benchmark::benchmark)
