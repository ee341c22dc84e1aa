#include "civnav/displacement/config_io.h"

#include <cmath>
#include <optional>
#include <string>

namespace civnav::displacement {
namespace {

Eigen::Vector3d Vec3(const Config& c, const std::string& section, const std::string& key) {
  const auto v = c.GetDoubles(section, key, 3);
  return {v[0], v[1], v[2]};
}

Eigen::Vector3d Direction(const Config& c, const std::string& section) {
  const Eigen::Vector3d d = Vec3(c, section, "direction");
  if (d.norm() < 1e-9) c.Fail(section, "direction", "is the zero vector");
  return d.normalized();
}

Vector6 Vec6(const std::vector<double>& v) {
  Vector6 p;
  for (int i = 0; i < 6; ++i) p[i] = v[i];
  return p;
}

std::vector<Laser> LoadLasers(const Config& c, const std::string& prefix) {
  std::vector<Laser> lasers;
  for (int i = 0;; ++i) {
    const std::string section = prefix + std::to_string(i);
    if (!c.HasSection(section)) break;
    if (i >= kMaxLasersPerStation)
      c.Fail(section, "",
             "more than " + std::to_string(kMaxLasersPerStation) + " lasers per station");
    Laser l;
    l.origin_m = Vec3(c, section, "origin_m");
    l.direction = Direction(c, section);
    lasers.push_back(l);
  }
  return lasers;
}

// The [distance_meter] section, whether enabled or not (modules may opt in one by one).
std::optional<DistanceMeter> LoadDistanceMeter(const Config& c) {
  if (!c.HasSection("distance_meter")) return std::nullopt;
  DistanceMeter m;
  m.origin_m = Vec3(c, "distance_meter", "origin_m");
  m.direction = Direction(c, "distance_meter");
  if (m.direction.z() <= 1e-6)
    c.Fail("distance_meter", "direction", "must point towards screen B (positive z component)");
  return m;
}

}  // namespace

ModuleGeometry LoadModuleGeometry(const Config& c) {
  ModuleGeometry g;
  g.nominal_distance_m = c.GetDouble("geometry", "nominal_distance_m", Bounds::Positive());
  g.lasers_a = LoadLasers(c, "laser_a");
  g.lasers_b = LoadLasers(c, "laser_b");
  if (g.lasers_a.empty() && g.lasers_b.empty())
    c.Fail("laser_a0", "", "no lasers: define [laser_a0] and/or [laser_b0]");
  // A's beams must travel towards +z_A (to screen B), B's towards -z_B (to screen A).
  for (size_t i = 0; i < g.lasers_a.size(); ++i) {
    if (g.lasers_a[i].direction.z() <= 1e-6)
      c.Fail("laser_a" + std::to_string(i), "direction",
             "must point towards screen B (positive z component)");
  }
  for (size_t i = 0; i < g.lasers_b.size(); ++i) {
    if (g.lasers_b[i].direction.z() >= -1e-6)
      c.Fail("laser_b" + std::to_string(i), "direction",
             "must point towards screen A (negative z component)");
  }
  if (const auto meter = LoadDistanceMeter(c);
      meter && c.GetBoolOr("distance_meter", "enabled", true))
    g.distance_meter = meter;
  std::string error;
  if (!g.IsValid(&error)) c.Fail("geometry", "", error);
  return g;
}

EstimatorSettings LoadEstimatorSettings(const Config& c) {
  EstimatorSettings s;
  s.modules = static_cast<int>(c.GetInt("geometry", "modules", 1, 10000));
  s.geometry = LoadModuleGeometry(c);
  const double spot_sigma =
      c.GetDouble("geometry", "spot_sigma_m", Bounds{0, 1, true, false});  // (0, 1] m

  SolverOptions& o = s.solver;
  const std::string method =
      c.GetChoiceOr("solver", "method", "gauss-newton", {"gauss-newton", "levenberg-marquardt"});
  o.method = method == "gauss-newton" ? SolverOptions::Method::kGaussNewton
                                      : SolverOptions::Method::kLevenbergMarquardt;
  o.max_iterations = static_cast<int>(c.GetIntOr("solver", "max_iterations", 20, 1, 10000));
  o.step_tolerance = c.GetDoubleOr("solver", "step_tolerance", 1e-12, Bounds::Positive());
  o.rcond = c.GetDoubleOr("solver", "rcond", 1e-9, Bounds::Open(0, 1));
  o.z_prior_sigma_m = c.GetDoubleOr("solver", "z_prior_sigma_m", 0.05, Bounds::NonNegative());
  if (c.Has("solver", "gate_chi2"))
    c.Fail("solver", "gate_chi2",
           "replaced by gate_probability (the test's probability, e.g. 0.999; 0 disables)");
  o.gate_probability =
      c.GetDoubleOr("solver", "gate_probability", 0.999, Bounds{0, 1, false, true});  // [0, 1)
  o.default_sigma_m = spot_sigma;
  if (o.z_prior_sigma_m == 0 && !s.geometry.distance_meter)
    c.Fail("solver", "z_prior_sigma_m",
           "0 disables the z prior, which needs a [distance_meter]: z is unobservable otherwise");
  std::string error;
  if (!o.IsValid(&error)) c.Fail("solver", "", error);
  s.start =
      Vec6(c.GetDoublesOr("solver", "start", {0, 0, s.geometry.nominal_distance_m, 0, 0, 0}, 6));

  s.pairing_window_s = c.GetDoubleOr("pairing", "window_s", 0.02, Bounds::Between(0, 60));
  s.pairing_max_latency_s =
      c.GetDoubleOr("pairing", "max_latency_s", 0.5, Bounds::Between(0, 3600));
  if (s.pairing_max_latency_s < s.pairing_window_s)
    c.Fail("pairing", "max_latency_s", "must be >= window_s");

  s.ekf_enabled = c.GetBoolOr("ekf", "enabled", true);
  if (s.ekf_enabled) {
    s.ekf.process_noise_density =
        Vec6(c.GetDoubles("ekf", "process_noise_density", 6, Bounds::NonNegative()));
    if (c.Has("ekf", "initial_sigma"))
      s.ekf.initial_sigma = Vec6(c.GetDoubles("ekf", "initial_sigma", 6, Bounds::Positive()));
    s.ekf.default_sigma_m = spot_sigma;
    s.ekf.gate_probability = o.gate_probability;
    if (!s.ekf.IsValid(&error)) c.Fail("ekf", "", error);
  }

  // [chain] holds only mount_<k> keys, k = 1 .. modules-1; each is checked here.
  s.mounts.assign(s.modules, Eigen::Isometry3d::Identity());
  for (const std::string& key : c.Keys("chain")) {
    int k = -1;
    if (key.rfind("mount_", 0) == 0 && key.size() > 6 &&
        key.find_first_not_of("0123456789", 6) == std::string::npos && key.size() < 12)
      k = std::stoi(key.substr(6));
    if (k < 1 || k >= s.modules)
      c.Fail("chain", key,
             "unknown key: expected mount_1 .. mount_" + std::to_string(s.modules - 1) +
                 " (station k's frame to module k's station A)");
    s.mounts[k] = toTransform(Vec6(c.GetDoubles("chain", key, 6)));
  }
  c.DeclareOptionalSection("chain");  // may be empty: every key in it was checked above
  s.reference_utime = c.GetIntOr("reference", "utime", 0, 0);

  // Per-module overrides of the common geometry.
  const auto meter = LoadDistanceMeter(c);
  for (int k = 0; k < s.modules; ++k) {
    const std::string section = "module_" + std::to_string(k);
    ModuleGeometry g = s.geometry;
    Vector6 start = s.start;
    if (c.HasSection(section)) {
      g.nominal_distance_m =
          c.GetDoubleOr(section, "nominal_distance_m", g.nominal_distance_m, Bounds::Positive());
      start[kZ] += g.nominal_distance_m - s.geometry.nominal_distance_m;
      if (c.Has(section, "distance_meter")) {
        if (c.GetBool(section, "distance_meter")) {
          if (!meter)
            c.Fail(section, "distance_meter", "is true, but there is no [distance_meter]");
          g.distance_meter = meter;
        } else {
          g.distance_meter.reset();
        }
      }
      std::string error;
      if (!g.IsValid(&error)) c.Fail(section, "", error);
      if (s.solver.z_prior_sigma_m == 0 && !g.distance_meter)
        c.Fail(section, "distance_meter",
               "this module has no distance meter, but [solver] z_prior_sigma_m = 0 leaves z "
               "unobservable");
    }
    s.module_geometry.push_back(std::move(g));
    s.module_start.push_back(start);
  }
  return s;
}

}  // namespace civnav::displacement
