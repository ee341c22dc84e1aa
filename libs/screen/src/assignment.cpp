// Which detected spot belongs to which laser: greedy one-to-one matching by increasing distance.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <tuple>

#include "civnav/screen/screen.h"

namespace civnav::screen {

Assignment AssignSpots(const std::vector<Eigen::Vector2d>& predicted_m,
                       const std::vector<DetectedSpot>& detected, double gate_m) {
  if (!(gate_m >= 0.0)) {
    throw std::invalid_argument("AssignSpots: gate_m = " + std::to_string(gate_m) +
                                " must be >= 0");
  }
  for (size_t i = 0; i < predicted_m.size(); ++i) {
    if (!predicted_m[i].allFinite()) {
      throw std::invalid_argument("AssignSpots: predicted_m[" + std::to_string(i) +
                                  "] is not finite");
    }
  }
  for (size_t j = 0; j < detected.size(); ++j) {
    if (!detected[j].uv_m.allFinite()) {
      throw std::invalid_argument("AssignSpots: detected[" + std::to_string(j) +
                                  "].uv_m is not finite");
    }
  }
  const int L = static_cast<int>(predicted_m.size()), D = static_cast<int>(detected.size());
  std::vector<std::tuple<double, int, int>> candidates;  // (distance, laser, detection)
  for (int i = 0; i < L; ++i) {
    for (int j = 0; j < D; ++j) {
      const double d = (predicted_m[i] - detected[j].uv_m).norm();
      if (d <= gate_m) candidates.emplace_back(d, i, j);
    }
  }
  std::sort(candidates.begin(), candidates.end());  // distance, then laser, then detection
  std::vector<bool> laser_used(L, false), detection_used(D, false);
  Assignment out;
  for (const auto& [d, i, j] : candidates) {
    if (laser_used[i] || detection_used[j]) continue;
    laser_used[i] = detection_used[j] = true;
    out.pairs.emplace_back(i, j);
  }
  std::sort(out.pairs.begin(), out.pairs.end());
  for (int i = 0; i < L; ++i) {
    if (!laser_used[i]) out.unmatched_lasers.push_back(i);
  }
  for (int j = 0; j < D; ++j) {
    if (!detection_used[j]) out.unmatched_detections.push_back(j);
  }
  return out;
}

}  // namespace civnav::screen
