// People's tags on a known beacon map (the paper's section 4, after FastSLAM): one particle
// filter per tag over its 2D position and velocity, from the ranges of the tag to the beacons.
//
// Model. A tag walks: between two ranging epochs dt apart each particle moves by its velocity
// plus a random walk, v += N(0, accel_sigma^2 dt), x += v dt + N(0, pos_sigma^2 dt), its speed
// capped at max_speed_m_s (a person walks at about walk_speed_m_s, which sets the velocity prior).
// A range z to beacon b is the heavy-tailed model of range_model.h, z = scale * sqrt(dx^2 + dy^2
// + dz^2) + bias + noise mixed with a uniform outlier density, with the beacon's own map
// covariance folded into the innovation variance (Z = H P_b H^T + sigma^2), scale and bias the
// robot's radio calibration from the map (fixed). Weights in log space; systematic resampling
// when N_eff = 1 / sum w^2 falls below resample_beta * N (eq. 8). A tag's first epoch (or one after
// a gap longer than max_gap_s) places the particles on the rings of its ranges, each particle on
// the ring of one ranged beacon at a uniform angle.
//
// Baseline: TrilaterateTag, the conventional ToA least-squares fix of one epoch on the same map
// (Trilaterate of trilateration.h with the beacons as the known points; mirror-ambiguous or too
// uncertain epochs give no fix).
//
// Bad input never reaches a filter: ranges to beacons not in the map, non-finite, negative or
// beyond max_range_m ranges, and epochs older than the tag's last one are counted (TagCounters).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <random>
#include <vector>

#include "civnav/beacons/range_model.h"
#include "civnav/beacons/slam.h"
#include "civnav/beacons/trilateration.h"

namespace civnav::beacons {

/// A beacon of a known (finished or saved) map, map frame; covariance in (x, y), m^2.
struct KnownBeacon {
  int32_t id = 0;
  double x = 0.0, y = 0.0;
  double sxx = 0.0, sxy = 0.0, syy = 0.0;
};

/// One range of a tag's radio to a beacon: the same reading as the robot's.
using TagRange = RangeReading;

struct TagFilterSettings {
  int particles = 200;
  uint64_t seed = 1;
  double resample_beta = 0.5;
  double walk_speed_m_s = 1.2;    ///< typical walking speed: sigma of the initial velocity
  double max_speed_m_s = 3.0;     ///< speed cap of a particle
  double accel_sigma_m_s2 = 1.0;  ///< velocity random walk, per sqrt(s)
  double pos_sigma_m = 0.1;       ///< position random walk, per sqrt(s)
  double max_gap_s = 10.0;        ///< a longer silence re-initialises the tag
  /// Range model of the tags' radios (dz_m: beacon - tag height difference).
  RangeModel range{0.0, 0.5, 0.05, 150.0};
  /// The radio calibration to apply (scale, bias; covariance ignored).
  RangeCalibration calibration;
  /// The conventional baseline's trilateration (min_samples >= 3).
  TrilaterationOptions toa{0.0, 0.5, 3, 1.0, 9.0, 4.0, 3.0, 30};

  bool IsValid(std::string* error) const;
};

/// One tag's estimate after an epoch, map frame.
struct TagEstimate {
  int64_t utime = 0;
  int32_t tag = 0;
  double x = 0.0, y = 0.0;
  double sxx = 0.0, sxy = 0.0, syy = 0.0;
};

struct TagCounters {
  uint64_t epochs = 0, ranges = 0;  ///< accepted
  uint64_t unknown_beacon = 0, nonfinite_range = 0, bad_range = 0, out_of_order = 0;
  uint64_t empty_epochs = 0;  ///< epochs with no usable range (not an estimate)
  uint64_t initialisations = 0, resamplings = 0, outliers = 0;
  uint64_t toa_fixes = 0, toa_failed = 0;
};

/// The particle filters of every tag on one map.
class TagTracker {
 public:
  /// Throws std::invalid_argument naming the first invalid setting or beacon.
  TagTracker(const TagFilterSettings& settings, const std::vector<KnownBeacon>& map);
  ~TagTracker();
  TagTracker(const TagTracker&) = delete;
  TagTracker& operator=(const TagTracker&) = delete;

  /// Replaces the map and the calibration (the live map moved), keeping every tag's particles.
  /// Throws std::invalid_argument as the constructor.
  void SetMap(const std::vector<KnownBeacon>& map, const RangeCalibration& calibration);
  size_t MapSize() const { return map_.size(); }

  /// The ranges of tag `tag` at one instant. True and *out set when an estimate was made; bad
  /// ranges are counted and skipped, an epoch older than the tag's last is counted and skipped.
  bool Update(int32_t tag, int64_t utime, const std::vector<TagRange>& ranges, TagEstimate* out);
  /// The baseline: ToA least squares on this epoch's usable ranges alone (no counting of input).
  bool Trilaterate(int32_t tag, int64_t utime, const std::vector<TagRange>& ranges,
                   TagEstimate* out);

  const TagCounters& counters() const { return counters_; }
  const TagFilterSettings& settings() const { return settings_; }
  /// Tags seen so far (ascending).
  std::vector<int32_t> Tags() const;

  struct Filter;  // tags.cpp

 private:
  TagFilterSettings settings_;
  std::map<int32_t, KnownBeacon> map_;
  std::map<int32_t, std::unique_ptr<Filter>> filters_;
  TagCounters counters_;
  std::vector<std::pair<const KnownBeacon*, double>> usable_;  // reused

  /// The usable ranges of an epoch into usable_; counts the others when `count`.
  void Usable(const std::vector<TagRange>& ranges, bool count);
};

}  // namespace civnav::beacons
