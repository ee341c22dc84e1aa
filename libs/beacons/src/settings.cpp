#include "civnav/beacons/settings.h"

#include <cmath>
#include <sstream>

namespace civnav::beacons {

namespace {
bool Check(bool ok, const char* field, double value, const char* rule, std::string* error) {
  if (!ok && error) {
    std::ostringstream s;
    s << field << " = " << value << ": " << rule;
    *error = s.str();
  }
  return ok;
}
}  // namespace

bool BeaconSlamSettings::IsValid(std::string* error) const {
  const auto pos = [](double v) { return v > 0.0 && std::isfinite(v); };
  const auto nonneg = [](double v) { return v >= 0.0 && std::isfinite(v); };
  std::string init_error;
  if (!init.IsValid(&init_error)) {
    if (error) *error = "init: " + init_error;
    return false;
  }
  return Check(particles >= 1, "particles", particles, "must be >= 1", error) &&
         Check(resample_beta > 0 && resample_beta <= 1, "resample_beta", resample_beta,
               "must be in (0, 1]", error) &&
         Check(std::isfinite(range.dz_m), "range.dz_m", range.dz_m, "must be finite", error) &&
         Check(pos(range.sigma_m), "range.sigma_m", range.sigma_m, "must be > 0", error) &&
         Check(range.outlier_prob >= 0 && range.outlier_prob < 1, "range.outlier_prob",
               range.outlier_prob, "must be in [0, 1)", error) &&
         Check(pos(range.max_range_m), "range.max_range_m", range.max_range_m, "must be > 0",
               error) &&
         Check(noise.prior_ranges > 0 && std::isfinite(noise.prior_ranges), "noise.prior_ranges",
               noise.prior_ranges, "must be > 0", error) &&
         Check(noise.memory_ranges >= 1 && std::isfinite(noise.memory_ranges),
               "noise.memory_ranges", noise.memory_ranges, "must be >= 1", error) &&
         Check(pos(noise.min_sigma_m) && noise.max_sigma_m >= noise.min_sigma_m &&
                   std::isfinite(noise.max_sigma_m),
               "noise.min_sigma_m", noise.min_sigma_m, "must be > 0 and <= noise.max_sigma_m",
               error) &&
         Check(nonneg(motion.sigma_xy_per_m) && nonneg(motion.sigma_xy_m) &&
                   nonneg(motion.sigma_theta_per_rad) && nonneg(motion.sigma_theta_per_m) &&
                   nonneg(motion.sigma_theta_rad),
               "motion.sigma_*", 0, "every motion sigma must be >= 0", error) &&
         Check(pos(motion.max_step_m), "motion.max_step_m", motion.max_step_m, "must be > 0",
               error) &&
         Check(pos(motion.max_step_rad), "motion.max_step_rad", motion.max_step_rad, "must be > 0",
               error) &&
         Check(nonneg(motion.reported_floor_scale), "motion.reported_floor_scale",
               motion.reported_floor_scale, "must be >= 0", error) &&
         Check(nonneg(heading_bias.prior_sigma_rad_per_m) &&
                   nonneg(heading_bias.walk_sigma_rad_per_m),
               "heading_bias.*", 0, "must be >= 0", error) &&
         Check(nonneg(calibration.scale_prior_sigma) && nonneg(calibration.bias_prior_sigma_m) &&
                   nonneg(calibration.scale_walk_sigma) && nonneg(calibration.bias_walk_sigma_m),
               "calibration.*", 0, "must be >= 0", error) &&
         Check(init_max_samples >= init.min_samples, "init_max_samples", init_max_samples,
               "must be >= init.min_samples", error) &&
         Check(nonneg(init_sigma_floor_m), "init_sigma_floor_m", init_sigma_floor_m, "must be >= 0",
               error) &&
         Check(pos(converged_sigma_m), "converged_sigma_m", converged_sigma_m, "must be > 0",
               error) &&
         Check(ambiguous_share >= 0 && ambiguous_share < 0.5, "ambiguous_share", ambiguous_share,
               "must be in [0, 0.5)", error);
}

BeaconSlamSettings LoadBeaconSlamSettings(const Config& c) {
  BeaconSlamSettings s;
  const Bounds nonneg = Bounds::NonNegative(), pos = Bounds::Positive();
  s.particles = static_cast<int>(c.GetIntOr("particles", "count", s.particles, 1, 1000000));
  s.seed = static_cast<uint64_t>(c.GetIntOr("particles", "seed", 1, 0, INT64_MAX));
  s.resample_beta =
      c.GetDoubleOr("particles", "resample_beta", s.resample_beta, Bounds{0.0, 1.0, true, false});

  s.range.dz_m = c.GetDoubleOr("range", "dz_m", s.range.dz_m);
  s.range.sigma_m = c.GetDoubleOr("range", "sigma_m", s.range.sigma_m, pos);
  s.range.outlier_prob =
      c.GetDoubleOr("range", "outlier_prob", s.range.outlier_prob, Bounds{0.0, 1.0, false, true});
  s.range.max_range_m = c.GetDoubleOr("range", "max_range_m", s.range.max_range_m, pos);
  RangeNoiseModel& n = s.noise;
  n.estimate = c.GetBoolOr("range", "estimate_sigma", n.estimate);
  n.prior_ranges = c.GetDoubleOr("range", "sigma_prior_ranges", n.prior_ranges, pos);
  n.memory_ranges =
      c.GetDoubleOr("range", "sigma_memory_ranges", n.memory_ranges, Bounds::Between(1.0, 1e12));
  n.min_sigma_m = c.GetDoubleOr("range", "sigma_min_m", n.min_sigma_m, pos);
  n.max_sigma_m = c.GetDoubleOr("range", "sigma_max_m", n.max_sigma_m, pos);
  if (n.max_sigma_m < n.min_sigma_m) c.Fail("range", "sigma_max_m", "must be >= sigma_min_m");

  MotionNoise& m = s.motion;
  m.sigma_xy_per_m = c.GetDoubleOr("motion", "sigma_xy_per_m", m.sigma_xy_per_m, nonneg);
  m.sigma_xy_m = c.GetDoubleOr("motion", "sigma_xy_m", m.sigma_xy_m, nonneg);
  m.sigma_theta_per_rad =
      c.GetDoubleOr("motion", "sigma_theta_per_rad", m.sigma_theta_per_rad, nonneg);
  m.sigma_theta_per_m = c.GetDoubleOr("motion", "sigma_theta_per_m", m.sigma_theta_per_m, nonneg);
  m.sigma_theta_rad = c.GetDoubleOr("motion", "sigma_theta_rad", m.sigma_theta_rad, nonneg);
  m.max_step_m = c.GetDoubleOr("motion", "max_step_m", m.max_step_m, pos);
  m.max_step_rad = c.GetDoubleOr("motion", "max_step_rad", m.max_step_rad, pos);
  m.use_reported_covariance =
      c.GetBoolOr("motion", "use_reported_covariance", m.use_reported_covariance);
  m.reported_floor_scale =
      c.GetDoubleOr("motion", "reported_floor_scale", m.reported_floor_scale, nonneg);

  HeadingBiasModel& h = s.heading_bias;
  h.prior_sigma_rad_per_m =
      c.GetDoubleOr("heading_bias", "prior_sigma_rad_per_m", h.prior_sigma_rad_per_m, nonneg);
  h.walk_sigma_rad_per_m =
      c.GetDoubleOr("heading_bias", "walk_sigma_rad_per_m", h.walk_sigma_rad_per_m, nonneg);

  CalibrationModel& k = s.calibration;
  const std::string mode =
      c.GetChoiceOr("calibration", "mode", "sampled", {"global", "sampled", "none"});
  k.enabled = mode != "none";
  k.sampled = mode == "sampled";
  k.scale_prior_sigma =
      c.GetDoubleOr("calibration", "scale_prior_sigma", k.scale_prior_sigma, nonneg);
  k.bias_prior_sigma_m =
      c.GetDoubleOr("calibration", "bias_prior_sigma_m", k.bias_prior_sigma_m, nonneg);
  k.scale_walk_sigma = c.GetDoubleOr("calibration", "scale_walk_sigma", k.scale_walk_sigma, nonneg);
  k.bias_walk_sigma_m =
      c.GetDoubleOr("calibration", "bias_walk_sigma_m", k.bias_walk_sigma_m, nonneg);

  TrilaterationOptions& t = s.init;
  t.min_samples = static_cast<int>(c.GetIntOr("init", "min_samples", t.min_samples, 3, 100000));
  s.init_max_samples =
      static_cast<int>(c.GetIntOr("init", "max_samples", s.init_max_samples, 3, 100000));
  if (s.init_max_samples < t.min_samples) {
    c.Fail("init", "max_samples", "must be >= [init] min_samples");
  }
  t.min_baseline_m = c.GetDoubleOr("init", "min_baseline_m", t.min_baseline_m, pos);
  t.decide_chi2 = c.GetDoubleOr("init", "decide_chi2", t.decide_chi2, nonneg);
  t.max_rms_sigma = c.GetDoubleOr("init", "max_rms_sigma", t.max_rms_sigma, pos);
  t.max_sigma_m = c.GetDoubleOr("init", "max_sigma_m", t.max_sigma_m, pos);
  t.max_outlier_fraction = c.GetDoubleOr("init", "max_outlier_fraction", t.max_outlier_fraction,
                                         Bounds{0.0, 0.5, false, true});
  s.init_sigma_floor_m = c.GetDoubleOr("init", "sigma_floor_m", s.init_sigma_floor_m, nonneg);
  t.dz_m = s.range.dz_m;
  t.sigma_m = s.range.sigma_m;

  s.new_beacons = c.GetBoolOr("map", "new_beacons", s.new_beacons);
  s.anchor_to_odometry = c.GetBoolOr("map", "anchor_to_odometry", s.anchor_to_odometry);
  s.converged_sigma_m = c.GetDoubleOr("map", "converged_sigma_m", s.converged_sigma_m, pos);
  s.ambiguous_share =
      c.GetDoubleOr("map", "ambiguous_share", s.ambiguous_share, Bounds{0.0, 0.5, false, true});
  return s;
}

}  // namespace civnav::beacons
