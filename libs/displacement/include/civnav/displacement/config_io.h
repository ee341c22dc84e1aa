// Reading the displacement estimator's settings from a strict civnav::Config (INI).
//
// Sections (see config/displacement_paper.ini for a commented example):
//   [geometry]        modules, nominal_distance_m, spot_sigma_m
//   [laser_a<i>]      origin_m (x y z), direction (x y z; normalised): lasers on station A, i = 0..
//   [laser_b<i>]      the same for station B
//   [distance_meter]  optional: enabled, origin_m, direction (on station A, aimed at screen B;
//                     each reading carries its sigma, else [geometry] spot_sigma_m applies)
//   [solver]          method, max_iterations, step_tolerance, rcond, z_prior_sigma_m,
//                     gate_probability (the consistency test of solver.h and of the EKF's
//                     innovations; 0 disables; the old gate_chi2 is an error naming its
//                     replacement), start
//   [pairing]         window_s, max_latency_s
//   [ekf]             enabled, process_noise_density (6), initial_sigma (6, optional)
//   [chain]           mount_<k> = x y z theta phi psi (station k's frame to A_k), k = 1..modules-1
//   [reference]       utime: reference epoch of displacement.csv (0 = the first complete epoch)
// Every problem (missing key, bad number, impossible geometry) throws civnav::ConfigError naming
// the file, the section and the key.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "civnav/core/config.h"
#include "civnav/displacement/chain.h"
#include "civnav/displacement/ekf.h"
#include "civnav/displacement/solver.h"

namespace civnav::displacement {

struct EstimatorSettings {
  int modules = 1;
  ModuleGeometry geometry;                      ///< the common geometry ([geometry], lasers)
  std::vector<ModuleGeometry> module_geometry;  ///< per module: the common one with [module_<k>]
  std::vector<Vector6> module_start;            ///< per module: start, z at its nominal distance
  SolverOptions solver;
  Vector6 start = Vector6::Zero();
  double pairing_window_s = 0.02;
  double pairing_max_latency_s = 0.5;
  bool ekf_enabled = true;
  EkfOptions ekf;
  std::vector<Eigen::Isometry3d> mounts;  ///< one per module; mounts[0] = identity
  int64_t reference_utime = 0;
};

/// [geometry] nominal_distance_m, [laser_a*], [laser_b*], [distance_meter].
ModuleGeometry LoadModuleGeometry(const Config& config);

/// Everything the estimator needs; validates the geometry and the solver options.
EstimatorSettings LoadEstimatorSettings(const Config& config);

}  // namespace civnav::displacement
