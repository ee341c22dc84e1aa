// beacon-slam: range-only FastSLAM of ID'd beacons and the robot path (libs/beacons,
// docs/beacons.md): odometry and the robot radio's ranges in; the robot pose and the beacon map
// out as the filter runs, and the final map, path and an MRPT beacon map as result files.
#include "beacon_node.h"

int main(int argc, char** argv) {
  const civnav::runtime::ProgramSpec spec{
      "beacon-slam",
      "Range-only FastSLAM (a Rao-Blackwellized particle filter on MRPT's CParticleFilter):\n"
      "estimates the robot path and every ID'd beacon from odometry increments and the ranges of\n"
      "the robot's radio (tag_id -1); new beacons are trilaterated from the ranges gathered while\n"
      "the robot moves, mirror ambiguities kept until the data decides; range scale, bias and an\n"
      "odometry heading bias are estimated online. The first odometry message sets the start pose\n"
      "(its integrated pose). [map] mode = localize localizes the robot on a saved map ([map] "
      "file:\n"
      "beacons.mrpt or beacons.csv, and/or [survey] beacons), beacons fixed; mode = toa is the\n"
      "conventional baseline (the robot by ToA trilateration on those beacons); mode = ekf is\n"
      "EKF-SLAM ([ekf] gate_chi2, max_beacons) and mode = rbpf MRPT's CMetricMapBuilderRBPF\n"
      "in-process ([rbpf] mrpt_ini: an MRPT rbpf-slam ini), both on the same inputs and with the\n"
      "same outputs as FastSLAM. [survey] beacons\n"
      "tie a SLAM map and path to the site (rigid SE(2) fit at the end). People's tags (tag_id >=\n"
      "0): a particle filter per tag on the live map, published as they range; at the end re-run\n"
      "on the finished map for tags.csv, with ToA trilateration beside it.\n"
      "The estimator never reads GT_* channels. With --results DIR it writes beacons.csv, "
      "path.tum\n"
      "(TUM, the final best path, one pose per odometry step; toa: one per fix), tags.csv,\n"
      "map.png, tags.png and beacons.mrpt (an mrpt::maps::CBeaconMap, serialized), and, when the\n"
      "log carries the robot's true poses (channel truth_pose), path_error.png: the final path's\n"
      "error against time (those poses are read for that plot only, with --results only).",
      {{"odometry", "CIVNAV_ODOMETRY", "in: odometry_t"},
       {"ranges", "CIVNAV_BEACON_RANGES",
        "in: beacon_ranges_t (tag_id -1: the robot's radio; >= 0: a person's tag)"},
       {"pose", "CIVNAV_ROBOT_POSE", "out: pose2d_t (id -1), after each odometry step"},
       {"map", "CIVNAV_BEACON_MAP",
        "out: beacon_map_t, the initialised beacons after each range "
        "update"},
       {"tags", "CIVNAV_TAG_POSES",
        "out: pose2d_t (id = tag id, x-y covariance), after each tag ranging epoch"},
       {"truth_pose", "GT_POSE",
        "in, with --results only: pose2d_t, the robot's true poses, for path_error.png; never "
        "seen by the estimator"}},
      true,
      {{"--seed", "N", "random seed of the particle filter", "particles", "seed"},
       {"--particles", "N", "particle count", "particles", "count"},
       {"--mode", "slam|localize|toa|ekf|rbpf", "what to estimate ([map] mode)", "map", "mode"},
       {"--mrpt-ini", "FILE", "mode rbpf: MRPT's RBPF-SLAM settings ([rbpf] mrpt_ini)", "rbpf",
        "mrpt_ini"},
       {"--map", "FILE", "a saved map for localize/toa: beacons.mrpt or beacons.csv", "map",
        "file"}}};
  return civnav::runtime::Main(
      argc, argv, spec, [](const civnav::Config& config, const civnav::runtime::Options& options) {
        return std::make_unique<civnav::apps::BeaconSlamNode>(config, options);
      });
}
