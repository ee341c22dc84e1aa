// BeaconSlam on a CMU range-only data set (Plaza 1: real UWB radios) without the program around it:
// the folder read by libs/datasets' Plaza reader (the one civnav-import plaza uses), odometry and
// ranges fed in time order from the first ground-truth pose (as the data set's examples start),
// and the result scored by libs/eval's planar scoring (the one civnav-eval uses): beacons against
// the survey and the path against the GPS/INS truth, in the truth frame and after a rigid SE(2)
// fit. Truth is read only for the start pose and the score. For the program's figures use
// bench/beacons/plaza_runs.sh (civnav-import -> beacon-slam -> civnav-eval).
// Usage: civnav_plaza_first_run CONFIG.ini [PLAZA_DIR] [particles]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "civnav/beacons/settings.h"
#include "civnav/beacons/slam.h"
#include "civnav/core/config.h"
#include "civnav/datasets/plaza.h"
#include "civnav/eval/planar.h"

namespace {

namespace plaza = civnav::datasets::plaza;
using civnav::eval::PlanarEstimate;

PlanarEstimate At(int64_t utime, int32_t id, double x, double y) {
  PlanarEstimate e;
  e.utime = utime;
  e.id = id;
  e.x = x;
  e.y = y;
  return e;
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
    const civnav::beacons::BeaconSlamSettings settings =
        civnav::beacons::LoadBeaconSlamSettings(config);
    config.CheckAllUsed();
    const plaza::Dataset d = plaza::ReadFolder(dir);
    for (const auto& issue : d.issues) std::fprintf(stderr, "%s\n", issue.ToString().c_str());
    if (d.ground_truth.empty() || d.survey.empty()) {
      throw std::runtime_error(dir + ": needs *_GT.txt and *_TL.txt (start pose and score)");
    }
    // Odometry and ranges in time order (stable: odometry first at equal times), as the importer.
    struct Input {
      int64_t utime;
      const plaza::OdometryStep* step;
      const plaza::Range* range;
    };
    std::vector<Input> inputs;
    for (const auto& s : d.odometry) inputs.push_back({plaza::SecondsToUtime(s.t_s), &s, nullptr});
    for (const auto& r : d.ranges) inputs.push_back({plaza::SecondsToUtime(r.t_s), nullptr, &r});
    std::stable_sort(inputs.begin(), inputs.end(),
                     [](const Input& a, const Input& b) { return a.utime < b.utime; });
    civnav::beacons::BeaconSlam slam(settings);
    const plaza::StampedPose& g0 = d.ground_truth.front();
    slam.SetInitialPose({g0.pose.x_m, g0.pose.y_m, g0.pose.theta_rad},
                        plaza::SecondsToUtime(g0.t_s));
    // The robot's radio: the most frequent sender (Plaza 1: 2), as civnav-import.
    std::map<int, size_t> senders;
    for (const auto& r : d.ranges) ++senders[r.sender_id];
    int robot = 0;
    for (const auto& [id, n] : senders) robot = n > senders[robot] ? id : robot;
    const std::clock_t c0 = std::clock();
    for (const Input& in : inputs) {
      if (in.step) {
        const plaza::Pose inc = plaza::StepIncrement(*in.step);
        slam.Odometry(in.utime, inc.x_m, inc.y_m, inc.theta_rad);
      } else if (in.range->sender_id == robot) {
        slam.Ranges(in.utime, {{in.range->beacon_id, in.range->range_m}});
      }
    }
    const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;

    std::vector<PlanarEstimate> beacons, survey, path, truth;
    for (const auto& b : slam.Map()) {
      PlanarEstimate e = At(0, b.id, b.x, b.y);
      if (b.state == civnav::beacons::BeaconState::kGathering) e.x = e.y = std::nan("");
      e.sxx = b.sxx;
      e.sxy = b.sxy;
      e.syy = b.syy;
      beacons.push_back(e);
      std::printf("beacon %d state %s ranges %llu est (%.2f, %.2f)\n", b.id,
                  civnav::beacons::ToString(b.state), static_cast<unsigned long long>(b.ranges),
                  b.x, b.y);
    }
    for (const auto& s : d.survey) survey.push_back(At(0, s.id, s.x_m, s.y_m));
    const auto best = slam.BestPath();
    const auto& times = slam.PathTimes();
    for (size_t k = 0; k < best.size() && k < times.size(); ++k) {
      path.push_back(At(times[k], -1, best[k].x, best[k].y));
    }
    for (const auto& g : d.ground_truth) {
      truth.push_back(At(plaza::SecondsToUtime(g.t_s), -1, g.pose.x_m, g.pose.y_m));
    }
    const civnav::eval::MapScore m = civnav::eval::ScoreMap(beacons, survey);
    const civnav::eval::PathScore p = civnav::eval::ScorePath(path, truth, 100000);
    const auto cal = slam.MeanCalibration();
    const auto& c = slam.counters();
    std::printf(
        "particles=%d beacons=%zu/%zu missing=%zu\n"
        "beacons truth frame: rms %.3f m max %.3f m | after SE(2) fit: rms %.3f m max %.3f m | "
        "similarity scale %.4f\n"
        "path ATE truth frame: %.3f m | after SE(2) fit: %.3f m (%zu of %zu truth poses within "
        "0.1 s, coverage %.1f %%)\n"
        "calibration scale %.4f bias %.3f m, heading bias %.2e rad/m\n"
        "odometry %llu ranges %llu resamplings %llu outliers %llu filter_cpu_s=%.3f\n",
        settings.particles, m.matched.size(), m.truth_count, m.missing.size(), m.truth_frame.rms,
        m.truth_frame.max, m.fitted.rms, m.fitted.max, m.similarity.scale, p.truth_frame.rms,
        p.fitted.rms, p.matched.size(), p.truth_count, 100 * p.coverage, cal.scale, cal.bias_m,
        slam.MeanHeadingBias(), static_cast<unsigned long long>(c.odometry),
        static_cast<unsigned long long>(c.ranges), static_cast<unsigned long long>(c.resamplings),
        static_cast<unsigned long long>(c.outliers), cpu);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  return 0;
}
