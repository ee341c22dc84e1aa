// civnav-eval, stripes: GT_STRIPE_CENTRES / GT_STRIPE_REFLECTIONS (civnav-sim's stripes stream)
// against CIVNAV_RANGE_PROFILES (stripe-to-scan), matched per frame by utime with
// civnav/eval/stripes.h.
#include "stripes.h"

#include <lcm/lcm-cpp.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include <civnav/range_profile_t.hpp>
#include "civnav/core/csv.h"
#include "civnav/eval/stripes.h"
#include "civnav/plot/plot.h"
#include "decode.h"

namespace civnav::evalapp {

namespace {

namespace fs = std::filesystem;

// utime -> the profiles on `channel`; undecodable or invalid ones counted in *bad.
std::map<int64_t, range_profile_t> ReadProfiles(const std::string& path, const std::string& channel,
                                                uint64_t* bad) {
  lcm::LogFile log(path, "r");
  if (!log.good()) throw std::runtime_error("cannot read log '" + path + "'");
  std::map<int64_t, range_profile_t> out;
  while (const lcm::LogEvent* ev = log.readNextEvent()) {
    if (ev->channel != channel) continue;
    range_profile_t m;
    if (!Decode(ev, &m)) {
      ++*bad;
      continue;
    }
    out[m.utime] = std::move(m);
  }
  return out;
}

std::vector<eval::StripeDetection> Detections(const range_profile_t& m) {
  std::vector<eval::StripeDetection> out;
  for (const range_point_t& p : m.points) out.push_back({p.u_px, p.v_px, p.x_m, p.z_m});
  return out;
}

// The truth of one frame: the centres, the bound of each (from the rendering the simulator
// states: peak_contrast the amplitude, width_px the FWHM, quality the noise sigma / 255, plus
// 8-bit rounding), the reflections.
eval::StripeTruthFrame TruthFrame(const range_profile_t& centres, const range_profile_t* refl) {
  constexpr int kMaxWidth = 1 << 16;  // a corrupt column number allocates nothing huge
  int width = std::min(centres.columns, kMaxWidth);
  for (const range_point_t& p : centres.points)
    if (p.column < kMaxWidth) width = std::max(width, p.column + 1);
  eval::StripeTruthFrame f(static_cast<size_t>(std::max(width, 0)));
  std::map<std::tuple<double, double, double>, double> crb;  // (amplitude, sigma, noise)
  for (const range_point_t& p : centres.points) {
    if (p.column < 0 || p.column >= width) continue;
    eval::StripeTruth t;
    t.v_px = p.v_px;
    t.x_m = p.x_m;
    t.z_m = p.z_m;
    t.resolution_m = p.resolution_m;
    const double sigma = p.width_px / 2.3548200450309493, noise = 255.0 * p.quality;
    if (p.peak_contrast > 0 && sigma > 0 && noise > 0) {
      double& b = crb[{p.peak_contrast, sigma, noise}];
      if (b == 0)
        b = eval::PixelIntegratedCentreCrb(p.peak_contrast, sigma,
                                           std::sqrt(noise * noise + 1.0 / 12));
      t.crb_px = b;
    }
    f[p.column] = t;
  }
  if (refl)
    for (const range_point_t& p : refl->points)
      if (p.column >= 0 && static_cast<size_t>(p.column) < f.size() && f[p.column]) {
        f[p.column]->reflection = true;
        f[p.column]->reflection_v_px = p.v_px;
      }
  return f;
}

std::string Num(double v, int precision = 4) {
  std::ostringstream s;
  s << std::setprecision(precision) << v;
  return s.str();
}

std::string Pct(size_t a, size_t b) {
  return std::to_string(a) + " / " + std::to_string(b) + " (" +
         (b ? Num(100.0 * static_cast<double>(a) / static_cast<double>(b)) : std::string("-")) +
         "%)";
}

}  // namespace

int RunStripes(const std::string& truth_path, const std::string& run_path, const std::string& out,
               const StripeEvalOptions& o, std::string* summary_line) {
  uint64_t bad = 0;
  const auto truth = ReadProfiles(truth_path, o.truth_channel, &bad);
  const auto reflections = ReadProfiles(truth_path, o.reflections_channel, &bad);
  const auto run = ReadProfiles(run_path, o.profiles_channel, &bad);
  if (truth.empty())
    throw std::runtime_error("no " + o.truth_channel + " messages in " + truth_path);
  std::map<int64_t, range_profile_t> reference;
  if (!o.reference_path.empty())
    reference = ReadProfiles(o.reference_path, o.profiles_channel, &bad);
  fs::create_directories(out);
  eval::StripeOptions so;
  eval::StripeScorer scorer(so);
  eval::TwoPathScore two;
  size_t missing = 0, missing_reference = 0;
  CsvWriter matches((fs::path(out) / "stripe_matches.csv").string(),
                    {"utime", "u_px", "v_px", "column", "has_truth", "error_px", "right",
                     "reflection", "resolution_m", "profile_error_m"});
  plot::Series scatter;
  scatter.label = "right-region points: |profile error|";
  scatter.style = plot::Style::kPoints;
  scatter.marker_size = 1.2;
  for (const auto& [utime, t] : truth) {
    const auto r = reflections.find(utime);
    const eval::StripeTruthFrame frame =
        TruthFrame(t, r == reflections.end() ? nullptr : &r->second);
    const auto it = run.find(utime);
    if (it == run.end()) ++missing;  // no profile: every column uncovered
    const std::vector<eval::StripeDetection> d =
        it == run.end() ? std::vector<eval::StripeDetection>{} : Detections(it->second);
    const std::vector<eval::StripeMatch> m = scorer.Add(frame, d);
    for (size_t i = 0; i < m.size(); ++i) {
      matches.Begin()
          .Int(utime)
          .Real(d[i].u_px)
          .Real(d[i].v_px)
          .Int(m[i].column)
          .Int(m[i].has_truth)
          .Real(m[i].error_px)
          .Int(m[i].right)
          .Int(m[i].reflection)
          .Real(m[i].resolution_m)
          .Real(m[i].profile_error_m)
          .End();
      if (m[i].right && scatter.x.size() < 200000) {
        scatter.x.push_back(1e3 * m[i].resolution_m);
        scatter.y.push_back(1e3 * m[i].profile_error_m);
      }
    }
    if (!o.reference_path.empty()) {
      const auto ref = reference.find(utime);
      if (ref == reference.end() || it == run.end()) {
        ++missing_reference;
        continue;
      }
      two.Add(d, Detections(ref->second), so.same_region_px);
    }
  }
  size_t without_truth_frames = 0;
  for (const auto& [utime, p] : run) without_truth_frames += truth.count(utime) == 0;
  const eval::StripeScore& s = scorer.score();

  CsvWriter summary((fs::path(out) / "stripes_summary.csv").string(),
                    {"frames", "truth_columns", "detections", "right", "wrong", "without_truth",
                     "clean_columns", "clean_rms_px", "crb_px", "rms_over_crb", "right_rms_px",
                     "reflection_columns", "reflection_right", "reflection_wrong", "coverage",
                     "two_path_same", "two_path_other", "two_path_unpaired", "two_path_rms_px"});
  summary.Begin()
      .Int(static_cast<int64_t>(s.frames))
      .Int(static_cast<int64_t>(s.truth_columns))
      .Int(static_cast<int64_t>(s.detections))
      .Int(static_cast<int64_t>(s.right))
      .Int(static_cast<int64_t>(s.wrong))
      .Int(static_cast<int64_t>(s.without_truth))
      .Int(static_cast<int64_t>(s.clean))
      .Real(s.CleanRms())
      .Real(s.CleanCrb())
      .Real(s.CleanRms() / s.CleanCrb())
      .Real(s.RightRms())
      .Int(static_cast<int64_t>(s.reflection_columns))
      .Int(static_cast<int64_t>(s.reflection_right))
      .Int(static_cast<int64_t>(s.reflection_wrong))
      .Real(s.Coverage())
      .Int(static_cast<int64_t>(two.same))
      .Int(static_cast<int64_t>(two.other))
      .Int(static_cast<int64_t>(two.unpaired))
      .Real(two.Rms())
      .End();

  std::ofstream md((fs::path(out) / "report.md").string());
  md << "# civnav-eval report: stripes\n\n- truth: `" << truth_path << "` (" << o.truth_channel
     << ", " << o.reflections_channel << ")\n- run: `" << run_path << "` (" << o.profiles_channel
     << ")\n- frames: " << s.frames << " (without a profile: " << missing
     << "), profiles without truth: " << without_truth_frames
     << ", undecodable or invalid messages: " << bad << "\n- a detection is in the right region "
     << "when it is within " << Num(so.same_region_px) << " px of the true centre interpolated at "
     << "its raw column u_px\n\n"
     << "| measure | value |\n|---|---|\n"
     << "| columns with a true stripe | " << s.truth_columns << " of " << s.columns << " |\n"
     << "| detections: right region / wrong / without truth | " << s.right << " / " << s.wrong
     << " / " << s.without_truth << " |\n"
     << "| centre RMS, right region, columns without a reflection (px) | " << Num(s.CleanRms())
     << " (" << s.clean << " columns) |\n"
     << "| Cramer-Rao bound, pixel-integrated, same columns (RMS, px) | " << Num(s.CleanCrb())
     << " |\n"
     << "| centre RMS / bound (target <= 1.3) | " << Num(s.CleanRms() / s.CleanCrb(), 3) << " |\n"
     << "| centre RMS, every right-region detection (px) | " << Num(s.RightRms()) << " |\n"
     << "| right region over the columns with a reflection (target >= 99%) | "
     << Pct(s.reflection_right, s.reflection_columns) << "; wrong " << s.reflection_wrong
     << ", none " << s.reflection_columns - s.reflection_right - s.reflection_wrong << " |\n"
     << "| coverage: true columns with a right-region point | " << Pct(s.covered, s.truth_columns)
     << " |\n";
  if (!o.reference_path.empty())
    md << "| two paths (`" << o.reference_path << "` against the run, interpolated at its u_px): "
       << "RMS over the same region (px, target <= 0.15) | " << Num(two.Rms()) << " (" << two.same
       << " points; other region " << two.other << ", unpaired " << two.unpaired
       << ", frames missing " << missing_reference << ") |\n";
  md << "\nThe bound: sd(c) >= n / sqrt(sum_v (dI_v/dc)^2), dI_v/dc = A (exp(-(v-1/2-c)^2/(2 s^2))"
        " - exp(-(v+1/2-c)^2/(2 s^2))) for the pixel-integrated Gaussian of amplitude A and sigma "
        "s the simulator renders, n^2 its noise variance + 1/12 (8-bit rounding), averaged over "
        "the sub-pixel phase.\n\n"
     << "## Profile error against r(k)\n\nIn-plane distance between the detected point and the "
        "true point at the same raw column, right-region detections.\n\n"
     << "| r(k) (mm/px) | points | RMS profile error (mm) | RMS error / r (px) |\n"
        "|---|---|---|---|\n";
  CsvWriter rcsv((fs::path(out) / "stripes_resolution.csv").string(),
                 {"lo_m", "hi_m", "points", "rms_m", "rms_over_r"});
  for (const eval::ResolutionBin& b : s.bins) {
    md << "| " << Num(1e3 * b.lo_m) << (std::isfinite(b.hi_m) ? " - " + Num(1e3 * b.hi_m) : " +")
       << " | " << b.n << " | " << Num(1e3 * b.RmsM()) << " | " << Num(b.RmsOverR()) << " |\n";
    rcsv.Begin()
        .Real(b.lo_m)
        .Real(b.hi_m)
        .Int(static_cast<int64_t>(b.n))
        .Real(b.RmsM())
        .Real(b.RmsOverR())
        .End();
  }
  md << "\n![profile error against r(k)](stripes_error_resolution.png)\n";
  plot::Axes ax;
  ax.title = "stripes: profile error against r(k)";
  ax.xlabel = "r(k) (mm per pixel)";
  ax.ylabel = "|profile error| (mm)";
  plot::Series line;
  line.label = "r(k) x centre RMS";
  line.style = plot::Style::kLine;
  double rmax = 0;
  for (double x : scatter.x) rmax = std::max(rmax, x);
  for (int i = 0; i <= 20; ++i) {
    line.x.push_back(rmax * i / 20);
    line.y.push_back(rmax * i / 20 * s.RightRms());
  }
  ax.series = {scatter, line};
  plot::SavePng(ax, (fs::path(out) / "stripes_error_resolution.png").string());

  *summary_line = "civnav-eval: stripes: " + std::to_string(s.frames) + " frames, centre RMS " +
                  Num(s.CleanRms()) + " px (bound " + Num(s.CleanCrb()) + ", ratio " +
                  Num(s.CleanRms() / s.CleanCrb(), 3) + "), right region " +
                  Pct(s.reflection_right, s.reflection_columns) + ", coverage " +
                  Num(s.Coverage()) +
                  (o.reference_path.empty()
                       ? std::string()
                       : ", two paths " + Num(two.Rms()) + " px RMS (" + std::to_string(two.same) +
                             " same, " + std::to_string(two.other) + " other)") +
                  "; report " + out + "/report.md";
  std::cout << *summary_line << "\n";
  return 0;
}

}  // namespace civnav::evalapp
