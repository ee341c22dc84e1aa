#include "civnav/sim/odometry_degrade.h"

#include <cmath>
#include <stdexcept>

namespace civnav::sim {

bool OdometryDegradeOptions::IsValid(std::string* error) const {
  const struct {
    const char* name;
    double value;
  } values[] = {{"heading_bias_rad_per_s", heading_bias_rad_per_s},
                {"heading_bias_walk_rad_per_s_sqrt_s", heading_bias_walk_rad_per_s_sqrt_s},
                {"heading_noise_rad_per_sqrt_m", heading_noise_rad_per_sqrt_m},
                {"scale_noise", scale_noise}};
  for (const auto& v : values) {
    if (!std::isfinite(v.value) || v.value < 0) {
      if (error) *error = std::string(v.name) + " = " + std::to_string(v.value) + ": must be >= 0";
      return false;
    }
  }
  return true;
}

OdometryDegrader::OdometryDegrader(const OdometryDegradeOptions& options)
    : options_(options), rng_(options.seed) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("OdometryDegradeOptions: " + error);
  const bool positive = (rng_() & 1u) != 0;
  bias_ = positive ? options.heading_bias_rad_per_s : -options.heading_bias_rad_per_s;
}

OdometryIncrement OdometryDegrader::Degrade(const OdometryIncrement& step, double dt_s) {
  if (!(dt_s >= 0) || !std::isfinite(dt_s)) dt_s = 0;
  const double n1 = normal_(rng_);
  const double n2 = normal_(rng_);
  const double n3 = normal_(rng_);
  bias_ += options_.heading_bias_walk_rad_per_s_sqrt_s * std::sqrt(dt_s) * n1;
  const double d = std::hypot(step.dx_m, step.dy_m);
  const double e = bias_ * dt_s + options_.heading_noise_rad_per_sqrt_m * std::sqrt(d) * n2;
  const double scale = 1 + options_.scale_noise * n3;
  const double c = std::cos(0.5 * e);
  const double s = std::sin(0.5 * e);
  return {scale * (c * step.dx_m - s * step.dy_m), scale * (s * step.dx_m + c * step.dy_m),
          step.dtheta_rad + e};
}

}  // namespace civnav::sim
