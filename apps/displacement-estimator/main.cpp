// displacement-estimator: laser spots on two facing screens -> the 6-DOF displacement between the
// stations of each dual laser-vision module (Gauss-Newton with J+, EKF), chained over modules.
#include "estimator_node.h"

int main(int argc, char** argv) {
  const civnav::runtime::ProgramSpec spec{
      "displacement-estimator",
      "Estimates the 6-DOF displacement A_T_B = T(x,y,z) Rx(theta) Ry(phi) Rz(psi) of every dual\n"
      "laser-vision module from the laser spots on its two screens (the paper's Gauss-Newton\n"
      "iteration with J+, or Levenberg-Marquardt), tracks it with an EKF, and composes the chain\n"
      "of modules into each station's pose relative to station 0. With --results DIR it writes\n"
      "poses.csv, tracks.csv, chain.csv, displacement.csv and PNG plots.",
      {{"spots", "CIVNAV_SPOTS", "in: laser_spots_t"},
       {"displacement", "CIVNAV_DISPLACEMENT", "out: displacement_t, per-frame solve"},
       {"track", "CIVNAV_DISPLACEMENT_TRACK", "out: displacement_t, EKF"},
       {"chain", "CIVNAV_CHAIN", "out: chain_t, stations relative to station 0"},
       {"images", "CIVNAV_SCREEN_IMAGES",
        "in: image_t from the screen cameras, when [camera_a]/[camera_b] are configured"}},
      true,
      {}};
  return civnav::runtime::Main(
      argc, argv, spec, [](const civnav::Config& config, const civnav::runtime::Options& options) {
        return std::make_unique<civnav::apps::EstimatorNode>(config, options);
      });
}
