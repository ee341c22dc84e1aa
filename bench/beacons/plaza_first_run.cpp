// A first run of BeaconSlam on CMU Plaza 1 (real UWB radios), bench-only: parses the dataset's
// text files itself (a minimal reader; the project's reader is libs/datasets' Plaza reader), starts
// at the first ground-truth pose (as the dataset's examples do), feeds odometry and ranges in time
// order, and scores beacons and path against the survey and GPS/INS truth, in the truth frame and
// after a rigid SE(2) fit. Truth is read only for the start pose and the score.
// Usage: civnav_plaza_first_run CONFIG.ini [PLAZA_DIR] [particles]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "civnav/beacons/settings.h"
#include "civnav/beacons/slam.h"
#include "civnav/core/config.h"

namespace {

using civnav::beacons::Pose2;

std::vector<std::vector<double>> ReadRows(const std::string& path, size_t columns) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("cannot read " + path);
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    std::vector<double> r(columns);
    bool ok = true;
    for (double& v : r) ok = ok && static_cast<bool>(s >> v);
    if (ok) rows.push_back(r);
  }
  return rows;
}

struct Fit {  // truth ~ R(theta) * est + t
  double c = 1, s = 0, tx = 0, ty = 0;
  void Apply(double& x, double& y) const {
    const double nx = c * x - s * y + tx, ny = s * x + c * y + ty;
    x = nx, y = ny;
  }
};

Fit FitSE2(const std::vector<std::pair<double, double>>& est,
           const std::vector<std::pair<double, double>>& truth) {
  double ex = 0, ey = 0, tx = 0, ty = 0;
  const double n = static_cast<double>(est.size());
  for (size_t i = 0; i < est.size(); ++i) {
    ex += est[i].first, ey += est[i].second, tx += truth[i].first, ty += truth[i].second;
  }
  ex /= n, ey /= n, tx /= n, ty /= n;
  double sc = 0, ss = 0;
  for (size_t i = 0; i < est.size(); ++i) {
    const double ax = est[i].first - ex, ay = est[i].second - ey;
    const double bx = truth[i].first - tx, by = truth[i].second - ty;
    sc += ax * bx + ay * by, ss += ax * by - ay * bx;
  }
  const double th = std::atan2(ss, sc);
  Fit f;
  f.c = std::cos(th), f.s = std::sin(th);
  f.tx = tx - (f.c * ex - f.s * ey), f.ty = ty - (f.s * ex + f.c * ey);
  return f;
}

void Errors(const std::vector<std::pair<double, double>>& est,
            const std::vector<std::pair<double, double>>& truth, const Fit& f, double& rms,
            double& max) {
  double sum = 0;
  max = 0;
  for (size_t i = 0; i < est.size(); ++i) {
    double x = est[i].first, y = est[i].second;
    f.Apply(x, y);
    const double e = std::hypot(x - truth[i].first, y - truth[i].second);
    sum += e * e, max = std::max(max, e);
  }
  rms = std::sqrt(sum / static_cast<double>(est.size()));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s CONFIG.ini [PLAZA_DIR] [particles]\n", argv[0]);
    return 2;
  }
  try {
    const std::string dir = argc > 2 ? argv[2] : "../shared/data/plaza1";
    civnav::Config config = civnav::Config::FromFile(argv[1]);
    if (argc > 3) config.Override("particles", "count", argv[3], "argv[3]");
    civnav::beacons::BeaconSlamSettings settings = civnav::beacons::LoadBeaconSlamSettings(config);
    config.CheckAllUsed();
    const auto dr = ReadRows(dir + "/Plaza1_DR.txt", 3);
    const auto td = ReadRows(dir + "/Plaza1_TD.txt", 4);
    const auto gt = ReadRows(dir + "/Plaza1_GT.txt", 4);
    const auto tl = ReadRows(dir + "/Plaza1_TL.txt", 3);
    civnav::beacons::BeaconSlam slam(settings);
    const auto utime = [](double t) { return static_cast<int64_t>(std::llround(t * 1e6)); };
    slam.SetInitialPose(Pose2{gt[0][1], gt[0][2], gt[0][3]}, utime(gt[0][0]));
    const std::clock_t c0 = std::clock();
    size_t i = 0, j = 0;
    while (i < dr.size() || j < td.size()) {
      if (j >= td.size() || (i < dr.size() && dr[i][0] <= td[j][0])) {
        const double d = dr[i][1], dth = dr[i][2];
        slam.Odometry(utime(dr[i][0]), d * std::cos(dth / 2), d * std::sin(dth / 2), dth);
        ++i;
      } else {
        slam.Ranges(utime(td[j][0]), {{static_cast<int32_t>(td[j][2]), td[j][3]}});
        ++j;
      }
    }
    const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    // Beacons.
    std::map<int, std::pair<double, double>> survey;
    for (const auto& r : tl) survey[static_cast<int>(r[0])] = {r[1], r[2]};
    std::vector<std::pair<double, double>> est, truth;
    int missing = 0;
    for (const auto& b : slam.Map()) {
      std::printf("beacon %d state %s ranges %llu est (%.2f, %.2f) survey (%.2f, %.2f)\n", b.id,
                  civnav::beacons::ToString(b.state), static_cast<unsigned long long>(b.ranges),
                  b.x, b.y, survey[b.id].first, survey[b.id].second);
      if (b.state == civnav::beacons::BeaconState::kGathering) {
        ++missing;
        continue;
      }
      est.push_back({b.x, b.y});
      truth.push_back(survey[b.id]);
    }
    double rms_gt = 0, max_gt = 0, rms_fit = 0, max_fit = 0;
    if (!est.empty()) {
      Errors(est, truth, Fit{}, rms_gt, max_gt);
      Errors(est, truth, FitSE2(est, truth), rms_fit, max_fit);
    }
    // Path ATE: each path pose against the truth nearest in time (GT every ~0.2 s).
    const auto path = slam.BestPath();
    const auto& times = slam.PathTimes();
    std::vector<std::pair<double, double>> pe, pt;
    size_t g = 0;
    for (size_t k = 0; k < path.size(); ++k) {
      const double t = static_cast<double>(times[k]) * 1e-6;
      while (g + 1 < gt.size() && std::fabs(gt[g + 1][0] - t) <= std::fabs(gt[g][0] - t)) ++g;
      if (std::fabs(gt[g][0] - t) > 0.5) continue;
      pe.push_back({path[k].x, path[k].y});
      pt.push_back({gt[g][1], gt[g][2]});
    }
    double ate_gt = 0, ate_max = 0, ate_fit = 0, ate_fit_max = 0;
    Errors(pe, pt, Fit{}, ate_gt, ate_max);
    Errors(pe, pt, FitSE2(pe, pt), ate_fit, ate_fit_max);
    const auto cal = slam.MeanCalibration();
    const auto& c = slam.counters();
    std::printf(
        "particles=%d beacons=%zu missing=%d\n"
        "beacons truth frame: rms %.3f m max %.3f m | after SE(2) fit: rms %.3f m max %.3f m\n"
        "path ATE truth frame: %.3f m | after SE(2) fit: %.3f m (%zu poses)\n"
        "calibration scale %.4f bias %.3f m, heading bias %.2e rad/m\n"
        "odometry %llu ranges %llu resamplings %llu outliers %llu filter_cpu_s=%.3f\n",
        settings.particles, slam.Map().size(), missing, rms_gt, max_gt, rms_fit, max_fit, ate_gt,
        ate_fit, pe.size(), cal.scale, cal.bias_m, slam.MeanHeadingBias(),
        static_cast<unsigned long long>(c.odometry), static_cast<unsigned long long>(c.ranges),
        static_cast<unsigned long long>(c.resamplings), static_cast<unsigned long long>(c.outliers),
        cpu);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  return 0;
}
