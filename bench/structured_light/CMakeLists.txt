# Figures and tables of docs/stripe.md (not a benchmark: it measures nothing timed).
add_executable(civnav_stripe_figures stripe_figures.cpp)
target_link_libraries(civnav_stripe_figures PRIVATE civnav::structured_light civnav::plot civnav::opencv)
target_include_directories(civnav_stripe_figures PRIVATE ${PROJECT_SOURCE_DIR}/tests/structured_light)
