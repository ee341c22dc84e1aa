// corner-extractor: range profiles (structured light or 2D lidar) -> corners [x_p z_p theta1
// theta2] with wildcards and covariance, and the line segments they come from, by split-and-merge
// with a threshold proportional to each point's noise (libs/features, docs/corners.md).
#include "corner_node.h"

int main(int argc, char** argv) {
  const civnav::runtime::ProgramSpec spec{
      "corner-extractor",
      "Extracts corners [x_p z_p theta1 theta2] (a wildcard for an angle that occlusion hides,\n"
      "with their 4x4 covariance) and line segments from range profiles: adaptive breakpoints,\n"
      "split-and-merge with the threshold tau(k) = c sigma(k) (or a fixed one), weighted TLS\n"
      "lines, statistical merging. The config's [noise] and [corners] sections choose the sensor\n"
      "model and the threshold. With --results DIR it writes corners.csv, segments.csv and\n"
      "profile_<scan>.png of a few profiles.",
      {{"profiles", "CIVNAV_RANGE_PROFILES", "in: range_profile_t"},
       {"corners", "CIVNAV_CORNERS", "out: corner_list_t, one per processed profile"}},
      true,
      {{"--profile-plots", "N", "profiles drawn as PNGs with --results (default 4)", "results",
        "profile_plots"}}};
  return civnav::runtime::Main(
      argc, argv, spec, [](const civnav::Config& config, const civnav::runtime::Options& options) {
        return std::make_unique<civnav::apps::CornerNode>(config, options);
      });
}
