// Scores beacon-slam's tags.csv against the GT_TAG_POSES of the input log (civnav-sim's walkers):
// each true tag pose matched with the estimate of the same tag and utime (the simulator stamps
// both at the tag's ranging epochs), per method (pf: the particle filter, toa: trilateration).
// Errors in the truth frame, and after the rigid SE(2) fit of the map (beacons.csv onto
// GT_BEACONS) applied to the tags: the frame the map was built in, which range-only SLAM cannot
// tie to the site without a survey. Used by bench/beacons/score_tags.cpp and the program tests.
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <civnav/beacon_map_t.hpp>
#include <civnav/pose2d_t.hpp>

#include "civnav/beacons/align.h"
#include "civnav/core/csv.h"

namespace civnav::bench {

struct TagScore {
  size_t truth = 0, matched = 0;  ///< true poses, and those with an estimate
  double rms = 0, max = 0;        ///< truth frame
  double rms_map_se2 = 0, max_map_se2 = 0;
};

struct TagScores {
  TagScore pf, toa;
  bool map_fitted = false;
  beacons::Rigid2 map_fit;
};

/// GT_BEACONS of a log as a beacons.csv (id,x,y,sxx,sxy,syy; covariance sigma_m^2): a "saved map"
/// for evaluating localization-only runs on a simulated or surveyed log, never for the estimator's
/// own input otherwise. Returns the number of beacons written.
inline size_t WriteTruthMap(const std::string& log_path, const std::string& csv_path,
                            double sigma_m) {
  lcm::LogFile log(log_path, "r");
  if (!log.good()) throw std::runtime_error("cannot read " + log_path);
  CsvWriter csv(csv_path, {"id", "x", "y", "sxx", "sxy", "syy"});
  size_t n = 0;
  for (const lcm::LogEvent* e = log.readNextEvent(); e; e = log.readNextEvent()) {
    if (e->channel != "GT_BEACONS") continue;
    beacon_map_t m;
    if (m.decode(e->data, 0, e->datalen) < 0) continue;
    for (const beacon_t& b : m.beacons) {
      csv.Row({static_cast<double>(b.id), b.x_m, b.y_m, sigma_m * sigma_m, 0.0, sigma_m * sigma_m});
      ++n;
    }
    break;
  }
  csv.Flush();
  return n;
}

/// path.tum against the log's GT_POSE: each truth pose with the path pose nearest in time, RMS in
/// the truth frame (*rows: the path's rows). For the robot path of any mode.
inline double PathAteTruthFrame(const std::string& log_path, const std::string& results_dir,
                                size_t* rows) {
  std::vector<std::pair<double, std::pair<double, double>>> path;  // t, (x, y)
  {
    std::ifstream in(results_dir + "/path.tum");
    double t, x, y, z, qx, qy, qz, qw;
    while (in >> t >> x >> y >> z >> qx >> qy >> qz >> qw) path.push_back({t, {x, y}});
  }
  *rows = path.size();
  if (path.empty()) return std::numeric_limits<double>::quiet_NaN();
  lcm::LogFile log(log_path, "r");
  if (!log.good()) throw std::runtime_error("cannot read " + log_path);
  double sum = 0.0;
  size_t n = 0;
  for (const lcm::LogEvent* e = log.readNextEvent(); e; e = log.readNextEvent()) {
    if (e->channel != "GT_POSE") continue;
    pose2d_t m;
    if (m.decode(e->data, 0, e->datalen) < 0) continue;
    const double tg = 1e-6 * static_cast<double>(m.utime);
    auto it = std::lower_bound(path.begin(), path.end(), tg,
                               [](const auto& p, double t) { return p.first < t; });
    if (it == path.end()) --it;
    if (it != path.begin() && std::fabs((it - 1)->first - tg) < std::fabs(it->first - tg)) --it;
    const double dx = it->second.first - m.x_m, dy = it->second.second - m.y_m;
    sum += dx * dx + dy * dy;
    ++n;
  }
  return n > 0 ? std::sqrt(sum / static_cast<double>(n)) : std::numeric_limits<double>::quiet_NaN();
}

inline TagScores ScoreTags(const std::string& log_path, const std::string& results_dir) {
  std::map<std::pair<int64_t, int32_t>, std::pair<double, double>> truth;
  std::map<int32_t, std::pair<double, double>> beacons_truth;
  {
    lcm::LogFile log(log_path, "r");
    if (!log.good()) throw std::runtime_error("cannot read " + log_path);
    for (const lcm::LogEvent* e = log.readNextEvent(); e; e = log.readNextEvent()) {
      if (e->channel == "GT_TAG_POSES") {
        pose2d_t m;
        if (m.decode(e->data, 0, e->datalen) < 0) continue;
        truth[{m.utime, m.id}] = {m.x_m, m.y_m};
      } else if (e->channel == "GT_BEACONS") {
        beacon_map_t m;
        if (m.decode(e->data, 0, e->datalen) < 0) continue;
        for (const beacon_t& b : m.beacons) beacons_truth[b.id] = {b.x_m, b.y_m};
      }
    }
  }
  TagScores s;
  {
    CsvReader csv(results_dir + "/beacons.csv");
    std::vector<std::string> f;
    std::vector<std::pair<double, double>> from, to;
    while (csv.Next(&f)) {
      const auto it = beacons_truth.find(std::stoi(f[0]));
      const double x = std::stod(f[1]), y = std::stod(f[2]);
      if (it == beacons_truth.end() || !std::isfinite(x) || !std::isfinite(y)) continue;
      from.push_back({x, y});
      to.push_back(it->second);
    }
    double rms = 0;
    s.map_fitted = beacons::FitRigid2(from, to, &s.map_fit, &rms);
  }
  CsvReader csv(results_dir + "/tags.csv");
  const int cu = csv.Column("utime"), ct = csv.Column("tag"), cx = csv.Column("x"),
            cy = csv.Column("y"), cm = csv.Column("method");
  if (cu < 0 || ct < 0 || cx < 0 || cy < 0 || cm < 0) {
    throw std::runtime_error(results_dir + "/tags.csv: missing a column");
  }
  std::vector<std::string> f;
  s.pf.truth = s.toa.truth = truth.size();
  while (csv.Next(&f)) {
    const auto it = truth.find({std::stoll(f[cu]), std::stoi(f[ct])});
    if (it == truth.end()) continue;
    TagScore& t = f[cm] == "pf" ? s.pf : s.toa;
    const double x = std::stod(f[cx]), y = std::stod(f[cy]);
    double ax = x, ay = y;
    if (s.map_fitted) s.map_fit.Apply(x, y, &ax, &ay);
    const double d = std::hypot(x - it->second.first, y - it->second.second);
    const double da = std::hypot(ax - it->second.first, ay - it->second.second);
    ++t.matched;
    t.rms += d * d;
    t.rms_map_se2 += da * da;
    t.max = std::max(t.max, d);
    t.max_map_se2 = std::max(t.max_map_se2, da);
  }
  for (TagScore* t : {&s.pf, &s.toa}) {
    if (t->matched == 0) continue;
    t->rms = std::sqrt(t->rms / static_cast<double>(t->matched));
    t->rms_map_se2 = std::sqrt(t->rms_map_se2 / static_cast<double>(t->matched));
  }
  return s;
}

}  // namespace civnav::bench
