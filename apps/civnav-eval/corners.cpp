// civnav-eval, corners: GT_CORNERS (civnav-sim's rooms stream) against CIVNAV_CORNERS
// (corner-extractor), matched per profile by utime with civnav/eval/corners.h.
#include "corners.h"

#include <lcm/lcm-cpp.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>

#include <civnav/corner_list_t.hpp>
#include "civnav/core/csv.h"
#include "civnav/eval/corners.h"
#include "civnav/plot/plot.h"
#include "decode.h"

namespace civnav::evalapp {

namespace {

namespace fs = std::filesystem;
using eval::EvalCorner;

std::vector<EvalCorner> ToEval(const corner_list_t& m) {
  std::vector<EvalCorner> out;
  for (const corner_t& k : m.corners) {
    EvalCorner c;
    c.x_m = k.x_m;
    c.z_m = k.z_m;
    c.wild1 = (k.flags & corner_t::WILDCARD_1) != 0;
    c.wild2 = (k.flags & corner_t::WILDCARD_2) != 0;
    c.theta1_rad = c.wild1 ? 0 : k.theta1_rad;
    c.theta2_rad = c.wild2 ? 0 : k.theta2_rad;
    c.sigma_m = eval::PositionSigma(k.covariance[0][0], k.covariance[0][1], k.covariance[1][1]);
    out.push_back(c);
  }
  return out;
}

// utime -> corners of the messages on `channel`; undecodable or invalid ones counted in *bad.
std::map<int64_t, std::vector<EvalCorner>> ReadCorners(const std::string& path,
                                                       const std::string& channel, uint64_t* bad) {
  lcm::LogFile log(path, "r");
  if (!log.good()) throw std::runtime_error("cannot read log '" + path + "'");
  std::map<int64_t, std::vector<EvalCorner>> out;
  while (const lcm::LogEvent* ev = log.readNextEvent()) {
    if (ev->channel != channel) continue;
    corner_list_t m;
    if (!Decode(ev, &m)) {
      ++*bad;
      continue;
    }
    out[m.utime] = ToEval(m);
  }
  return out;
}

std::string Num(double v, int precision = 4) {
  std::ostringstream s;
  s << std::setprecision(precision) << v;
  return s.str();
}

std::string Band(double lo, double hi) {
  if (lo == 0) return "< " + Num(hi) + " m";
  if (!std::isfinite(hi)) return "> " + Num(lo) + " m";
  return Num(lo) + "-" + Num(hi) + " m";
}

}  // namespace

bool LogHasChannel(const std::string& path, const std::string& channel) {
  lcm::LogFile log(path, "r");
  if (!log.good()) throw std::runtime_error("cannot read log '" + path + "'");
  while (const lcm::LogEvent* ev = log.readNextEvent())
    if (ev->channel == channel) return true;
  return false;
}

int RunCorners(const std::string& truth_path, const std::string& run_path, const std::string& out,
               const CornerEvalOptions& o, std::string* summary_line) {
  uint64_t bad = 0;
  const auto truth = ReadCorners(truth_path, o.truth_channel, &bad);
  const auto run = ReadCorners(run_path, o.corners_channel, &bad);
  const auto ambiguous = ReadCorners(truth_path, o.ambiguous_channel, &bad);
  if (truth.empty())
    throw std::runtime_error("no " + o.truth_channel + " messages in " + truth_path);
  eval::MatchOptions mo;
  mo.min_radius_m = o.min_radius_m;
  mo.sigma_factor = o.sigma_factor;
  mo.max_range_m = o.max_range_m;
  const double inf = std::numeric_limits<double>::infinity();
  eval::CornerScorer bands(mo, {0, 1, 3, inf});
  std::vector<double> fine_edges;
  for (double r = 0; r < o.max_range_m + 1e-9; r += 0.5) fine_edges.push_back(r);
  fine_edges.push_back(inf);
  eval::CornerScorer fine(mo, fine_edges);
  fs::create_directories(out);
  CsvWriter matches((fs::path(out) / "corner_matches.csv").string(),
                    {"utime", "truth_id", "detection_id", "range_m", "error_m", "truth_wild1",
                     "truth_wild2", "wild1", "wild2"});
  CsvWriter misses((fs::path(out) / "corner_misses.csv").string(),
                   {"utime", "kind", "id", "x_m", "z_m", "range_m", "wild1", "wild2"});
  size_t profiles = 0, missing = 0;
  for (const auto& [utime, t] : truth) {
    const auto it = run.find(utime);
    if (it == run.end()) ++missing;  // no corner list: every true corner is missed
    static const std::vector<EvalCorner> kNone;
    const auto& d = it == run.end() ? kNone : it->second;
    ++profiles;
    const auto amb = ambiguous.find(utime);
    const auto& ign = amb == ambiguous.end() ? kNone : amb->second;
    fine.Add(t, d, ign);
    const std::vector<eval::CornerMatch> found = bands.Add(t, d, ign);
    std::vector<bool> mt(t.size(), false), mdet(d.size(), false);
    for (const eval::CornerMatch& m : found) mt[m.truth] = mdet[m.detection] = true;
    for (int side = 0; side < 2; ++side) {
      const auto& list = side == 0 ? t : d;
      for (size_t i = 0; i < list.size(); ++i) {
        if ((side == 0 ? mt[i] : mdet[i]) || !(list[i].Range() <= o.max_range_m)) continue;
        misses.Begin()
            .Int(utime)
            .Str(side == 0 ? "missed_truth" : "false_detection")
            .Int(static_cast<int64_t>(i))
            .Real(list[i].x_m)
            .Real(list[i].z_m)
            .Real(list[i].Range())
            .Int(list[i].wild1)
            .Int(list[i].wild2)
            .End();
      }
    }
    for (const eval::CornerMatch& m : found)
      matches.Begin()
          .Int(utime)
          .Int(static_cast<int64_t>(m.truth))
          .Int(static_cast<int64_t>(m.detection))
          .Real(t[m.truth].Range())
          .Real(m.distance_m)
          .Int(t[m.truth].wild1)
          .Int(t[m.truth].wild2)
          .Int(d[m.detection].wild1)
          .Int(d[m.detection].wild2)
          .End();
  }
  size_t unmatched_lists = 0;
  for (const auto& [utime, d] : run) unmatched_lists += truth.count(utime) == 0;

  CsvWriter table((fs::path(out) / "corners_bands.csv").string(),
                  {"band", "lo_m", "hi_m", "truths", "detections", "matched_truths",
                   "matched_detections", "precision", "recall", "f1", "median_error_m"});
  std::vector<eval::BandScore> rows = bands.bands();
  rows.push_back(bands.Total());
  std::ofstream md((fs::path(out) / "report.md").string());
  const eval::BandScore all = bands.Total();
  md << "# civnav-eval report: corners\n\n- truth: `" << truth_path << "` (" << o.truth_channel
     << ")\n- run: `" << run_path << "` (" << o.corners_channel << ")\n- profiles: " << profiles
     << " (without a corner list: " << missing
     << "), corner lists without truth: " << unmatched_lists
     << ", undecodable or invalid messages: " << bad
     << "\n- matching: one-to-one, closest pairs first, within max(" << Num(o.min_radius_m)
     << " m, " << Num(o.sigma_factor) << " sigma) of the detection (sigma: the square root of "
     << "the largest eigenvalue of its position covariance); range cap " << Num(o.max_range_m)
     << " m (corners beyond it are left out on both sides); detections of borderline true corners ("
     << o.ambiguous_channel
     << ", neither required nor counted as false): " << bands.ignored_detections() << "\n\n"
     << "| band | truths | detections | precision | recall | F1 | median error (m) |\n"
        "|---|---|---|---|---|---|---|\n";
  for (size_t i = 0; i < rows.size(); ++i) {
    const eval::BandScore& b = rows[i];
    const bool total = i + 1 == rows.size();
    const std::string name = total ? "all" : Band(b.lo_m, b.hi_m);
    const double med = bands.MedianPositionError(total ? 0 : b.lo_m, total ? inf : b.hi_m);
    md << "| " << name << " | " << b.truths << " | " << b.detections << " | " << Num(b.Precision())
       << " | " << Num(b.Recall()) << " | " << Num(b.F1()) << " | " << Num(med) << " |\n";
    table.Begin()
        .Str(name)
        .Real(b.lo_m)
        .Real(b.hi_m)
        .Int(static_cast<int64_t>(b.truths))
        .Int(static_cast<int64_t>(b.detections))
        .Int(static_cast<int64_t>(b.matched_truths))
        .Int(static_cast<int64_t>(b.matched_detections))
        .Real(b.Precision())
        .Real(b.Recall())
        .Real(b.F1())
        .Real(med)
        .End();
  }
  const double med2 = bands.MedianPositionError(1.5, 2.5);
  const double wild = bands.occluded_matched() == 0
                          ? std::nan("")
                          : static_cast<double>(bands.occluded_flags_right()) /
                                static_cast<double>(bands.occluded_matched());
  md << "\n- median position error at 2 m (true range 1.5-2.5 m): " << Num(med2) << " m\n"
     << "- angle errors (angles visible in both): median " << Num(bands.MedianAngleError())
     << " rad, 95th percentile " << Num(bands.AngleErrorQuantile(0.95)) << " rad ("
     << bands.angle_samples() << " angles)\n"
     << "- occluded true corners (a wildcard): " << bands.occluded_truths() << ", matched "
     << bands.occluded_matched() << ", wildcards right " << bands.occluded_flags_right() << " ("
     << Num(wild) << ")\n"
     << "- two-line true corners matched: " << bands.two_line_matched() << ", no wildcard in the "
     << "detection: " << bands.two_line_flags_right()
     << "\n\n![F1 against range](corners_f1_range.png)\n";

  CsvWriter fcsv((fs::path(out) / "corners_f1_range.csv").string(),
                 {"lo_m", "hi_m", "truths", "detections", "precision", "recall", "f1"});
  plot::Axes ax;
  ax.title = "corners: F1 against range (0.5 m bins)";
  ax.xlabel = "range (m)";
  ax.ylabel = "F1, precision, recall";
  ax.ylim = std::make_pair(0.0, 1.05);
  plot::Series f1, p, r;
  f1.label = "F1";
  p.label = "precision";
  r.label = "recall";
  for (plot::Series* s : {&f1, &p, &r}) s->style = plot::Style::kLinePoints;
  for (const eval::BandScore& b : fine.bands()) {
    fcsv.Begin()
        .Real(b.lo_m)
        .Real(b.hi_m)
        .Int(static_cast<int64_t>(b.truths))
        .Int(static_cast<int64_t>(b.detections))
        .Real(b.Precision())
        .Real(b.Recall())
        .Real(b.F1())
        .End();
    if (!std::isfinite(b.hi_m)) continue;
    const double mid = 0.5 * (b.lo_m + b.hi_m);
    f1.x.push_back(mid);
    f1.y.push_back(b.F1());
    p.x.push_back(mid);
    p.y.push_back(b.Precision());
    r.x.push_back(mid);
    r.y.push_back(b.Recall());
  }
  ax.series = {f1, p, r};
  plot::SavePng(ax, (fs::path(out) / "corners_f1_range.png").string());
  *summary_line = "civnav-eval: corners: " + std::to_string(profiles) + " profiles, precision " +
                  Num(all.Precision()) + ", recall " + Num(all.Recall()) + ", F1 " + Num(all.F1()) +
                  ", median error " + Num(bands.MedianPositionError()) + " m (at 2 m " + Num(med2) +
                  " m), wildcards right " + Num(wild) + "; report " + out + "/report.md";
  std::cout << *summary_line << "\n";
  return 0;
}

}  // namespace civnav::evalapp
