#include "civnav/sim/displacement_sim.h"

#include <cmath>
#include <random>
#include <string>

namespace civnav::sim {

Vector6 ModuleMotion::PoseAt(double t_s) const {
  Vector6 p = base;
  for (int i = 0; i < 6; ++i) p[i] += amplitude[i] * std::sin(omega_rad_s[i] * t_s + phase_rad[i]);
  p[displacement::kZ] += z_drift_m_per_s * t_s;
  if (z_amplitude_m != 0)
    p[displacement::kZ] += z_amplitude_m * std::sin(2 * M_PI * t_s / z_period_s);
  return p;
}

bool DisplacementScenario::IsValid(std::string* error) const {
  auto fail = [error](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (modules < 1) return fail("modules must be >= 1, got " + std::to_string(modules));
  if (!(duration_s > 0)) return fail("duration_s must be > 0");
  if (!(rate_hz > 0) || rate_hz > 1e6) return fail("rate_hz must be in (0, 1e6]");
  if (static_cast<int>(motion.size()) != modules)
    return fail("motion has " + std::to_string(motion.size()) + " entries for " +
                std::to_string(modules) + " modules");
  if (!(noise_m >= 0) || !(range_noise_m >= 0)) return fail("noise must be >= 0");
  if (!(drop_probability >= 0 && drop_probability < 1))
    return fail("drop_probability must be in [0, 1)");
  for (size_t k = 0; k < motion.size(); ++k) {
    const ModuleMotion& m = motion[k];
    if (!std::isfinite(m.z_drift_m_per_s) || !std::isfinite(m.z_amplitude_m) ||
        !std::isfinite(m.z_period_s))
      return fail("module " + std::to_string(k) + ": z motion must be finite");
    if (m.z_amplitude_m != 0 && !(m.z_period_s > 0))
      return fail("module " + std::to_string(k) + ": z_amplitude_m needs z_period_s > 0");
  }
  return true;
}

std::vector<SimFrame> SimulateDisplacement(
    const std::vector<displacement::ModuleGeometry>& geometries,
    const DisplacementScenario& scenario) {
  std::string error;
  if (!scenario.IsValid(&error)) throw std::invalid_argument("scenario: " + error);
  if (geometries.size() != 1 && static_cast<int>(geometries.size()) != scenario.modules)
    throw std::invalid_argument("SimulateDisplacement: one geometry, or one per module");
  std::mt19937_64 rng(scenario.seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const bool is_uniform = scenario.noise == DisplacementScenario::Noise::kUniform;
  const double sigma = is_uniform ? scenario.noise_m / std::sqrt(3.0) : scenario.noise_m;
  auto noise = [&]() { return scenario.noise_m * (is_uniform ? uniform(rng) : gauss(rng)); };

  const auto epochs = static_cast<int64_t>(std::floor(scenario.duration_s * scenario.rate_hz)) + 1;
  std::vector<SimFrame> frames;
  frames.reserve(static_cast<size_t>(epochs * scenario.modules));
  for (int64_t k = 0; k < epochs; ++k) {
    const double t = static_cast<double>(k) / scenario.rate_hz;
    const int64_t utime = scenario.start_utime + static_cast<int64_t>(std::llround(t * 1e6));
    for (int m = 0; m < scenario.modules; ++m) {
      SimFrame f;
      f.utime = utime;
      f.module = m;
      f.truth = scenario.motion[m].PoseAt(t);
      const Observation exact =
          displacement::PredictAll(geometries[geometries.size() == 1 ? 0 : m], f.truth, sigma);
      for (const auto& s : exact.spots) {
        const bool drop = scenario.drop_probability > 0 && unit(rng) < scenario.drop_probability;
        auto noisy = s;
        noisy.uv_m.x() += noise();
        noisy.uv_m.y() += noise();
        if (!drop) f.observation.spots.push_back(noisy);
      }
      if (exact.range_m) {
        f.observation.range_m = *exact.range_m + scenario.range_noise_m * gauss(rng);
        f.observation.range_sigma_m = scenario.range_noise_m;
      }
      frames.push_back(std::move(f));
    }
  }
  return frames;
}

}  // namespace civnav::sim
