// Simulator of dual laser-vision modules along a structure, with ground truth.
//
// Each module's true pose A_T_B follows base + amplitude * sin(omega * t + phase) per parameter
// (the paper's disturbance is x = 0.01 sin(0.1 t)), and its distance z along the beams may move
// too: a steady drift (settlement, creep) and a thermal expansion cycle; spots are the exact
// kinematics of the module geometry plus noise (uniform on [-a, a] as in the paper, or Gaussian
// with sigma a); spots can be dropped at random, and the two screens can be reported in separate
// messages, as cameras on two hosts would. Deterministic for a given seed.
#pragma once

#include <cstdint>
#include <vector>

#include "civnav/displacement/kinematics.h"

namespace civnav::sim {

using displacement::Observation;
using displacement::Vector6;

/// Motion of one module, t in seconds:
///   pose(t) = base + amplitude .* sin(omega .* t + phase)
///   z(t)   += z_drift_m_per_s * t + z_amplitude_m * sin(2 pi t / z_period_s)
/// The z terms move station B along the beams: a steady drift (settlement, creep) and a thermal
/// expansion cycle, the same for every module of a structure (no phase). Parallel beams cannot
/// see them; a distance meter can.
struct ModuleMotion {
  Vector6 base = (Vector6() << 0, 0, 100, 0, 0, 0).finished();
  Vector6 amplitude = Vector6::Zero();
  Vector6 omega_rad_s = Vector6::Zero();
  Vector6 phase_rad = Vector6::Zero();
  double z_drift_m_per_s = 0.0;
  double z_amplitude_m = 0.0;
  double z_period_s = 0.0;  ///< > 0 when z_amplitude_m != 0
  Vector6 PoseAt(double t_s) const;
};

struct DisplacementScenario {
  enum class Noise { kUniform, kGaussian };
  int modules = 1;
  double duration_s = 10.0;
  double rate_hz = 10.0;
  int64_t start_utime = 1767225600000000;  // 2026-01-01T00:00:00Z
  std::vector<ModuleMotion> motion;        // one per module
  Noise noise = Noise::kUniform;
  double noise_m = 0.001;         // half-width (uniform) or sigma (Gaussian) of spot noise
  double range_noise_m = 0.001;   // sigma of the distance meter (Gaussian)
  double drop_probability = 0.0;  // each spot independently missing
  uint32_t seed = 1;
  bool IsValid(std::string* error) const;
};

/// One module's frame: the true pose and what its cameras (and distance meter) saw.
struct SimFrame {
  int64_t utime = 0;
  int module = 0;
  Vector6 truth = Vector6::Zero();
  Observation observation;
};

/// Frames in time order (all modules of an epoch share its utime). The spot sigma carried by each
/// spot is the noise's standard deviation (a / sqrt(3) for uniform noise).
/// `geometries`: one per module (or one for all).
std::vector<SimFrame> SimulateDisplacement(
    const std::vector<displacement::ModuleGeometry>& geometries,
    const DisplacementScenario& scenario);

}  // namespace civnav::sim
