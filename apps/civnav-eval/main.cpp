// civnav-eval: a recorded run and its ground truth -> report.md, CSV tables and PNG plots.
//
//   civnav-eval --truth SIM.lcmlog --run RUN.lcmlog --results DIR [--channels FILE]
//               [--max-range M] [--beacons FILE] [--path FILE] [--tags FILE] [--time-tolerance S]
//
// FILE: an INI with one section [channels] naming the channels when they are not the defaults
// (keys truth, truth_chain, displacement, track, chain), checked as strictly as any config.
//
// Corners: when the truth log carries GT_CORNERS (civnav-sim's rooms stream), the run's
// CIVNAV_CORNERS (corner-extractor) are scored against them instead (corners.cpp);
// --max-range M is the range cap of that matching (default 10 m).
//
// Beacons: when the truth log carries GT_BEACONS or GT_POSE (civnav-sim's beacons stream, the
// importers), the run's CIVNAV_BEACON_MAP / CIVNAV_ROBOT_POSE / CIVNAV_TAG_POSES (beacon-slam) and
// the files of --beacons, --path, --tags are scored against them (beacons.cpp).
//
// Displacement: Truth from GT_DISPLACEMENT / GT_CHAIN (civnav-sim), estimates
// from CIVNAV_DISPLACEMENT (per-frame solves), CIVNAV_DISPLACEMENT_TRACK (EKF) and CIVNAV_CHAIN.
// Both logs may be the same file. Estimates are matched to the truth by module and utime.
#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

#include "beacons.h"
#include "civnav/convert/displacement.h"
#include "civnav/core/csv.h"
#include "civnav/core/time.h"
#include "civnav/eval/scoring.h"
#include "civnav/plot/plot.h"
#include "civnav/runtime/program.h"
#include "corners.h"
#include "decode.h"
#include "stripes.h"

namespace {

using civnav::displacement::Matrix6;
using civnav::displacement::Vector6;
namespace fs = std::filesystem;

const char* const kNames[6] = {"x", "y", "z", "theta", "phi", "psi"};
const char* const kUnits[6] = {"m", "m", "m", "rad", "rad", "rad"};

struct Estimate {
  Vector6 pose;
  Matrix6 cov;
  int status;
};
using Key = std::pair<int, int64_t>;  // module (or station), utime

struct Channels {
  std::string truth = "GT_DISPLACEMENT";
  std::string truth_chain = "GT_CHAIN";
  std::string displacement = "CIVNAV_DISPLACEMENT";
  std::string track = "CIVNAV_DISPLACEMENT_TRACK";
  std::string chain = "CIVNAV_CHAIN";
  std::string truth_corners = "GT_CORNERS";
  std::string truth_corners_ambiguous = "GT_CORNERS_AMBIGUOUS";
  std::string corners = "CIVNAV_CORNERS";
  civnav::evalapp::BeaconEvalOptions beacons;  // its channel names (truth_beacons, ...)
  std::string truth_stripes = "GT_STRIPE_CENTRES";
  std::string truth_reflections = "GT_STRIPE_REFLECTIONS";
  std::string profiles = "CIVNAV_RANGE_PROFILES";
};

Channels LoadChannels(const std::string& path) {
  Channels c;
  if (path.empty()) return c;
  const civnav::Config config = civnav::Config::FromFile(path);
  c.truth = config.GetStringOr("channels", "truth", c.truth);
  c.truth_chain = config.GetStringOr("channels", "truth_chain", c.truth_chain);
  c.displacement = config.GetStringOr("channels", "displacement", c.displacement);
  c.track = config.GetStringOr("channels", "track", c.track);
  c.chain = config.GetStringOr("channels", "chain", c.chain);
  c.truth_corners = config.GetStringOr("channels", "truth_corners", c.truth_corners);
  c.corners = config.GetStringOr("channels", "corners", c.corners);
  c.truth_corners_ambiguous =
      config.GetStringOr("channels", "truth_corners_ambiguous", c.truth_corners_ambiguous);
  c.truth_stripes = config.GetStringOr("channels", "truth_stripes", c.truth_stripes);
  c.truth_reflections = config.GetStringOr("channels", "truth_reflections", c.truth_reflections);
  c.profiles = config.GetStringOr("channels", "profiles", c.profiles);
  auto& b = c.beacons;
  for (auto [key, value] : {std::pair<const char*, std::string*>{"truth_beacons", &b.truth_beacons},
                            {"truth_pose", &b.truth_pose},
                            {"truth_tags", &b.truth_tags},
                            {"beacon_map", &b.beacon_map},
                            {"robot_pose", &b.robot_pose},
                            {"tag_poses", &b.tag_poses}}) {
    *value = config.GetStringOr("channels", key, *value);
  }
  config.CheckAllUsed();
  return c;
}

struct Logs {
  std::map<Key, Vector6> truth, truth_chain;
  std::map<Key, Estimate> solve, ekf, chain;
};

using civnav::evalapp::Decode;

void Read(const std::string& path, bool truth, const Channels& ch, Logs* logs, uint64_t* bad) {
  lcm::LogFile log(path, "r");
  if (!log.good()) throw std::runtime_error("cannot read log '" + path + "'");
  while (const lcm::LogEvent* ev = log.readNextEvent()) {
    if (truth && ev->channel == ch.truth) {
      civnav::displacement_t m;
      if (!Decode(ev, &m)) {
        ++*bad;
        continue;
      }
      logs->truth[{m.module, m.utime}] = civnav::convert::PoseOf(m);
    } else if (truth && ev->channel == ch.truth_chain) {
      civnav::chain_t m;
      if (!Decode(ev, &m)) {
        ++*bad;
        continue;
      }
      for (const auto& s : m.stations) {
        Vector6 p;
        for (int i = 0; i < 6; ++i) p[i] = s.pose[i];
        logs->truth_chain[{s.station, m.utime}] = p;
      }
    } else if (!truth && (ev->channel == ch.displacement || ev->channel == ch.track)) {
      civnav::displacement_t m;
      if (!Decode(ev, &m)) {
        ++*bad;
        continue;
      }
      auto& dst = ev->channel == ch.displacement ? logs->solve : logs->ekf;
      dst[{m.module, m.utime}] = {civnav::convert::PoseOf(m), civnav::convert::CovarianceOf(m),
                                  m.status};
    } else if (!truth && ev->channel == ch.chain) {
      civnav::chain_t m;
      if (!Decode(ev, &m)) {
        ++*bad;
        continue;
      }
      for (const auto& s : m.stations) {
        Estimate e;
        for (int i = 0; i < 6; ++i) {
          e.pose[i] = s.pose[i];
          for (int j = 0; j < 6; ++j) e.cov(i, j) = s.covariance[i][j];
        }
        e.status = 0;
        logs->chain[{s.station, m.utime}] = e;
      }
    }
  }
}

using civnav::eval::ErrorStats;

std::string Num(double v) {
  std::ostringstream s;
  s << std::setprecision(4) << v;
  return s.str();
}

void WriteStats(const std::vector<const ErrorStats*>& all, civnav::CsvWriter* csv,
                std::ostream& md) {
  md << "| estimate | frames | parameter | RMSE | mean error | RMS reported sigma | RMSE / sigma "
        "|\n"
        "|---|---|---|---|---|---|---|\n";
  for (const ErrorStats* s : all) {
    for (int i = 0; i < 6; ++i) {
      const double mean = s->MeanError(i);
      md << "| " << s->name() << " | " << s->n() << " | " << kNames[i] << " (" << kUnits[i]
         << ") | " << Num(s->Rmse(i)) << " | " << Num(mean) << " | " << Num(s->RmsSigma(i)) << " | "
         << Num(s->Rmse(i) / s->RmsSigma(i)) << " |\n";
      csv->Begin()
          .Str(s->name())
          .Int(static_cast<int64_t>(s->n()))
          .Str(kNames[i])
          .Real(s->Rmse(i))
          .Real(mean)
          .Real(s->RmsSigma(i))
          .End();
    }
  }
  md << "\n| estimate | mean NEES (all but z, given z; 5 dof) | 95% band | mean NEES (6 dof) | 95% "
        "band |\n"
        "|---|---|---|---|---|\n";
  for (const ErrorStats* s : all) {
    if (s->n() == 0) continue;
    const auto b5 = civnav::eval::NeesBand(5, s->n());
    const auto b6 = civnav::eval::NeesBand(6, s->n());
    const double m5 = s->MeanNeesGivenZ();
    const double m6 = s->MeanNees();
    md << "| " << s->name() << " | " << Num(m5)
       << (m5 >= b5.first && m5 <= b5.second ? " (in)" : " (OUT)") << " | [" << Num(b5.first)
       << ", " << Num(b5.second) << "] | " << Num(m6)
       << (m6 >= b6.first && m6 <= b6.second ? " (in)" : " (OUT)") << " | [" << Num(b6.first)
       << ", " << Num(b6.second) << "] |\n";
  }
  md << "\nThe 95% band assumes independent frames: it fits per-frame solves; an EKF's errors are "
        "correlated in time, so its mean NEES is only indicative. The 6-dof NEES includes z: for a "
        "module without a distance meter its error is the structure's motion along the beams, "
        "scored against the z prior (see the per-module table).\n\n";
}

// Per module: what the solves say about z, the distance along the beams. A module with a distance
// meter measures z (sigma about the meter's); one without holds it at its prior, so its z error
// is the structure's own motion along the beams and its reported sigma the prior's.
void WriteZPerModule(const std::vector<ErrorStats>& modules, std::ostream& md) {
  md << "## Per module: z along the beams (per-frame solves)\n\n"
        "| module | frames | z RMSE (m) | z RMS reported sigma (m) | z RMSE / sigma | mean NEES (6 "
        "dof) | 95% band |\n"
        "|---|---|---|---|---|---|---|\n";
  for (const ErrorStats& s : modules) {
    if (s.n() == 0) continue;
    const auto b6 = civnav::eval::NeesBand(6, s.n());
    const double m6 = s.MeanNees();
    md << "| " << s.name() << " | " << s.n() << " | " << Num(s.Rmse(2)) << " | "
       << Num(s.RmsSigma(2)) << " | " << Num(s.Rmse(2) / s.RmsSigma(2)) << " | " << Num(m6)
       << (m6 >= b6.first && m6 <= b6.second ? " (in)" : " (OUT)") << " | [" << Num(b6.first)
       << ", " << Num(b6.second) << "] |\n";
  }
  md << "\nA module with a distance meter reports z to about the meter's sigma, and its 6-dof NEES "
        "scores all six parameters. Without one, z is held at its prior: its error is the "
        "structure's motion along the beams (drift, thermal expansion), which the spots cannot "
        "see, and the reported sigma is the prior's; a 6-dof NEES below the band then says the "
        "prior is wider than the motion, above it that the structure moved farther than the "
        "prior allows.\n\n";
}

void PlotErrors(const ErrorStats& a, const ErrorStats* b, const std::string& title,
                const std::string& path) {
  civnav::plot::Figure fig;
  fig.title = title;
  fig.columns = 2;
  for (int i : {0, 1, 5, 3, 4, 2}) {
    civnav::plot::Axes ax;
    ax.xlabel = "time (s)";
    ax.ylabel = std::string(kNames[i]) + " error (" + kUnits[i] + ")";
    for (const ErrorStats* s : {&a, b}) {
      if (s == nullptr || s->n() == 0) continue;
      civnav::plot::Series ser;
      ser.label = s->name() + " (band: +-2 sigma)";
      ser.x = s->t_s();
      ser.style = s == &a ? civnav::plot::Style::kPoints : civnav::plot::Style::kLine;
      for (size_t k = 0; k < s->n(); ++k) {
        ser.y.push_back(s->errors()[k][i]);
        ser.band_lo.push_back(-2 * s->sigmas()[k][i]);
        ser.band_hi.push_back(2 * s->sigmas()[k][i]);
      }
      ax.series.push_back(std::move(ser));
    }
    fig.panels.push_back(std::move(ax));
  }
  civnav::plot::SavePng(fig, path);
}

int Run(const std::string& truth_path, const std::string& run_path, const std::string& out,
        const Channels& ch, double max_range_m, const std::string& reference,
        std::string* summary_line) {
  if (civnav::evalapp::HasBeaconTruth(truth_path, ch.beacons)) {
    return civnav::evalapp::RunBeacons(truth_path, run_path, out, ch.beacons, summary_line);
  }
  if (civnav::evalapp::LogHasChannel(truth_path, ch.truth_stripes)) {
    civnav::evalapp::StripeEvalOptions o{ch.truth_stripes, ch.truth_reflections, ch.profiles,
                                         reference};
    return civnav::evalapp::RunStripes(truth_path, run_path, out, o, summary_line);
  }
  if (civnav::evalapp::LogHasChannel(truth_path, ch.truth_corners)) {
    civnav::evalapp::CornerEvalOptions o;
    o.truth_channel = ch.truth_corners;
    o.corners_channel = ch.corners;
    o.ambiguous_channel = ch.truth_corners_ambiguous;
    o.max_range_m = max_range_m;
    return civnav::evalapp::RunCorners(truth_path, run_path, out, o, summary_line);
  }
  Logs logs;
  uint64_t bad = 0;
  Read(truth_path, true, ch, &logs, &bad);
  Read(run_path, false, ch, &logs, &bad);
  if (logs.truth.empty()) throw std::runtime_error("no " + ch.truth + " messages in " + truth_path);
  fs::create_directories(out);
  int64_t t0 = logs.truth.begin()->first.second;
  for (const auto& [key, pose] : logs.truth) t0 = std::min(t0, key.second);
  int modules = 0;
  for (const auto& [k, v] : logs.truth) modules = std::max(modules, k.first + 1);

  civnav::CsvWriter errors((fs::path(out) / "errors.csv").string(),
                           {"utime", "module", "estimate", "ex_m", "ey_m", "ez_m", "etheta_rad",
                            "ephi_rad", "epsi_rad", "status"});
  ErrorStats solve_all("solve"), ekf_all("ekf"), solve_m0("solve"), ekf_m0("ekf");
  std::vector<ErrorStats> solve_per_module;
  for (int m = 0; m < modules; ++m) solve_per_module.emplace_back("module " + std::to_string(m));
  size_t unmatched = 0;
  for (const auto* src : {&logs.solve, &logs.ekf}) {
    const bool is_solve = src == &logs.solve;
    for (const auto& [key, est] : *src) {
      const auto it = logs.truth.find(key);
      if (it == logs.truth.end()) {
        ++unmatched;
        continue;
      }
      const Vector6 e = est.pose - it->second;
      auto r = errors.Begin();
      r.Int(key.second).Int(key.first).Str(is_solve ? "solve" : "ekf");
      for (int i = 0; i < 6; ++i) r.Real(e[i]);
      r.Int(est.status).End();
      // Failed solves are listed, not scored: only the statuses that mean "use this estimate"
      // (displacement::Usable, as the estimator publishes them) are.
      if (est.status != civnav::displacement_t::STATUS_CONVERGED &&
          est.status != civnav::displacement_t::STATUS_RANK_DEFICIENT)
        continue;
      const double t = static_cast<double>(key.second - t0) * 1e-6;
      (is_solve ? solve_all : ekf_all).Add(t, e, est.cov);
      if (is_solve && key.first < modules) solve_per_module[key.first].Add(t, e, est.cov);
      if (key.first == 0) (is_solve ? solve_m0 : ekf_m0).Add(t, e, est.cov);
    }
  }

  if (solve_all.n() == 0 && ekf_all.n() == 0)
    throw std::runtime_error("no estimate in " + run_path + " matches the truth (channels " +
                             ch.displacement + " and " + ch.track + ", by module and utime)");
  // Chain: every station against the true chain.
  int stations = 0;
  for (const auto& [k, v] : logs.truth_chain) stations = std::max(stations, k.first + 1);
  std::vector<ErrorStats> per_station;
  for (int s = 0; s < stations; ++s) per_station.emplace_back("station " + std::to_string(s));
  for (const auto& [key, est] : logs.chain) {
    const auto it = logs.truth_chain.find(key);
    if (it == logs.truth_chain.end() || key.first == 0) continue;
    Matrix6 c = est.cov;
    per_station[key.first].Add(static_cast<double>(key.second - t0) * 1e-6, est.pose - it->second,
                               c);
  }

  std::ofstream md((fs::path(out) / "report.md").string());
  md << "# civnav-eval report\n\n"
     << "- truth: `" << truth_path << "`\n- run: `" << run_path << "`\n"
     << "- modules: " << modules << ", frames in the truth: " << logs.truth.size()
     << ", estimates without truth: " << unmatched << ", undecodable or invalid messages: " << bad
     << "\n\n## Per-frame solves and EKF tracks, all modules\n\n"
     << "Errors are estimate - truth of A_T_B = T(x,y,z) Rx(theta) Ry(phi) Rz(psi). With parallel "
        "beams z is held at its prior, so its error is the truth's offset from the nominal "
        "distance.\n\n";
  civnav::CsvWriter summary(
      (fs::path(out) / "summary.csv").string(),
      {"estimate", "frames", "parameter", "rmse", "mean_error", "rms_reported_sigma"});
  WriteStats({&solve_all, &ekf_all}, &summary, md);
  PlotErrors(solve_m0, &ekf_m0, "module 0: estimate - truth",
             (fs::path(out) / "errors_module0.png").string());
  md << "![module 0 errors](errors_module0.png)\n\n";
  WriteZPerModule(solve_per_module, md);

  if (stations > 1) {
    md << "## Chain: stations relative to station 0\n\n";
    std::vector<const ErrorStats*> ptrs;
    for (int s = 1; s < stations; ++s) ptrs.push_back(&per_station[s]);
    civnav::CsvWriter chain_csv(
        (fs::path(out) / "chain_summary.csv").string(),
        {"estimate", "frames", "parameter", "rmse", "mean_error", "rms_reported_sigma"});
    WriteStats(ptrs, &chain_csv, md);
    civnav::plot::Axes ax;
    ax.title = "chain: RMSE and RMS reported sigma of y per station";
    ax.xlabel = "station";
    ax.ylabel = "y (m)";
    civnav::plot::Series rm, sg;
    rm.label = "RMSE y";
    sg.label = "reported sigma y";
    for (int s = 1; s < stations; ++s) {
      rm.x.push_back(s);
      rm.y.push_back(per_station[s].Rmse(1));
      sg.x.push_back(s);
      sg.y.push_back(per_station[s].RmsSigma(1));
    }
    rm.style = civnav::plot::Style::kLinePoints;
    sg.style = civnav::plot::Style::kLinePoints;
    ax.series = {rm, sg};
    civnav::plot::SavePng(ax, (fs::path(out) / "chain_sigma.png").string());
    PlotErrors(per_station[stations - 1], nullptr,
               "end station " + std::to_string(stations - 1) + ": chain estimate - truth",
               (fs::path(out) / "chain_end_station.png").string());
    md << "![chain sigma](chain_sigma.png)\n\n![end station](chain_end_station.png)\n";
  }
  *summary_line = "civnav-eval: " + std::to_string(solve_all.n()) + " solves, " +
                  std::to_string(ekf_all.n()) + " EKF states, " +
                  std::to_string(logs.chain.size()) + " chain stations scored; report " + out +
                  "/report.md";
  std::cout << *summary_line << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string truth, run, results, channels, max_range = "10", reference;
  std::string beacons_csv, path_tum, tags_csv, tolerance = "0.1";
  const std::string usage =
      "Usage: civnav-eval --truth SIM.lcmlog --run RUN.lcmlog --results DIR [--channels FILE]\n"
      "                   [--max-range M] [--reference RUN2.lcmlog] [--beacons FILE] [--path "
      "FILE]\n"
      "                   [--tags FILE] [--time-tolerance S]\n"
      "Scores a recorded run against the simulator's ground truth (GT_* channels) and writes\n"
      "report.md, errors.csv, summary.csv, chain_summary.csv and PNG plots into DIR.\n"
      "FILE: an INI whose [channels] section renames channels (keys truth, truth_chain,\n"
      "displacement, track, chain; defaults GT_DISPLACEMENT, GT_CHAIN, CIVNAV_DISPLACEMENT,\n"
      "CIVNAV_DISPLACEMENT_TRACK, CIVNAV_CHAIN).\n"
      "Corners: when SIM.lcmlog holds GT_CORNERS (keys truth_corners, corners; defaults "
      "GT_CORNERS,\n"
      "CIVNAV_CORNERS), the corner lists are matched one-to-one within max(5 cm, 2 sigma) and\n"
      "within the range cap M (metres, default 10); report.md, corners_bands.csv (< 1 m, 1-3 m,\n"
      "> 3 m), corners_f1_range.csv/.png and corner_matches.csv.\n"
      "Stripes: when SIM.lcmlog holds GT_STRIPE_CENTRES (keys truth_stripes, truth_reflections,\n"
      "profiles; defaults GT_STRIPE_CENTRES, GT_STRIPE_REFLECTIONS, CIVNAV_RANGE_PROFILES), the\n"
      "range profiles' raw stripe centres are scored against the true ones: centre RMS against\n"
      "the Cramer-Rao bound, right region over the reflection columns, profile error by r(k),\n"
      "coverage; --reference RUN2.lcmlog (e.g. stripe-to-scan's reference path) adds the\n"
      "two-path agreement. report.md, stripes_summary.csv, stripes_resolution.csv, PNG.\n"
      "Beacons: when SIM.lcmlog holds GT_BEACONS or GT_POSE (keys truth_beacons, truth_pose,\n"
      "truth_tags, beacon_map, robot_pose, tag_poses; defaults GT_BEACONS, GT_POSE, GT_TAG_POSES,\n"
      "CIVNAV_BEACON_MAP, CIVNAV_ROBOT_POSE, CIVNAV_TAG_POSES), the last beacon map, the robot\n"
      "poses and the tags of RUN.lcmlog are scored, and the files given by\n"
      "  --beacons beacons.csv  --path path.tum  --tags tags.csv  (beacon-slam --results files)\n"
      "in the truth frame and after a rigid SE(2) fit; truth and estimate are matched by utime\n"
      "within --time-tolerance S seconds (default 0.1). report.md, beacon_summary.csv,\n"
      "beacon_errors.csv, path_summary.csv, path_errors.csv, tag_summary.csv, beacons_map.png,\n"
      "path_error.png.\n";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::cout << usage;
      return 0;
    }
    if (a == "--version") {
      std::cout << "civnav-eval " << civnav::runtime::Version() << "\n";
      return 0;
    }
    std::string* beacon_option = a == "--beacons"          ? &beacons_csv
                                 : a == "--path"           ? &path_tum
                                 : a == "--tags"           ? &tags_csv
                                 : a == "--time-tolerance" ? &tolerance
                                                           : nullptr;
    std::string* dst = a == "--truth"       ? &truth
                       : a == "--run"       ? &run
                       : a == "--results"   ? &results
                       : a == "--channels"  ? &channels
                       : a == "--max-range" ? &max_range
                       : a == "--reference" ? &reference
                                            : beacon_option;
    if (dst == nullptr || i + 1 >= argc) {
      std::cerr << "civnav-eval: bad option '" << a << "'\n" << usage;
      return 2;
    }
    *dst = argv[++i];
  }
  if (truth.empty() || run.empty() || results.empty()) {
    std::cerr << usage;
    return 2;
  }
  char* end = nullptr;
  const double max_range_m = std::strtod(max_range.c_str(), &end);
  if (end == max_range.c_str() || *end != '\0' || !(max_range_m > 0) ||
      !std::isfinite(max_range_m)) {
    std::cerr << "civnav-eval: --max-range must be a positive number of metres, not '" << max_range
              << "'\n";
    return 2;
  }
  const double tolerance_s = std::strtod(tolerance.c_str(), &end);
  if (end == tolerance.c_str() || *end != '\0' || !(tolerance_s >= 0) ||
      !std::isfinite(tolerance_s)) {
    std::cerr << "civnav-eval: --time-tolerance must be a number of seconds >= 0, not '"
              << tolerance << "'\n";
    return 2;
  }
  // Start-up errors (exit status 2, as for every civnav program): an unreadable log, a results
  // folder that cannot be created. A failure while scoring is 1.
  for (const std::string& log : {truth, run, beacons_csv, path_tum, tags_csv}) {
    if (log.empty()) continue;
    if (!std::ifstream(log)) {
      std::cerr << "civnav-eval: cannot open '" << log << "': " << std::strerror(errno) << "\n";
      return 2;
    }
  }
  std::error_code ec;
  fs::create_directories(results, ec);
  if (ec || !fs::is_directory(results)) {
    std::cerr << "civnav-eval: cannot create results folder '" << results << "'\n";
    return 2;
  }
  // provenance.ini, as every program's --results folder has (the channels file, if any, as its
  // configuration).
  civnav::runtime::ProgramSpec spec;
  spec.name = "civnav-eval";
  civnav::runtime::Options options;
  options.config_path = channels;
  options.command_line.assign(argv, argv + argc);
  const std::string start_utc = civnav::UtimeToIso8601(civnav::NowUtime());
  std::string summary, error;
  int status = 0;
  try {
    Channels ch = LoadChannels(channels);
    ch.beacons.beacons_csv = beacons_csv;
    ch.beacons.path_tum = path_tum;
    ch.beacons.tags_csv = tags_csv;
    ch.beacons.tolerance_s = tolerance_s;
    status = Run(truth, run, results, ch, max_range_m, reference, &summary);
  } catch (const civnav::ConfigError& e) {
    error = std::string("configuration error: ") + e.what();
    status = 2;
  } catch (const std::exception& e) {
    error = e.what();
    status = 1;
  }
  if (!error.empty()) std::cerr << "civnav-eval: " << error << "\n";
  std::ofstream(fs::path(results) / "provenance.ini") << civnav::runtime::ProvenanceText(
      spec, options, nullptr, start_utc, civnav::UtimeToIso8601(civnav::NowUtime()), status,
      summary, error);
  return status;
}
