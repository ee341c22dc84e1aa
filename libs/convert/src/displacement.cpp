#include "civnav/convert/displacement.h"

namespace civnav::convert {

using displacement::Matrix6;
using displacement::Observation;
using displacement::Screen;
using displacement::Vector6;

bool ToObservation(const laser_spots_t& msg, const displacement::ModuleGeometry& geometry,
                   double default_sigma_m, Observation* obs, std::string* error) {
  obs->spots.clear();
  obs->range_m.reset();
  for (const auto& s : msg.spots) {
    if (s.screen != laser_spot_t::SCREEN_A && s.screen != laser_spot_t::SCREEN_B) {
      *error = "spot with screen " + std::to_string(s.screen) + " (neither A nor B)";
      return false;
    }
    displacement::Spot spot;
    spot.screen = s.screen == laser_spot_t::SCREEN_A ? Screen::kA : Screen::kB;
    spot.laser = s.laser;
    spot.uv_m = {s.u_m, s.v_m};
    spot.sigma_m = s.sigma_m == 0 ? default_sigma_m : s.sigma_m;
    obs->spots.push_back(spot);
  }
  if (!msg.distances.empty()) {
    obs->range_m = msg.distances[0].range_m;
    obs->range_sigma_m = msg.distances[0].sigma_m == 0 ? default_sigma_m : msg.distances[0].sigma_m;
  }
  // The one validation of spots against the geometry (the solver and the EKF apply the same).
  int index = -1;
  if (const char* problem =
          displacement::CheckObservation(geometry, *obs, default_sigma_m, &index)) {
    *error = problem;
    if (index >= 0) {
      const auto& s = obs->spots[index];
      *error += std::string(" (spot ") + std::to_string(index) + ": laser " +
                std::to_string(s.laser) + " on screen " + (s.screen == Screen::kA ? "A" : "B") +
                "; station " + (s.screen == Screen::kA ? "B" : "A") + " has " +
                std::to_string(s.screen == Screen::kA ? geometry.lasers_b.size()
                                                      : geometry.lasers_a.size()) +
                " lasers)";
    }
    obs->spots.clear();
    obs->range_m.reset();
    return false;
  }
  return true;
}

laser_spots_t ToSpotsMessage(int64_t utime, const std::string& source, int module,
                             const Observation& obs, Screens screens) {
  laser_spots_t m{};
  m.utime = utime;
  m.source = source;
  m.module = module;
  for (const auto& s : obs.spots) {
    if (screens == Screens::kOnlyA && s.screen != Screen::kA) continue;
    if (screens == Screens::kOnlyB && s.screen != Screen::kB) continue;
    laser_spot_t out{};
    out.screen = s.screen == Screen::kA ? laser_spot_t::SCREEN_A : laser_spot_t::SCREEN_B;
    out.laser = static_cast<int16_t>(s.laser);
    out.u_m = s.uv_m.x();
    out.v_m = s.uv_m.y();
    out.sigma_m = s.sigma_m;
    m.spots.push_back(out);
  }
  m.n_spots = static_cast<int16_t>(m.spots.size());
  // The distance meter sits on station A: its reading travels with screen A's part.
  if (obs.range_m && screens != Screens::kOnlyB) {
    m.distances.push_back({*obs.range_m, obs.range_sigma_m});
  }
  m.n_distances = static_cast<int8_t>(m.distances.size());
  return m;
}

int8_t ToStatusCode(displacement::SolveStatus status) {
  using S = displacement::SolveStatus;
  switch (status) {
    case S::kConverged:
      return displacement_t::STATUS_CONVERGED;
    case S::kRankDeficient:
      return displacement_t::STATUS_RANK_DEFICIENT;
    case S::kMaxIterations:
      return displacement_t::STATUS_MAX_ITERATIONS;
    case S::kDiverged:
      return displacement_t::STATUS_DIVERGED;
    case S::kTooFewSpots:
      return displacement_t::STATUS_TOO_FEW_SPOTS;
    case S::kInvalidInput:
      return displacement_t::STATUS_INVALID;
    case S::kUnresolvedOutlier:
      return displacement_t::STATUS_UNRESOLVED_OUTLIER;
    case S::kStuck:
      return displacement_t::STATUS_STUCK;
  }
  return displacement_t::STATUS_INVALID;
}

displacement_t ToDisplacementMessage(int64_t utime, const std::string& source, int module,
                                     const Vector6& pose, const Matrix6& covariance) {
  displacement_t m{};
  m.utime = utime;
  m.source = source;
  m.module = module;
  for (int i = 0; i < 6; ++i) {
    m.pose[i] = pose[i];
    for (int j = 0; j < 6; ++j) m.covariance[i][j] = covariance(i, j);
  }
  m.status = displacement_t::STATUS_CONVERGED;
  m.rank = 6;
  return m;
}

displacement_t ToDisplacementMessage(int64_t utime, const std::string& source, int module,
                                     const Vector6& pose,
                                     const displacement::SolveSummary& summary) {
  displacement_t m = ToDisplacementMessage(utime, source, module, pose, summary.covariance);
  m.status = ToStatusCode(summary.status);
  m.iterations = static_cast<int16_t>(summary.iterations);
  m.residual_rms = summary.residual_rms;
  for (int i = 0; i < 6; ++i) m.singular_values[i] = summary.singular_values[i];
  m.rank = static_cast<int8_t>(summary.rank);
  m.spots_used = static_cast<int16_t>(summary.spots_used);
  m.spots_rejected = static_cast<int16_t>(summary.spots_rejected);
  return m;
}

chain_t ToChainMessage(int64_t utime, const std::string& source,
                       const std::vector<displacement::StationPose>& stations) {
  chain_t m{};
  m.utime = utime;
  m.source = source;
  for (size_t k = 0; k < stations.size(); ++k) {
    station_pose_t s{};
    s.station = static_cast<int32_t>(k);
    for (int i = 0; i < 6; ++i) {
      s.pose[i] = stations[k].pose[i];
      for (int j = 0; j < 6; ++j) s.covariance[i][j] = stations[k].covariance(i, j);
    }
    m.stations.push_back(s);
  }
  m.n_stations = static_cast<int32_t>(m.stations.size());
  return m;
}

Vector6 PoseOf(const displacement_t& msg) {
  Vector6 p;
  for (int i = 0; i < 6; ++i) p[i] = msg.pose[i];
  return p;
}

Matrix6 CovarianceOf(const displacement_t& msg) {
  Matrix6 c;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) c(i, j) = msg.covariance[i][j];
  return c;
}

}  // namespace civnav::convert
