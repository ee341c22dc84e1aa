# Extraction rate (docs/corners.md): constructed rooms of tests/features/rooms.h.
add_executable(civnav_corners_bench corners_bench.cpp)
target_include_directories(civnav_corners_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/features)
target_link_libraries(civnav_corners_bench PRIVATE civnav::features benchmark::benchmark)
