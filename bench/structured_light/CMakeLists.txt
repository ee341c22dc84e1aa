# Figures and tables of docs/stripe.md (not a benchmark: it measures nothing timed).
add_executable(civnav_stripe_figures stripe_figures.cpp)
target_link_libraries(civnav_stripe_figures PRIVATE civnav::structured_light civnav::plot civnav::opencv)
target_include_directories(civnav_stripe_figures PRIVATE ${PROJECT_SOURCE_DIR}/tests/structured_light)
# Speed (docs/stripe.md, "Speed"): the fast path against a plain OpenCV full-frame pipeline and a
# bare per-column argmax, one benchmark run; -O3 -march=native for this target only.
# The library's sources are compiled into it with those flags (the installed library keeps the
# project's portable flags).
file(GLOB CIVNAV_SL_SOURCES ${PROJECT_SOURCE_DIR}/libs/structured_light/src/*.cpp)
add_executable(civnav_stripe_speed_bench speed_bench.cpp ${CIVNAV_SL_SOURCES})
target_include_directories(civnav_stripe_speed_bench PRIVATE
  ${PROJECT_SOURCE_DIR}/tests/structured_light ${PROJECT_SOURCE_DIR}/libs/structured_light/include)
target_link_libraries(civnav_stripe_speed_bench PRIVATE civnav::core Eigen3::Eigen civnav::opencv
  benchmark::benchmark)
target_compile_options(civnav_stripe_speed_bench PRIVATE -O3 -march=native)
target_compile_definitions(civnav_stripe_speed_bench PRIVATE CIVNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The calibration figure of docs/stripe.md (a rendered laser-calibration view).
add_executable(civnav_calibration_figures calibration_figures.cpp)
target_link_libraries(civnav_calibration_figures PRIVATE civnav::structured_light civnav::opencv)
target_include_directories(civnav_calibration_figures PRIVATE ${PROJECT_SOURCE_DIR}/tests/structured_light)
