#include "beacon_node.h"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <map>
#include <stdexcept>

#include <mrpt/io/CFileOutputStream.h>
#include <mrpt/maps/CBeacon.h>
#include <mrpt/maps/CBeaconMap.h>
#include <mrpt/math/CMatrixFixed.h>
#include <mrpt/serialization/CArchive.h>
#include <civnav/beacon_map_t.hpp>
#include <civnav/pose2d_t.hpp>

#include "civnav/beacons/ekf_slam.h"
#include "civnav/beacons/map_file.h"
#include "civnav/beacons/rbpf_reference.h"
#include "civnav/beacons/settings.h"
#include "civnav/core/csv.h"
#include "civnav/eval/path_plot.h"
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
const std::vector<std::string> kTagHeader = {"utime", "tag", "x",   "y",
                                             "sxx",   "sxy", "syy", "method"};

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t h = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(h), v.end());
  return v[h];
}

std::array<double, 9> Covariance(const odometry_t& m) {
  std::array<double, 9> c{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) c[3 * i + j] = m.covariance[i][j];
  }
  return c;
}

bool Placed(const beacons::BeaconEstimate& e) {
  return e.state != beacons::BeaconState::kGathering;
}

BeaconSlamNode::Mode ReadMode(const Config& c) {
  const std::string m =
      c.GetChoiceOr("map", "mode", "slam", {"slam", "localize", "toa", "ekf", "rbpf"});
  return m == "localize" ? BeaconSlamNode::Mode::kLocalize
         : m == "toa"    ? BeaconSlamNode::Mode::kToa
         : m == "ekf"    ? BeaconSlamNode::Mode::kEkf
         : m == "rbpf"   ? BeaconSlamNode::Mode::kRbpf
                         : BeaconSlamNode::Mode::kSlam;
}

beacons::BeaconSlamSettings SlamSettings(const Config& c, BeaconSlamNode::Mode mode) {
  beacons::BeaconSlamSettings s = beacons::LoadBeaconSlamSettings(c);
  if (mode == BeaconSlamNode::Mode::kLocalize || mode == BeaconSlamNode::Mode::kToa) {
    // The map is fixed: ranges to IDs not in it are counted (unknown_beacon), whatever
    // [map] new_beacons says (so the shipped config serves with --mode localize).
    s.new_beacons = false;
    s.fixed_beacons = true;
  }
  return s;
}

}  // namespace

BeaconSlamNode::BeaconSlamNode(const Config& config, const runtime::Options& options)
    : mode_(ReadMode(config)),
      slam_(SlamSettings(config, mode_)),
      options_(options),
      max_gap_us_(static_cast<int64_t>(std::llround(
          1e6 * config.GetDoubleOr("odometry", "max_gap_s", 2.0, Bounds::Positive())))) {
  const Bounds pos = Bounds::Positive(), nonneg = Bounds::NonNegative();
  const beacons::RangeModel& range = slam_.settings().range;
  // Surveyed beacons: id x y triples.
  const std::vector<double> sv = config.GetDoublesOr("survey", "beacons", {}, 0);
  if (sv.size() % 3 != 0) config.Fail("survey", "beacons", "must be triples: id x y, id x y, ...");
  const double survey_sigma = config.GetDoubleOr("survey", "sigma_m", 0.05, pos);
  for (size_t i = 0; i < sv.size(); i += 3) {
    const auto id = static_cast<int32_t>(sv[i]);
    if (static_cast<double>(id) != sv[i]) config.Fail("survey", "beacons", "an id is no integer");
    survey_.push_back({id, {sv[i + 1], sv[i + 2]}});
  }
  const std::string file = config.GetStringOr("map", "file", "");
  const double floor = config.GetDoubleOr("map", "sigma_floor_m", 0.01, pos);
  if (mode_ == Mode::kEkf) {
    try {
      baseline_ = std::make_unique<beacons::EkfSlam>(beacons::LoadEkfSlamSettings(config));
    } catch (const std::invalid_argument& e) {
      config.Fail("ekf", "gate_chi2", e.what());
    }
  } else if (mode_ == Mode::kRbpf) {
    try {
      baseline_ = std::make_unique<beacons::RbpfReference>(beacons::LoadRbpfSettings(config));
    } catch (const std::invalid_argument& e) {
      config.Fail("rbpf", "mrpt_ini", e.what());
    }
  }
  if (Mapping()) {
    if (!file.empty()) config.Fail("map", "file", "only with mode = localize or toa");
  } else {
    std::map<int32_t, beacons::KnownBeacon> known;
    if (!file.empty()) {
      try {
        for (const auto& b : beacons::LoadBeaconMap(file, floor)) known[b.id] = b;
      } catch (const std::exception& e) {
        config.Fail("map", "file", e.what());
      }
    }
    for (const auto& [id, xy] : survey_) {
      known[id] = beacons::KnownBeacon{
          id, xy.first, xy.second, survey_sigma * survey_sigma, 0.0, survey_sigma * survey_sigma};
    }
    if (known.empty()) {
      config.Fail("map", "mode", "localize and toa need [map] file or [survey] beacons");
    }
    for (const auto& [id, b] : known) {
      known_.push_back(b);
      if (mode_ == Mode::kLocalize) {
        slam_.AddKnownBeacon(id, beacons::BeaconHypothesis{b.x, b.y, b.sxx, b.sxy, b.syy, 0.0});
      }
    }
  }
  beacons::TagFilterSettings& t = tag_settings_;
  tag_publish_max_sigma_m_ = config.GetDoubleOr("tags", "publish_max_sigma_m",
                                                tag_publish_max_sigma_m_, Bounds::Positive());
  t.particles = static_cast<int>(config.GetIntOr("tags", "particles", t.particles, 1, 1000000));
  t.seed = static_cast<uint64_t>(
      config.GetIntOr("tags", "seed", static_cast<int64_t>(slam_.settings().seed), 0, INT64_MAX));
  t.walk_speed_m_s = config.GetDoubleOr("tags", "walk_speed_m_s", t.walk_speed_m_s, nonneg);
  t.max_speed_m_s = config.GetDoubleOr("tags", "max_speed_m_s", t.max_speed_m_s, pos);
  t.accel_sigma_m_s2 = config.GetDoubleOr("tags", "accel_sigma_m_s2", t.accel_sigma_m_s2, nonneg);
  t.pos_sigma_m = config.GetDoubleOr("tags", "pos_sigma_m", t.pos_sigma_m, nonneg);
  t.max_gap_s = config.GetDoubleOr("tags", "max_gap_s", t.max_gap_s, pos);
  t.range = range;
  t.range.dz_m = config.GetDoubleOr("tags", "dz_m", range.dz_m);
  t.range.sigma_m = config.GetDoubleOr("tags", "sigma_m", range.sigma_m, pos);
  t.range.outlier_prob =
      config.GetDoubleOr("tags", "outlier_prob", range.outlier_prob, Bounds{0.0, 1.0, false, true});
  std::string error;
  if (!t.IsValid(&error)) config.Fail("tags", "particles", error);
  toa_window_s_ = config.GetDoubleOr("toa", "window_s", 0.0, nonneg);
  toa_options_ = t.toa;
  toa_options_.dz_m = range.dz_m;
  toa_options_.sigma_m = range.sigma_m;
  toa_options_.min_samples =
      static_cast<int>(config.GetIntOr("toa", "min_beacons", toa_options_.min_samples, 3, 1000));
  toa_options_.max_sigma_m =
      config.GetDoubleOr("toa", "max_sigma_m", toa_options_.max_sigma_m, pos);
}

void BeaconSlamNode::Start(runtime::Context& ctx) {
  ctx.Subscribe<odometry_t>(ctx.Channel("odometry"),
                            [this, &ctx](const odometry_t& m) { OnOdometry(ctx, m); });
  ctx.Subscribe<beacon_ranges_t>(ctx.Channel("ranges"),
                                 [this, &ctx](const beacon_ranges_t& m) { OnRanges(ctx, m); });
  // The true poses only for the error plot of --results (never given to the estimator: the
  // ground-truth removal test checks that every output is unchanged without them).
  if (!options_.results_dir.empty()) {
    ctx.Subscribe<pose2d_t>(ctx.Channel("truth_pose"), [this](const pose2d_t& m) {
      eval::PlanarEstimate t;
      t.utime = m.utime;
      t.id = m.id;
      t.x = m.x_m;
      t.y = m.y_m;
      t.theta = m.theta_rad;
      truth_poses_.push_back(t);
    });
  }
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
  if (mode_ == Mode::kToa) {
    // The baseline keeps the integrated odometry pose only (poses are published at fixes).
    const beacons::MotionNoise& m = slam_.settings().motion;
    if (!(std::isfinite(msg.x_m) && std::isfinite(msg.y_m) && std::isfinite(msg.theta_rad))) {
      ctx.Reject("nonfinite_odometry", "odometry utime " + std::to_string(msg.utime));
      return;
    }
    if (started_ && (std::hypot(msg.dx_m, msg.dy_m) > m.max_step_m ||
                     !(std::fabs(msg.dtheta_rad) <= m.max_step_rad))) {
      ctx.Reject("odometry_jump", "odometry utime " + std::to_string(msg.utime));
      return;
    }
    started_ = true;
    odom_pose_ = beacons::Pose2{msg.x_m, msg.y_m, msg.theta_rad};
    last_odometry_utime_ = msg.utime;
    last_utime_ = msg.utime;
    return;
  }
  if (!started_) {
    {
      const CpuTimer timer(&filter_cpu_s_);
      const beacons::Pose2 start{msg.x_m, msg.y_m, msg.theta_rad};
      if (baseline_) {
        baseline_->SetInitialPose(start, msg.utime, Covariance(msg));
      } else {
        slam_.SetInitialPose(start, msg.utime);
      }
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
    const beacons::Counters before = Counts();
    bool ok = false;
    {
      const CpuTimer timer(&filter_cpu_s_);
      ok = baseline_
               ? baseline_->Odometry(msg.utime, msg.dx_m, msg.dy_m, msg.dtheta_rad, Covariance(msg))
               : slam_.Odometry(msg.utime, msg.dx_m, msg.dy_m, msg.dtheta_rad, Covariance(msg));
    }
    if (Counts().odometry_covariance_invalid > before.odometry_covariance_invalid) {
      ctx.Count("odometry_covariance_invalid",
                "odometry utime " + std::to_string(msg.utime) +
                    ": covariance not finite, symmetric and positive semi-definite; the [motion] "
                    "model is used");
    }
    if (!ok) {
      const std::string detail = "odometry utime " + std::to_string(msg.utime) + ": increment (" +
                                 std::to_string(msg.dx_m) + ", " + std::to_string(msg.dy_m) + ", " +
                                 std::to_string(msg.dtheta_rad) + ")";
      ctx.Reject(
          Counts().odometry_jump > before.odometry_jump ? "odometry_jump" : "nonfinite_odometry",
          detail);
      return;
    }
    if (Counts().resamplings > before.resamplings) {
      ctx.SetSummaryField("resamplings", std::to_string(Counts().resamplings));
    }
  }
  last_odometry_utime_ = msg.utime;
  last_utime_ = msg.utime;
  if (baseline_) {
    PublishPose(ctx, msg.utime, baseline_->BestPose(), baseline_->PoseCovariance());
  } else {
    PublishPose(ctx, msg.utime, slam_.BestPose(), slam_.PoseCovariance());
  }
}

void BeaconSlamNode::PublishPose(runtime::Context& ctx, int64_t utime, const beacons::Pose2& p,
                                 const std::array<double, 9>& c) {
  pose2d_t out{};
  out.utime = utime;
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
    OnTagRanges(ctx, msg);
    return;
  }
  if (!started_) {
    ctx.Reject("before_odometry", "ranges utime " + std::to_string(msg.utime) +
                                      " before the first odometry message (the start pose)");
    return;
  }
  if (!InOrder(ctx, msg.utime, "ranges")) return;
  if (mode_ == Mode::kToa) {
    OnToaRanges(ctx, msg);
    return;
  }
  readings_.clear();
  for (const beacon_range_t& r : msg.ranges) readings_.push_back({r.beacon_id, r.range_m});
  const beacons::Counters before = Counts();
  int used = 0;
  {
    const CpuTimer timer(&filter_cpu_s_);
    if (baseline_) {
      double sigma = 0.0;  // the radio's stated noise: the largest of the message
      for (const beacon_range_t& r : msg.ranges) {
        if (std::isfinite(r.sigma_m)) sigma = std::max(sigma, r.sigma_m);
      }
      used = baseline_->Ranges(msg.utime, readings_, sigma);
    } else {
      used = slam_.Ranges(msg.utime, readings_);
    }
  }
  CountFailures(ctx, msg.utime);
  const beacons::Counters& after = Counts();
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
  for (const beacons::BeaconEstimate& e : MapNow()) {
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

std::vector<beacons::KnownBeacon> BeaconSlamNode::CurrentMap() const {
  if (mode_ == Mode::kToa) return known_;
  std::vector<beacons::KnownBeacon> out;
  for (const beacons::BeaconEstimate& e : MapNow()) {
    if (Placed(e)) out.push_back({e.id, e.x, e.y, e.sxx, e.sxy, e.syy});
  }
  return out;
}

beacons::RangeCalibration BeaconSlamNode::CurrentCalibration() const {
  if (mode_ == Mode::kToa) return beacons::RangeCalibration{};
  beacons::RangeCalibration c = baseline_ ? baseline_->MeanCalibration() : slam_.MeanCalibration();
  c.s_ss = c.s_sb = c.s_bb = 0.0;
  return c;
}

const beacons::Counters& BeaconSlamNode::Counts() const {
  return baseline_ ? baseline_->counters() : slam_.counters();
}

std::vector<beacons::BeaconEstimate> BeaconSlamNode::MapNow() const {
  return baseline_ ? baseline_->Map() : slam_.Map();
}

void BeaconSlamNode::CountFailures(runtime::Context& ctx, int64_t utime) {
  if (!baseline_) return;
  for (; failures_ < baseline_->Failures(); ++failures_) {
    ctx.Count(baseline_->FailureKind(),
              "utime " + std::to_string(utime) + ": " + baseline_->LastFailure());
  }
}

bool BeaconSlamNode::Mapping() const {
  return mode_ == Mode::kSlam || mode_ == Mode::kEkf || mode_ == Mode::kRbpf;
}

void BeaconSlamNode::OnTagRanges(runtime::Context& ctx, const beacon_ranges_t& msg) {
  const auto arrival = std::chrono::steady_clock::now();
  TagEpoch epoch{msg.utime, msg.tag_id, {}};
  for (const beacon_range_t& r : msg.ranges) epoch.ranges.push_back({r.beacon_id, r.range_m});
  const std::string at =
      "tag " + std::to_string(msg.tag_id) + " ranges utime " + std::to_string(msg.utime);
  // The live map: refreshed whenever the filter used a range since the last tag epoch.
  const uint64_t version = mode_ == Mode::kToa ? 0 : Counts().ranges;
  if (!live_tags_ || version != live_map_version_) {
    const std::vector<beacons::KnownBeacon> map = CurrentMap();
    if (map.empty()) {
      ctx.Count("tag_no_map", at + ": no beacon placed yet");
      tag_epochs_.push_back(std::move(epoch));
      return;
    }
    beacons::TagFilterSettings ts = tag_settings_;
    ts.calibration = CurrentCalibration();
    if (!live_tags_) {
      live_tags_ = std::make_unique<beacons::TagTracker>(ts, map);
    } else {
      live_tags_->SetMap(map, ts.calibration);
    }
    live_map_version_ = version;
  }
  const beacons::TagCounters before = live_tags_->counters();
  beacons::TagEstimate e;
  const bool ok = live_tags_->Update(msg.tag_id, msg.utime, epoch.ranges, &e);
  const beacons::TagCounters& after = live_tags_->counters();
  if (after.out_of_order > before.out_of_order) {
    ctx.Reject("tag_out_of_order", at + ": before the tag's last epoch");
    return;  // not kept for the final run either
  }
  tag_epochs_.push_back(std::move(epoch));
  for (uint64_t i = before.unknown_beacon; i < after.unknown_beacon; ++i) {
    ctx.Count("tag_unknown_beacon", at);
  }
  for (uint64_t i = before.bad_range; i < after.bad_range; ++i) ctx.Count("tag_bad_range", at);
  for (uint64_t i = before.nonfinite_range; i < after.nonfinite_range; ++i) {
    ctx.Count("tag_nonfinite_range", at);
  }
  if (after.empty_epochs > before.empty_epochs) {
    ctx.Reject("tag_no_usable_range", at);
    return;
  }
  if (!ok) return;
  // Not yet observable (a ring around the only beacon placed, or two mirror points): the largest
  // standard deviation of the particles is above the bound; counted, not published.
  const double tr = 0.5 * (e.sxx + e.syy);
  const double largest =
      tr + std::sqrt(std::max(0.0, 0.25 * (e.sxx - e.syy) * (e.sxx - e.syy) + e.sxy * e.sxy));
  if (!(std::sqrt(std::max(0.0, largest)) <= tag_publish_max_sigma_m_)) {
    ctx.Count("tag_unconverged", at + ": largest sigma " + std::to_string(std::sqrt(largest)) +
                                     " m above [tags] publish_max_sigma_m");
    return;
  }
  pose2d_t out{};
  out.utime = msg.utime;
  out.source = "beacon-slam";
  out.id = msg.tag_id;
  out.x_m = e.x;
  out.y_m = e.y;
  out.theta_rad = 0.0;  // a tag has no heading: its variance stays 0 (not estimated)
  out.covariance[0][0] = e.sxx;
  out.covariance[0][1] = out.covariance[1][0] = e.sxy;
  out.covariance[1][1] = e.syy;
  ctx.Publish(ctx.Channel("tags"), out);
  ++tag_published_;
  tag_latency_ms_.push_back(
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - arrival)
          .count());
}

void BeaconSlamNode::OnToaRanges(runtime::Context& ctx, const beacon_ranges_t& msg) {
  const std::string at = "ranges utime " + std::to_string(msg.utime);
  const double max_range = slam_.settings().range.max_range_m;
  std::map<int32_t, const beacons::KnownBeacon*> by_id;
  for (const beacons::KnownBeacon& b : known_) by_id[b.id] = &b;
  size_t used = 0;
  std::string first_reason;
  const auto refuse = [&](const char* kind) {
    ctx.Count(kind, at);
    if (first_reason.empty()) first_reason = kind;
  };
  for (const beacon_range_t& r : msg.ranges) {
    if (!std::isfinite(r.range_m)) {
      refuse("nonfinite_range");
    } else if (r.range_m < 0.0 || r.range_m > max_range) {
      refuse("bad_range");
    } else if (by_id.count(r.beacon_id) == 0) {
      refuse("unknown_beacon");
    } else {
      toa_window_.push_back({msg.utime, r.beacon_id, r.range_m, odom_pose_.x, odom_pose_.y});
      ++used;
    }
  }
  last_utime_ = msg.utime;
  if (used == 0) {
    if (!msg.ranges.empty()) ctx.Reject(first_reason, at + ": no usable range");
    return;
  }
  const auto window_us = static_cast<int64_t>(std::llround(1e6 * toa_window_s_));
  while (!toa_window_.empty() && msg.utime - toa_window_.front().utime > window_us) {
    toa_window_.pop_front();
  }
  // The latest range of each beacon in the window, its beacon moved by the odometry since then
  // (the robot was at p - (o_now - o_k) when it measured range k).
  std::map<int32_t, const ToaRange*> latest;
  for (const ToaRange& r : toa_window_) latest[r.beacon] = &r;
  std::vector<beacons::RangeSample> samples;
  for (const auto& [id, r] : latest) {
    const beacons::KnownBeacon& b = *by_id[id];
    samples.push_back({b.x + odom_pose_.x - r->odom_x, b.y + odom_pose_.y - r->odom_y, r->range_m});
  }
  beacons::TrilaterationResult fix;
  {
    const CpuTimer timer(&filter_cpu_s_);
    fix = beacons::Trilaterate(samples, toa_options_);
  }
  if (fix.status != beacons::TrilaterationStatus::kUnique) {
    ++toa_failed_;
    return;
  }
  const beacons::BeaconHypothesis& h = fix.hypotheses[0];
  const beacons::Pose2 p{h.x, h.y, odom_pose_.theta};
  toa_path_.push_back(p);
  toa_times_.push_back(msg.utime);
  // Heading from odometry: its variance is not estimated (0).
  PublishPose(ctx, msg.utime, p, {h.sxx, h.sxy, 0.0, h.sxy, h.syy, 0.0, 0.0, 0.0, 0.0});
}

void BeaconSlamNode::Finish(runtime::Context& ctx) {
  Results r;
  if (mode_ == Mode::kToa) {
    for (const beacons::KnownBeacon& b : known_) {
      beacons::BeaconEstimate e;
      e.id = b.id;
      e.state = beacons::BeaconState::kConverged;
      e.x = b.x, e.y = b.y, e.sxx = b.sxx, e.sxy = b.sxy, e.syy = b.syy;
      r.map.push_back(e);
    }
    r.path = toa_path_;
    r.times = toa_times_;
    ctx.SetSummaryField("toa_fixes", std::to_string(toa_path_.size()));
    ctx.SetSummaryField("toa_failed", std::to_string(toa_failed_));
  } else if (baseline_) {
    {
      const CpuTimer timer(&filter_cpu_s_);
      baseline_->Finish();
    }
    CountFailures(ctx, last_utime_);
    r.map = baseline_->Map();
    r.path = baseline_->BestPath();
    r.times = baseline_->PathTimes();
    for (const auto& [key, n] : baseline_->Extra()) ctx.SetSummaryField(key, std::to_string(n));
  } else {
    r.map = slam_.Map();
    r.path = slam_.BestPath();
    r.times = slam_.PathTimes();
  }
  // Tied to the site: the rigid SE(2) fit of the map's beacons onto the surveyed ones (slam).
  if (Mapping() && !survey_.empty()) {
    std::vector<std::pair<double, double>> from, to;
    for (const auto& [id, xy] : survey_) {
      for (const beacons::BeaconEstimate& e : r.map) {
        if (e.id == id && Placed(e)) {
          from.push_back({e.x, e.y});
          to.push_back(xy);
        }
      }
    }
    beacons::Rigid2 t;
    double rms = 0.0;
    if (beacons::FitRigid2(from, to, &t, &rms)) {
      for (beacons::BeaconEstimate& e : r.map) {
        if (!Placed(e)) continue;
        t.Apply(e.x, e.y, &e.x, &e.y);
        t.Rotate(&e.sxx, &e.sxy, &e.syy);
      }
      for (beacons::Pose2& p : r.path) {
        t.Apply(p.x, p.y, &p.x, &p.y);
        p.theta += t.theta;
      }
      ctx.SetSummaryField("survey_beacons", std::to_string(from.size()));
      ctx.SetSummaryField("survey_fit_rms_m", rms);
    } else {
      ctx.Count("survey_unaligned", std::to_string(from.size()) +
                                        " surveyed beacons in the map: at least 2 needed; the "
                                        "map is left in the start pose's frame");
    }
  }
  // The tags on the finished map: every kept tag epoch re-run, with the trilateration beside it.
  std::vector<beacons::KnownBeacon> map;
  for (const beacons::BeaconEstimate& e : r.map) {
    if (Placed(e)) map.push_back({e.id, e.x, e.y, e.sxx, e.sxy, e.syy});
  }
  if (!map.empty() && !tag_epochs_.empty()) {
    beacons::TagFilterSettings ts = tag_settings_;
    ts.calibration = CurrentCalibration();
    beacons::TagTracker final_tags(ts, map);
    std::stable_sort(tag_epochs_.begin(), tag_epochs_.end(),
                     [](const TagEpoch& a, const TagEpoch& b) { return a.utime < b.utime; });
    for (const TagEpoch& ep : tag_epochs_) {
      beacons::TagEstimate e;
      if (final_tags.Update(ep.tag, ep.utime, ep.ranges, &e)) r.tags_pf.push_back(e);
      if (final_tags.Trilaterate(ep.tag, ep.utime, ep.ranges, &e)) r.tags_toa.push_back(e);
    }
    ctx.SetSummaryField("tags", std::to_string(final_tags.Tags().size()));
  }
  ctx.SetSummaryField("tag_epochs", std::to_string(tag_epochs_.size()));
  ctx.SetSummaryField("tag_poses_live", std::to_string(tag_published_));
  if (!tag_latency_ms_.empty()) {
    ctx.SetSummaryField("tag_latency_median_ms", Median(tag_latency_ms_));
    ctx.SetSummaryField("tag_latency_max_ms",
                        *std::max_element(tag_latency_ms_.begin(), tag_latency_ms_.end()));
  }
  const beacons::Counters& c = Counts();
  size_t placed = 0;
  for (const auto& e : r.map) placed += Placed(e) ? 1 : 0;
  ctx.SetSummaryField("mode", mode_ == Mode::kSlam       ? "slam"
                              : mode_ == Mode::kLocalize ? "localize"
                              : mode_ == Mode::kEkf      ? "ekf"
                              : mode_ == Mode::kRbpf     ? "rbpf"
                                                         : "toa");
  ctx.SetSummaryField("beacons", std::to_string(placed));
  ctx.SetSummaryField("beacons_gathering", std::to_string(r.map.size() - placed));
  ctx.SetSummaryField("steps", std::to_string(c.odometry));
  ctx.SetSummaryField("ranges_used", std::to_string(c.ranges));
  ctx.SetSummaryField("resamplings", std::to_string(c.resamplings));
  ctx.SetSummaryField("weight_resets", std::to_string(c.weight_resets));
  ctx.SetSummaryField("outlier_pairs", std::to_string(c.outliers));
  ctx.SetSummaryField(
      "particles", std::to_string(baseline_ ? baseline_->ParticleCount() : slam_.ParticleCount()));
  if (mode_ != Mode::kToa) {
    const beacons::RangeCalibration cal = CurrentCalibration();
    ctx.SetSummaryField("range_scale", cal.scale);
    ctx.SetSummaryField("range_bias_m", cal.bias_m);
    ctx.SetSummaryField("range_sigma_m", slam_.RangeSigma());
  }
  if (!baseline_ && mode_ != Mode::kToa) {
    ctx.SetSummaryField("odometry_covariance_used", std::to_string(c.odometry_covariance_used));
  }
  ctx.SetSummaryField("filter_cpu_s", filter_cpu_s_);
  if (!options_.results_dir.empty()) WriteResults(r);
}

void BeaconSlamNode::WriteResults(const Results& r) const {
  const std::filesystem::path dir(options_.results_dir);
  const std::vector<beacons::BeaconEstimate>& map = r.map;
  const double z = slam_.settings().range.dz_m;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  {
    CsvWriter csv((dir / "beacons.csv").string(), kBeaconHeader);
    for (const beacons::BeaconEstimate& e : map) {
      const bool placed = Placed(e);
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
  const std::vector<beacons::Pose2>& path = r.path;
  const std::vector<int64_t>& times = r.times;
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
  if (!truth_poses_.empty() && !path.empty()) {
    std::vector<eval::PlanarEstimate> estimate;
    for (size_t i = 0; i < path.size() && i < times.size(); ++i) {
      eval::PlanarEstimate e;
      e.utime = times[i];
      e.id = -1;
      e.x = path[i].x;
      e.y = path[i].y;
      e.theta = path[i].theta;
      estimate.push_back(e);
    }
    eval::SavePathErrorPng(estimate, truth_poses_, 100000, (dir / "path_error.png").string(),
                           "beacon-slam: final path against the log's true poses");
  }
  {
    CsvWriter csv((dir / "tags.csv").string(), kTagHeader);
    for (const auto* set : {&r.tags_pf, &r.tags_toa}) {
      for (const beacons::TagEstimate& e : *set) {
        csv.Begin()
            .Int(e.utime)
            .Int(e.tag)
            .Real(e.x)
            .Real(e.y)
            .Real(e.sxx)
            .Real(e.sxy)
            .Real(e.syy)
            .Str(set == &r.tags_pf ? "pf" : "toa")
            .End();
      }
    }
    csv.Flush();
  }
  {
    mrpt::maps::CBeaconMap bm;
    for (const beacons::BeaconEstimate& e : map) {
      if (!Placed(e)) continue;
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
  plot::Series b;
  b.label = "beacons";
  b.style = plot::Style::kPoints;
  b.color = 1;
  b.marker_size = 5;
  plot::Series el;
  el.label = "2-sigma ellipses";
  el.color = 2;
  for (const auto& e : map) {
    if (!Placed(e)) continue;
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
  {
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
    ax.series = {p, b, el};
    plot::Figure fig;
    fig.panels = {ax};
    fig.panel_width = 900;
    fig.panel_height = 800;
    plot::SavePng(fig, (dir / "map.png").string());
  }
  if (!r.tags_pf.empty() || !r.tags_toa.empty()) {
    // The tags' tracks on the finished map: the filter as lines, the trilateration as dots.
    plot::Axes ax;
    ax.title = "beacon-slam: tag tracks on the finished map (lines: particle filter, dots: ToA)";
    ax.xlabel = "x [m]";
    ax.ylabel = "y [m]";
    ax.equal_aspect = true;
    b.color = 0;
    ax.series = {b};
    std::map<int32_t, std::pair<plot::Series, plot::Series>> by_tag;
    for (const auto& e : r.tags_pf) {
      by_tag[e.tag].first.x.push_back(e.x);
      by_tag[e.tag].first.y.push_back(e.y);
    }
    for (const auto& e : r.tags_toa) {
      by_tag[e.tag].second.x.push_back(e.x);
      by_tag[e.tag].second.y.push_back(e.y);
    }
    int color = 1;
    for (auto& [tag, s] : by_tag) {
      s.first.label = "tag " + std::to_string(tag);
      s.first.color = color;
      s.second.style = plot::Style::kPoints;
      s.second.marker_size = 1.5;
      s.second.color = color++;
      ax.series.push_back(s.second);
      ax.series.push_back(s.first);
    }
    plot::Figure fig;
    fig.panels = {ax};
    fig.panel_width = 900;
    fig.panel_height = 800;
    plot::SavePng(fig, (dir / "tags.png").string());
  }
}

}  // namespace civnav::apps
