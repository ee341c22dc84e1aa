add_executable(civnav_solver_bench solver_bench.cpp)
target_link_libraries(civnav_solver_bench PRIVATE civnav::displacement benchmark::benchmark)
if(Ceres_FOUND)
  target_link_libraries(civnav_solver_bench PRIVATE Ceres::ceres)
  target_compile_definitions(civnav_solver_bench PRIVATE CIVNAV_HAVE_CERES=1)
endif()

# The outlier Monte-Carlo (docs/displacement.md): a plain program printing a table.
add_executable(civnav_outlier_montecarlo outlier_montecarlo.cpp)
target_include_directories(civnav_outlier_montecarlo PRIVATE ${PROJECT_SOURCE_DIR}/tests/displacement)
target_link_libraries(civnav_outlier_montecarlo PRIVATE civnav::displacement)
