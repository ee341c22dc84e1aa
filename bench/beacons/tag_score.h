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
