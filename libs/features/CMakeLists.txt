civnav_add_library(features
  SOURCES
    src/noise.cpp
    src/line.cpp
    src/extractor.cpp
    src/config_io.cpp
  PUBLIC_DEPS Eigen3::Eigen civnav::core)
# The per-point passes vectorise only when std::sqrt need not set errno and a division under a
# condition may be computed unconditionally (neither changes a result: IEEE square roots and
# quotients are correctly rounded either way; only errno and floating-point traps, which nothing
# here reads, are given up).
target_compile_options(civnav_features PRIVATE -fno-math-errno -fno-trapping-math)
