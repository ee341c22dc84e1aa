#include "beacon_node.h"

#include <time.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <stdexcept>

#include <mrpt/io/CFileOutputStream.h>
#include <mrpt/maps/CBeacon.h>
#include <mrpt/maps/CBeaconMap.h>
#include <mrpt/math/CMatrixFixed.h>
#include <mrpt/serialization/CArchive.h>
#include <civnav/beacon_map_t.hpp>
#include <civnav/pose2d_t.hpp>

#include "civnav/beacons/settings.h"
#include "civnav/core/csv.h"
#include "civnav/plot/plot.h"

namespace civnav::apps {

namespace {

double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Adds the thread CPU time of its scope to *sum.
class CpuTimer {
 public:
  explicit CpuTimer(double* sum) : sum_(sum), start_(ThreadCpuSeconds()) {}
  ~CpuTimer() { *sum_ += ThreadCpuSeconds() - start_; }
  CpuTimer(const CpuTimer&) = delete;
  CpuTimer& operator=(const CpuTimer&) = delete;

 private:
  double* sum_;
  double start_;
};

const std::vector<std::string> kBeaconHeader = {"id",  "x",   "y",     "z",     "sxx",
                                                "sxy", "syy", "state", "ranges"};

}  // namespace

BeaconSlamNode::BeaconSlamNode(const Config& config, const runtime::Options& options)
    : slam_(beacons::LoadBeaconSlamSettings(config)),
      options_(options),
      max_gap_us_(static_cast<int64_t>(std::llround(
          1e6 * config.GetDoubleOr("odometry", "max_gap_s", 2.0, Bounds::Positive())))) {}

void BeaconSlamNode::Start(runtime::Context& ctx) {
  ctx.Subscribe<odometry_t>(ctx.Channel("odometry"),
                            [this, &ctx](const odometry_t& m) { OnOdometry(ctx, m); });
  ctx.Subscribe<beacon_ranges_t>(ctx.Channel("ranges"),
                                 [this, &ctx](const beacon_ranges_t& m) { OnRanges(ctx, m); });
}

bool BeaconSlamNode::InOrder(runtime::Context& ctx, int64_t utime, const char* what) {
  if (started_ && utime < last_utime_) {
    ctx.Reject("out_of_order", std::string(what) + " utime " + std::to_string(utime) +
                                   " before the last input used (" + std::to_string(last_utime_) +
                                   ")");
    return false;
  }
  return true;
}

void BeaconSlamNode::OnOdometry(runtime::Context& ctx, const odometry_t& msg) {
  if (!InOrder(ctx, msg.utime, "odometry")) return;
  if (!started_) {
    {
      const CpuTimer timer(&filter_cpu_s_);
      slam_.SetInitialPose(beacons::Pose2{msg.x_m, msg.y_m, msg.theta_rad}, msg.utime);
    }
    started_ = true;
    source_ = msg.source;
  } else {
    if (msg.utime - last_odometry_utime_ > max_gap_us_) {
      ctx.Count("odometry_gap",
                "odometry utime " + std::to_string(msg.utime) + ": " +
                    std::to_string(1e-6 * static_cast<double>(msg.utime - last_odometry_utime_)) +
                    " s after the previous one");
    }
    const beacons::Counters before = slam_.counters();
    bool ok = false;
    {
      const CpuTimer timer(&filter_cpu_s_);
      ok = slam_.Odometry(msg.utime, msg.dx_m, msg.dy_m, msg.dtheta_rad);
    }
    if (!ok) {
      const std::string detail = "odometry utime " + std::to_string(msg.utime) + ": increment (" +
                                 std::to_string(msg.dx_m) + ", " + std::to_string(msg.dy_m) + ", " +
                                 std::to_string(msg.dtheta_rad) + ")";
      ctx.Reject(slam_.counters().odometry_jump > before.odometry_jump ? "odometry_jump"
                                                                       : "nonfinite_odometry",
                 detail);
      return;
    }
    if (slam_.counters().resamplings > before.resamplings) {
      ctx.SetSummaryField("resamplings", std::to_string(slam_.counters().resamplings));
    }
  }
  last_odometry_utime_ = msg.utime;
  last_utime_ = msg.utime;
  const beacons::Pose2 p = slam_.BestPose();
  const std::array<double, 9> c = slam_.PoseCovariance();
  pose2d_t out{};
  out.utime = msg.utime;
  out.source = "beacon-slam";
  out.id = -1;
  out.x_m = p.x;
  out.y_m = p.y;
  out.theta_rad = std::remainder(p.theta, 2.0 * M_PI);
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) out.covariance[r][k] = c[3 * r + k];
  }
  ctx.Publish(ctx.Channel("pose"), out);
}

void BeaconSlamNode::OnRanges(runtime::Context& ctx, const beacon_ranges_t& msg) {
  if (msg.tag_id != -1) {
    // For the tag filter on the finished map (not built yet): counted, not used.
    for (size_t i = 0; i < msg.ranges.size(); ++i) {
      ctx.Count("tag_range",
                "tag " + std::to_string(msg.tag_id) + " utime " + std::to_string(msg.utime));
    }
    return;
  }
  if (!started_) {
    ctx.Reject("before_odometry", "ranges utime " + std::to_string(msg.utime) +
                                      " before the first odometry message (the start pose)");
    return;
  }
  if (!InOrder(ctx, msg.utime, "ranges")) return;
  readings_.clear();
  for (const beacon_range_t& r : msg.ranges) readings_.push_back({r.beacon_id, r.range_m});
  const beacons::Counters before = slam_.counters();
  int used = 0;
  {
    const CpuTimer timer(&filter_cpu_s_);
    used = slam_.Ranges(msg.utime, readings_);
  }
  const beacons::Counters& after = slam_.counters();
  const std::string at = "ranges utime " + std::to_string(msg.utime);
  const uint64_t unknown = after.unknown_beacon - before.unknown_beacon;
  const uint64_t bad = after.bad_range - before.bad_range;
  const uint64_t nonfinite = after.nonfinite_range - before.nonfinite_range;
  if (used == 0 && !msg.ranges.empty()) {
    // Nothing of the message could be used: the message is rejected under its first reason.
    ctx.Reject(unknown > 0 ? "unknown_beacon"
               : bad > 0   ? "bad_range"
                           : "nonfinite_range",
               at + ": no usable range");
  }
  for (uint64_t i = 0; i < unknown; ++i) ctx.Count("unknown_beacon", at);
  for (uint64_t i = 0; i < bad; ++i) ctx.Count("bad_range", at);
  for (uint64_t i = 0; i < nonfinite; ++i) ctx.Count("nonfinite_range", at);
  last_utime_ = msg.utime;
  if (used > 0) PublishMap(ctx, msg.utime);
}

void BeaconSlamNode::PublishMap(runtime::Context& ctx, int64_t utime) {
  beacon_map_t out{};
  out.utime = utime;
  out.source = "beacon-slam";
  for (const beacons::BeaconEstimate& e : slam_.Map()) {
    if (e.state == beacons::BeaconState::kGathering) continue;  // no position yet
    beacon_t b{};
    b.id = e.id;
    b.x_m = e.x;
    b.y_m = e.y;
    b.z_m = slam_.settings().range.dz_m;
    b.covariance[0][0] = e.sxx;
    b.covariance[0][1] = b.covariance[1][0] = e.sxy;
    b.covariance[1][1] = e.syy;
    out.beacons.push_back(b);
  }
  out.n_beacons = static_cast<int32_t>(out.beacons.size());
  ctx.Publish(ctx.Channel("map"), out);
}

void BeaconSlamNode::Finish(runtime::Context& ctx) {
  const beacons::Counters& c = slam_.counters();
  const std::vector<beacons::BeaconEstimate> map = slam_.Map();
  size_t placed = 0;
  for (const auto& e : map) placed += e.state != beacons::BeaconState::kGathering ? 1 : 0;
  ctx.SetSummaryField("beacons", std::to_string(placed));
  ctx.SetSummaryField("beacons_gathering", std::to_string(map.size() - placed));
  ctx.SetSummaryField("steps", std::to_string(c.odometry));
  ctx.SetSummaryField("ranges_used", std::to_string(c.ranges));
  ctx.SetSummaryField("resamplings", std::to_string(c.resamplings));
  ctx.SetSummaryField("weight_resets", std::to_string(c.weight_resets));
  ctx.SetSummaryField("outlier_pairs", std::to_string(c.outliers));
  ctx.SetSummaryField("particles", std::to_string(slam_.ParticleCount()));
  ctx.SetSummaryField("filter_cpu_s", filter_cpu_s_);
  if (!options_.results_dir.empty()) WriteResults();
}

void BeaconSlamNode::WriteResults() const {
  const std::filesystem::path dir(options_.results_dir);
  const std::vector<beacons::BeaconEstimate> map = slam_.Map();
  const double z = slam_.settings().range.dz_m;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  {
    CsvWriter csv((dir / "beacons.csv").string(), kBeaconHeader);
    for (const beacons::BeaconEstimate& e : map) {
      const bool placed = e.state != beacons::BeaconState::kGathering;
      csv.Begin()
          .Int(e.id)
          .Real(placed ? e.x : nan)
          .Real(placed ? e.y : nan)
          .Real(z)
          .Real(placed ? e.sxx : nan)
          .Real(placed ? e.sxy : nan)
          .Real(placed ? e.syy : nan)
          .Str(beacons::ToString(e.state))
          .Int(static_cast<int64_t>(e.ranges))
          .End();
    }
    csv.Flush();
  }
  const std::vector<beacons::Pose2> path = slam_.BestPath();
  const std::vector<int64_t>& times = slam_.PathTimes();
  {
    std::ofstream tum((dir / "path.tum").string());
    tum << std::setprecision(17);
    for (size_t i = 0; i < path.size() && i < times.size(); ++i) {
      const double h = 0.5 * std::remainder(path[i].theta, 2.0 * M_PI);
      // t in seconds (microseconds exact: utime / 1e6 printed with 6 decimals).
      tum << times[i] / 1000000 << '.' << std::setw(6) << std::setfill('0') << (times[i] % 1000000)
          << std::setfill(' ') << std::setw(0) << ' ' << path[i].x << ' ' << path[i].y << " 0 0 0 "
          << std::sin(h) << ' ' << std::cos(h) << '\n';
    }
    if (!tum) throw std::runtime_error("cannot write " + (dir / "path.tum").string());
  }
  {
    mrpt::maps::CBeaconMap bm;
    for (const beacons::BeaconEstimate& e : map) {
      if (e.state == beacons::BeaconState::kGathering) continue;
      mrpt::maps::CBeacon b;
      b.m_ID = e.id;
      b.m_typePDF = mrpt::maps::CBeacon::pdfGauss;
      b.m_locationGauss.mean = mrpt::poses::CPoint3D(e.x, e.y, z);
      mrpt::math::CMatrixDouble33 cov;
      cov.setZero();
      cov(0, 0) = e.sxx;
      cov(0, 1) = cov(1, 0) = e.sxy;
      cov(1, 1) = e.syy;
      b.m_locationGauss.cov = cov;
      bm.push_back(b);
    }
    mrpt::io::CFileOutputStream f((dir / "beacons.mrpt").string());
    auto arch = mrpt::serialization::archiveFrom(f);
    arch << bm;
  }
  // The map: path, beacons, and each beacon's 2-sigma ellipse.
  plot::Axes ax;
  ax.title = "beacon-slam: " + std::to_string(map.size()) + " beacons, " +
             std::to_string(path.size()) + " path poses (best particle)";
  ax.xlabel = "x [m]";
  ax.ylabel = "y [m]";
  ax.equal_aspect = true;
  plot::Series p;
  p.label = "path";
  p.color = 0;
  for (const auto& q : path) {
    p.x.push_back(q.x);
    p.y.push_back(q.y);
  }
  plot::Series b;
  b.label = "beacons";
  b.style = plot::Style::kPoints;
  b.color = 1;
  b.marker_size = 5;
  plot::Series el;
  el.label = "2-sigma ellipses";
  el.color = 2;
  for (const auto& e : map) {
    if (e.state == beacons::BeaconState::kGathering) continue;
    b.x.push_back(e.x);
    b.y.push_back(e.y);
    // Principal axes of [sxx sxy; sxy syy].
    const double tr = 0.5 * (e.sxx + e.syy);
    const double det =
        std::sqrt(std::max(0.0, 0.25 * (e.sxx - e.syy) * (e.sxx - e.syy) + e.sxy * e.sxy));
    const double l1 = std::max(0.0, tr + det), l2 = std::max(0.0, tr - det);
    const double ang = 0.5 * std::atan2(2.0 * e.sxy, e.sxx - e.syy);
    for (int k = 0; k <= 48; ++k) {
      const double t = 2.0 * M_PI * k / 48.0;
      const double u = 2.0 * std::sqrt(l1) * std::cos(t), v = 2.0 * std::sqrt(l2) * std::sin(t);
      el.x.push_back(e.x + u * std::cos(ang) - v * std::sin(ang));
      el.y.push_back(e.y + u * std::sin(ang) + v * std::cos(ang));
    }
    el.x.push_back(nan);
    el.y.push_back(nan);
  }
  ax.series = {p, b, el};
  plot::Figure fig;
  fig.panels = {ax};
  fig.panel_width = 900;
  fig.panel_height = 800;
  plot::SavePng(fig, (dir / "map.png").string());
}

}  // namespace civnav::apps
