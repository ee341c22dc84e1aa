// civnav-eval, beacons: GT_BEACONS / GT_POSE / GT_TAG_POSES (civnav-sim's beacons stream, the
// importers) against beacon-slam's CIVNAV_BEACON_MAP (the last one), CIVNAV_ROBOT_POSE and
// CIVNAV_TAG_POSES, and against the result files beacons.csv, path.tum and tags.csv when given.
// Every score in the truth frame and after a rigid SE(2) fit (civnav/eval/planar.h).
#include "beacons.h"

#include <lcm/lcm-cpp.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>

#include <civnav/beacon_map_t.hpp>
#include <civnav/pose2d_t.hpp>
#include "civnav/core/csv.h"
#include "civnav/eval/path_plot.h"
#include "civnav/eval/planar.h"
#include "civnav/eval/result_files.h"
#include "civnav/plot/plot.h"
#include "decode.h"

namespace civnav::evalapp {

namespace {

namespace fs = std::filesystem;
using eval::PlanarEstimate;

std::vector<PlanarEstimate> FromMap(const beacon_map_t& m) {
  std::vector<PlanarEstimate> out;
  for (const beacon_t& b : m.beacons) {
    PlanarEstimate e;
    e.utime = m.utime;
    e.id = b.id;
    e.x = b.x_m;
    e.y = b.y_m;
    e.sxx = b.covariance[0][0];
    e.sxy = b.covariance[0][1];
    e.syy = b.covariance[1][1];
    out.push_back(e);
  }
  return out;
}

PlanarEstimate FromPose(const pose2d_t& p) {
  PlanarEstimate e;
  e.utime = p.utime;
  e.id = p.id;
  e.x = p.x_m;
  e.y = p.y_m;
  e.theta = p.theta_rad;
  e.sxx = p.covariance[0][0];
  e.sxy = p.covariance[0][1];
  e.syy = p.covariance[1][1];
  return e;
}

struct Side {
  bool has_map = false;
  std::vector<PlanarEstimate> map;  // the last map message
  std::vector<PlanarEstimate> robot;
  std::map<int32_t, std::vector<PlanarEstimate>> tags;
  uint64_t bad = 0, other_ids = 0;
};

Side ReadSide(const std::string& path, const std::string& map_channel,
              const std::string& pose_channel, const std::string& tags_channel) {
  lcm::LogFile log(path, "r");
  if (!log.good()) throw std::runtime_error("cannot read log '" + path + "'");
  Side s;
  while (const lcm::LogEvent* ev = log.readNextEvent()) {
    if (ev->channel == map_channel) {
      beacon_map_t m;
      if (!Decode(ev, &m)) {
        ++s.bad;
        continue;
      }
      s.has_map = true;
      s.map = FromMap(m);
    } else if (ev->channel == pose_channel || ev->channel == tags_channel) {
      pose2d_t m;
      if (!Decode(ev, &m)) {
        ++s.bad;
        continue;
      }
      if (ev->channel == pose_channel && m.id == -1) {
        s.robot.push_back(FromPose(m));
      } else if (ev->channel == tags_channel && m.id >= 0) {
        s.tags[m.id].push_back(FromPose(m));
      } else {
        ++s.other_ids;
      }
    }
  }
  return s;
}

std::string Num(double v, int precision = 4) {
  if (std::isnan(v)) return "-";
  std::ostringstream s;
  s << std::setprecision(precision) << v;
  return s.str();
}

std::string Ids(const std::vector<int32_t>& ids) {
  if (ids.empty()) return "none";
  std::string s;
  for (size_t i = 0; i < ids.size(); ++i) s += (i ? " " : "") + std::to_string(ids[i]);
  return s;
}

std::string Nees(const eval::NeesSummary& n) {
  if (n.n == 0) return "- (no covariance)";
  return Num(n.mean) + (n.InBand() ? " (in)" : " (OUT)") + " [" + Num(n.lo) + ", " + Num(n.hi) +
         "], n " + std::to_string(n.n);
}

double Deg(double rad) { return rad * 180.0 / M_PI; }

// beacon_errors.csv and path_errors.csv: one row per matched pair, keyed by id or utime.
std::vector<std::string> MatchedHeader(const std::string& key) {
  return {"estimate",    key,   "truth_x", "truth_y", "x",    "y",       "error_m",
          "error_se2_m", "sxx", "sxy",     "syy",     "nees", "nees_se2"};
}

void WriteMatched(const std::string& name, const std::vector<eval::Matched>& matched, bool by_id,
                  CsvWriter* csv) {
  for (const eval::Matched& x : matched) {
    csv->Begin()
        .Str(name)
        .Int(by_id ? x.truth.id : x.truth.utime)
        .Real(x.truth.x)
        .Real(x.truth.y)
        .Real(x.estimate.x)
        .Real(x.estimate.y)
        .Real(x.error_m)
        .Real(x.error_fit_m)
        .Real(x.estimate.sxx)
        .Real(x.estimate.sxy)
        .Real(x.estimate.syy)
        .Real(x.nees)
        .Real(x.nees_fit)
        .End();
  }
}

struct NamedMap {
  std::string name;
  eval::MapScore score;
};
struct NamedPath {
  std::string name;
  eval::PathScore score;
};

// The beacon map with truth and estimate (truth frame and after SE(2)), and the paths.
void PlotMap(const std::vector<PlanarEstimate>& truth_beacons,
             const std::vector<PlanarEstimate>& truth_path, const NamedMap* map,
             const std::vector<PlanarEstimate>* path, const std::string& png) {
  plot::Axes ax;
  ax.title = "beacons and path: truth and estimate";
  ax.xlabel = "x (m)";
  ax.ylabel = "y (m)";
  ax.equal_aspect = true;
  plot::Series tp, ep, tb, eb, fb;
  tp.label = "truth path";
  tp.color = 6;
  tp.line_width = 1.0;
  for (const PlanarEstimate& p : truth_path) {
    tp.x.push_back(p.x);
    tp.y.push_back(p.y);
  }
  ep.label = "estimated path (truth frame)";
  ep.color = 0;
  ep.line_width = 1.0;
  if (path) {
    for (const PlanarEstimate& p : *path) {
      ep.x.push_back(p.x);
      ep.y.push_back(p.y);
    }
  }
  tb.label = "true beacons";
  tb.style = plot::Style::kPoints;
  tb.color = 6;
  tb.marker_size = 6;
  for (const PlanarEstimate& b : truth_beacons) {
    tb.x.push_back(b.x);
    tb.y.push_back(b.y);
  }
  eb.label = "estimated beacons (truth frame)";
  eb.style = plot::Style::kPoints;
  eb.color = 1;
  eb.marker_size = 4;
  fb.label = "estimated beacons after SE(2)";
  fb.style = plot::Style::kPoints;
  fb.color = 2;
  fb.marker_size = 4;
  if (map) {
    eb.label = map->name + " (truth frame)";
    fb.label = map->name + " after SE(2)";
    for (const eval::Matched& m : map->score.matched) {
      eb.x.push_back(m.estimate.x);
      eb.y.push_back(m.estimate.y);
      const PlanarEstimate f = map->score.rigid.Apply(m.estimate);
      fb.x.push_back(f.x);
      fb.y.push_back(f.y);
    }
  }
  for (plot::Series* s : {&tp, &ep, &tb, &eb, &fb}) {
    if (!s->x.empty()) ax.series.push_back(*s);
  }
  plot::Figure fig;
  fig.panels = {ax};
  fig.panel_width = 900;
  fig.panel_height = 800;
  plot::SavePng(fig, png);
}

}  // namespace

bool HasBeaconTruth(const std::string& truth_path, const BeaconEvalOptions& o) {
  lcm::LogFile log(truth_path, "r");
  if (!log.good()) throw std::runtime_error("cannot read log '" + truth_path + "'");
  while (const lcm::LogEvent* ev = log.readNextEvent()) {
    if (ev->channel == o.truth_beacons || ev->channel == o.truth_pose) return true;
  }
  return false;
}

int RunBeacons(const std::string& truth_path, const std::string& run_path, const std::string& out,
               const BeaconEvalOptions& o, std::string* summary_line) {
  if (!(o.tolerance_s >= 0) || !std::isfinite(o.tolerance_s)) {
    throw std::invalid_argument("the time tolerance must be a finite number >= 0");
  }
  const int64_t tol_us = static_cast<int64_t>(std::llround(o.tolerance_s * 1e6));
  const Side truth = ReadSide(truth_path, o.truth_beacons, o.truth_pose, o.truth_tags);
  const Side run = ReadSide(run_path, o.beacon_map, o.robot_pose, o.tag_poses);

  // The estimates: the log's messages and the files given.
  std::vector<NamedMap> maps;
  std::vector<NamedPath> paths;
  std::vector<std::vector<PlanarEstimate>> path_estimates;
  std::vector<std::pair<std::string, std::map<int32_t, std::vector<PlanarEstimate>>>> tag_sources;
  if (truth.has_map) {
    if (run.has_map) maps.push_back({o.beacon_map + " (last)", eval::ScoreMap(run.map, truth.map)});
    if (!o.beacons_csv.empty()) {
      maps.push_back(
          {"beacons.csv", eval::ScoreMap(eval::ReadBeaconsCsv(o.beacons_csv), truth.map)});
    }
  }
  if (!truth.robot.empty()) {
    if (!run.robot.empty()) {
      paths.push_back({o.robot_pose, eval::ScorePath(run.robot, truth.robot, tol_us)});
      path_estimates.push_back(run.robot);
    }
    if (!o.path_tum.empty()) {
      path_estimates.push_back(eval::ReadTumPath(o.path_tum));
      paths.push_back({"path.tum", eval::ScorePath(path_estimates.back(), truth.robot, tol_us)});
    }
  }
  if (!truth.tags.empty()) {
    if (!run.tags.empty()) tag_sources.push_back({o.tag_poses, run.tags});
    if (!o.tags_csv.empty()) {
      // One source per `method` (beacon-slam writes the filter's `pf` and trilateration's `toa`
      // rows side by side), or one without that column.
      std::vector<std::string> methods;
      const std::vector<PlanarEstimate> rows = eval::ReadTagsCsv(o.tags_csv, &methods);
      std::map<std::string, std::map<int32_t, std::vector<PlanarEstimate>>> by_method;
      for (size_t i = 0; i < rows.size(); ++i) by_method[methods[i]][rows[i].id].push_back(rows[i]);
      for (const auto& [method, by_tag] : by_method) {
        tag_sources.push_back({method.empty() ? "tags.csv" : "tags.csv (" + method + ")", by_tag});
      }
    }
  }
  if (maps.empty() && paths.empty() && tag_sources.empty()) {
    throw std::runtime_error(
        "nothing to score: the truth (" + truth_path + ") has " + std::to_string(truth.map.size()) +
        " beacons, " + std::to_string(truth.robot.size()) + " robot poses and " +
        std::to_string(truth.tags.size()) + " tags; the run (" + run_path + ") has " +
        (run.has_map ? "a" : "no") + " " + o.beacon_map + ", " + std::to_string(run.robot.size()) +
        " " + o.robot_pose + " and " + std::to_string(run.tags.size()) + " tags on " + o.tag_poses +
        "; no --beacons/--path/--tags file matches either");
  }
  fs::create_directories(out);
  const fs::path dir(out);
  std::ofstream md((dir / "report.md").string());
  md << "# civnav-eval report: beacons, path and tags\n\n- truth: `" << truth_path << "` ("
     << o.truth_beacons << ": " << truth.map.size() << " beacons; " << o.truth_pose << ": "
     << truth.robot.size() << " robot poses; " << o.truth_tags << ": " << truth.tags.size()
     << " tags)\n- run: `" << run_path << "`";
  for (const auto& [flag, file] : {std::pair<std::string, std::string>{"--beacons", o.beacons_csv},
                                   {"--path", o.path_tum},
                                   {"--tags", o.tags_csv}}) {
    if (!file.empty()) md << ", " << flag << " `" << file << "`";
  }
  md << "\n- undecodable or invalid messages: " << truth.bad + run.bad
     << "; pose messages with an id not scored here: " << truth.other_ids + run.other_ids
     << "\n- errors are planar distances |estimate - truth|, in the truth frame and after the "
        "rigid SE(2) fit (Umeyama without scale, least squares) of the estimate onto the truth; "
        "the similarity fit's scale (Umeyama with scale) exposes a range-scale error. Range-only "
        "data cannot observe a rotation of the whole map.\n"
        "- NEES: e^T C^-1 e of the 2D error with the estimate's (x, y) covariance, mean over the "
        "samples, and the two-sided 95% band of that mean, chi-square(2n)/n, which assumes "
        "independent samples (a path's poses are correlated in time: its band is indicative). "
        "After SE(2) the covariance is rotated with the fit. (in)/(OUT): inside or outside the "
        "band.\n\n";

  // Beacons.
  const eval::MapScore* map_fit = nullptr;  // the map whose fit places the tags
  if (!maps.empty()) {
    md << "## Beacon map\n\n"
          "| estimate | beacons | missing | extra | frame | RMS (m) | median (m) | max (m) | mean "
          "NEES [95% band] |\n|---|---|---|---|---|---|---|---|---|\n";
    CsvWriter summary(
        (dir / "beacon_summary.csv").string(),
        {"estimate", "frame", "beacons", "truth_beacons", "missing", "rms_m", "median_m", "max_m",
         "mean_nees", "nees_lo", "nees_hi", "rotation_deg", "tx_m", "ty_m", "scale"});
    CsvWriter per((dir / "beacon_errors.csv").string(), MatchedHeader("id"));
    for (const NamedMap& m : maps) {
      const eval::MapScore& s = m.score;
      for (int f = 0; f < 3; ++f) {
        const eval::ErrorSummary& e =
            f == 0 ? s.truth_frame : (f == 1 ? s.fitted : s.similarity_fitted);
        const char* frame = f == 0 ? "truth" : (f == 1 ? "SE(2)" : "similarity");
        const eval::NeesSummary* n = f == 0 ? &s.nees : (f == 1 ? &s.nees_fitted : nullptr);
        const eval::Fit2D fit = f == 0 ? eval::Fit2D{} : (f == 1 ? s.rigid : s.similarity);
        md << "| " << m.name << " | " << s.matched.size() << "/" << s.truth_count << " | "
           << Ids(s.missing) << " | " << Ids(s.extra) << " | " << frame << " | " << Num(e.rms)
           << " | " << Num(e.median) << " | " << Num(e.max) << " | "
           << (n ? Nees(*n) : "scale " + Num(s.similarity.scale, 6)) << " |\n";
        summary.Begin()
            .Str(m.name)
            .Str(frame)
            .Int(static_cast<int64_t>(s.matched.size()))
            .Int(static_cast<int64_t>(s.truth_count))
            .Int(static_cast<int64_t>(s.missing.size()))
            .Real(e.rms)
            .Real(e.median)
            .Real(e.max)
            .Real(n ? n->mean : std::nan(""))
            .Real(n ? n->lo : std::nan(""))
            .Real(n ? n->hi : std::nan(""))
            .Real(Deg(fit.theta))
            .Real(fit.tx)
            .Real(fit.ty)
            .Real(fit.scale)
            .End();
      }
      WriteMatched(m.name, s.matched, true, &per);
    }
    md << "\nFits (estimate -> truth):\n\n";
    for (const NamedMap& m : maps) {
      md << "- " << m.name << ": SE(2) rotation " << Num(Deg(m.score.rigid.theta)) << " deg, "
         << "translation (" << Num(m.score.rigid.tx) << ", " << Num(m.score.rigid.ty)
         << ") m; similarity scale " << Num(m.score.similarity.scale, 6) << " (rotation "
         << Num(Deg(m.score.similarity.theta)) << " deg)\n";
    }
    md << "\nPer beacon (`beacon_errors.csv`), " << maps.front().name << ":\n\n"
       << "| id | truth (m) | estimate (m) | error truth frame (m) | after SE(2) (m) | NEES |\n"
          "|---|---|---|---|---|---|\n";
    for (const eval::Matched& x : maps.front().score.matched) {
      md << "| " << x.truth.id << " | (" << Num(x.truth.x) << ", " << Num(x.truth.y) << ") | ("
         << Num(x.estimate.x) << ", " << Num(x.estimate.y) << ") | " << Num(x.error_m) << " | "
         << Num(x.error_fit_m) << " | " << Num(x.nees) << " |\n";
    }
    md << "\n![map](beacons_map.png)\n\n";
    map_fit = &maps.front().score;
  }

  // Path.
  if (!paths.empty()) {
    md << "## Path\n\nEach truth pose is matched with the estimate nearest in utime within "
       << Num(o.tolerance_s) << " s; coverage is the share of the truth's time span ("
       << Num(paths.front().score.truth_span_s) << " s) that the matched truth poses stand for "
       << "(each half the time to its neighbours).\n\n"
       << "| estimate | poses | truth poses matched | coverage | ATE truth frame (m) | ATE after "
          "SE(2) (m) | median / max after SE(2) (m) | NEES (x, y) truth frame | NEES after "
          "SE(2) |\n|---|---|---|---|---|---|---|---|---|\n";
    CsvWriter summary((dir / "path_summary.csv").string(),
                      {"estimate", "poses", "truth_poses", "matched", "coverage", "ate_m",
                       "ate_se2_m", "median_se2_m", "max_se2_m", "mean_nees", "mean_nees_se2",
                       "nees_lo", "nees_hi", "rotation_deg", "tx_m", "ty_m"});
    CsvWriter per((dir / "path_errors.csv").string(), MatchedHeader("utime"));
    for (const NamedPath& p : paths) {
      const eval::PathScore& s = p.score;
      md << "| " << p.name << " | " << s.estimate_count << " | " << s.matched.size() << "/"
         << s.truth_count << " | " << Num(100 * s.coverage) << " % | " << Num(s.truth_frame.rms)
         << " | " << Num(s.fitted.rms) << " | " << Num(s.fitted.median) << " / "
         << Num(s.fitted.max) << " | " << Nees(s.nees) << " | " << Nees(s.nees_fitted) << " |\n";
      summary.Begin()
          .Str(p.name)
          .Int(static_cast<int64_t>(s.estimate_count))
          .Int(static_cast<int64_t>(s.truth_count))
          .Int(static_cast<int64_t>(s.matched.size()))
          .Real(s.coverage)
          .Real(s.truth_frame.rms)
          .Real(s.fitted.rms)
          .Real(s.fitted.median)
          .Real(s.fitted.max)
          .Real(s.nees.mean)
          .Real(s.nees_fitted.mean)
          .Real(s.nees.lo)
          .Real(s.nees.hi)
          .Real(Deg(s.rigid.theta))
          .Real(s.rigid.tx)
          .Real(s.rigid.ty)
          .End();
      WriteMatched(p.name, s.matched, false, &per);
    }
    std::vector<eval::PathErrorCurve> curves;
    for (const NamedPath& p : paths) curves.push_back({p.name, p.score});
    eval::SavePathErrorPng(curves, "path error against time", (dir / "path_error.png").string());
    md << "\n![path error](path_error.png)\n\n";
  }
  PlotMap(truth.map, truth.robot, maps.empty() ? nullptr : &maps.front(),
          path_estimates.empty() ? nullptr : &path_estimates.back(),
          (dir / "beacons_map.png").string());
  if (maps.empty()) md << "![map](beacons_map.png)\n\n";

  // Tags.
  std::string tag_summary;
  if (!tag_sources.empty()) {
    md << "## Tags\n\nEach true tag position is matched with that tag's estimate nearest in utime "
          "within "
       << Num(o.tolerance_s)
       << " s. RMSE in the truth frame, and in the frame of the beacon map's SE(2) fit (the tags "
          "are localised on the map: the map's fit, not each tag's own)"
       << (map_fit ? "" : " (no map scored: not given)") << ".\n\n"
       << "| estimate | tag | estimates | truth matched | coverage | RMSE truth frame (m) | RMSE "
          "in the map's fit (m) | max (m) | NEES truth frame |\n"
          "|---|---|---|---|---|---|---|---|---|\n";
    CsvWriter summary((dir / "tag_summary.csv").string(),
                      {"estimate", "tag", "estimates", "truth", "matched", "coverage", "rmse_m",
                       "rmse_map_fit_m", "max_m", "mean_nees", "nees_lo", "nees_hi"});
    for (const auto& [name, by_tag] : tag_sources) {
      std::vector<double> all, all_fit;
      for (const auto& [tag, gt] : truth.tags) {
        static const std::vector<PlanarEstimate> kNone;
        const auto it = by_tag.find(tag);
        const eval::PathScore s = eval::ScorePath(it == by_tag.end() ? kNone : it->second, gt,
                                                  tol_us, map_fit ? &map_fit->rigid : nullptr);
        for (const eval::Matched& x : s.matched) {
          all.push_back(x.error_m);
          all_fit.push_back(x.error_fit_m);
        }
        md << "| " << name << " | " << tag << " | " << s.estimate_count << " | " << s.matched.size()
           << "/" << s.truth_count << " | " << Num(100 * s.coverage) << " % | "
           << Num(s.truth_frame.rms) << " | " << (map_fit ? Num(s.fitted.rms) : "-") << " | "
           << Num(s.truth_frame.max) << " | " << Nees(s.nees) << " |\n";
        summary.Begin()
            .Str(name)
            .Int(tag)
            .Int(static_cast<int64_t>(s.estimate_count))
            .Int(static_cast<int64_t>(s.truth_count))
            .Int(static_cast<int64_t>(s.matched.size()))
            .Real(s.coverage)
            .Real(s.truth_frame.rms)
            .Real(map_fit ? s.fitted.rms : std::nan(""))
            .Real(s.truth_frame.max)
            .Real(s.nees.mean)
            .Real(s.nees.lo)
            .Real(s.nees.hi)
            .End();
      }
      const eval::ErrorSummary a = eval::Summarize(all), b = eval::Summarize(all_fit);
      md << "| " << name << " | all | | " << a.n << " | | " << Num(a.rms) << " | "
         << (map_fit ? Num(b.rms) : "-") << " | " << Num(a.max) << " | |\n";
      tag_summary += " tags (" + name + ") RMSE " + Num(a.rms, 3) + " m;";
    }
    md << "\n";
  }

  std::string line = "civnav-eval: beacons:";
  for (const NamedMap& m : maps) {
    line += " " + m.name + " " + std::to_string(m.score.matched.size()) + "/" +
            std::to_string(m.score.truth_count) + " (missing " + Ids(m.score.missing) + "), RMS " +
            Num(m.score.truth_frame.rms, 3) + " m truth frame, " + Num(m.score.fitted.rms, 3) +
            " / max " + Num(m.score.fitted.max, 3) + " m after SE(2), similarity scale " +
            Num(m.score.similarity.scale, 5) + ";";
  }
  for (const NamedPath& p : paths) {
    line += " path " + p.name + " ATE " + Num(p.score.truth_frame.rms, 3) + " m truth frame, " +
            Num(p.score.fitted.rms, 3) + " m after SE(2), coverage " +
            Num(100 * p.score.coverage, 4) + " %;";
  }
  *summary_line = line + tag_summary + " report " + out + "/report.md";
  std::cout << *summary_line << "\n";
  return 0;
}

}  // namespace civnav::evalapp
