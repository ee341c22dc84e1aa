// Dual laser-vision kinematics (Myung et al. 2010, section 3): the pose of a module, its geometry,
// and the spots its lasers draw on the two screens, with analytic Jacobians.
//
// Frames and pose. A module has two stations, A and B, each with its own frame. The pose of the
// module is P = [x y z theta phi psi] (metres, radians) with
//     A_T_B = T(x, y, z) * Rx(theta) * Ry(phi) * Rz(psi),
// station B's frame expressed in station A's frame: p_A = R p_B + t. (This is not MRPT's
// yaw-pitch-roll.) At P = 0 the frames are parallel; nominally B sits at z = nominal_distance_m
// along A's +z axis. Every 6-vector and 6x6 covariance in this library is ordered
// x y z theta phi psi (translation first).
//
// Screens and lasers. Each station carries a screen, the plane z = 0 of its own frame, and point
// lasers, each an origin o (metres) and a unit direction d in its station's frame. A's lasers point
// along +z_A and hit screen B; B's lasers point along -z_B and hit screen A.
//   - Spot on screen B of A-laser i: the beam o + s d (in A) in B's coordinates is
//     q(s) = R^T (o + s d - t); s is chosen so that q_z = 0; the spot is (q_x, q_y).
//   - Spot on screen A of B-laser j: p(s) = R (o + s d) + t; s so that p_z = 0; spot (p_x, p_y).
//   - The optional distance meter on station A measures the range s along its beam to the plane
//     of screen B (the same intersection as an A-laser; at the nominal pose it is about z).
//
// Observability. With parallel beams the spots on screen B do not depend on z at all, and the
// spots fix only x, y, psi and the products z*tan(theta), z*tan(phi): z is unobservable and
// theta, phi are known only through z. psi is weak: its lever arm is the lasers' separation
// (sigma_psi is about 5.8 mrad for +-1 mm uniform spot noise with lasers 0.1 m apart). A distance
// meter measures z directly; toed-in (non-parallel) beams make z observable through the change of
// the spots' separation with distance. Without either, the solver holds z at nominal_distance_m by
// a prior pseudo-measurement (see SolverOptions::z_prior_sigma_m).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

namespace civnav::displacement {

using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;

// Most lasers a station may carry (fixes the solver's stack storage).
constexpr int kMaxLasersPerStation = 8;

// Index of each parameter in a pose vector or covariance.
enum Param { kX = 0, kY, kZ, kTheta, kPhi, kPsi };

// A_T_B = T(x,y,z) Rx(theta) Ry(phi) Rz(psi).
Eigen::Isometry3d toTransform(const Vector6& p);
// Inverse of toTransform: theta, psi in (-pi, pi], phi in [-pi/2, pi/2];
// fromTransform(toTransform(p)) == p for |theta|, |psi| < pi and |phi| < pi/2.
Vector6 fromTransform(const Eigen::Isometry3d& T);

// A point laser: origin (metres) and unit direction in its station's frame.
struct Laser {
  Eigen::Vector3d origin_m{0, 0, 0};
  Eigen::Vector3d direction{0, 0, 1};
};

// A distance meter on station A: it measures the range along its beam to the plane of screen B.
struct DistanceMeter {
  Eigen::Vector3d origin_m{0, 0, 0};
  Eigen::Vector3d direction{0, 0, 1};
};

// The rigid geometry of one module.
struct ModuleGeometry {
  std::vector<Laser> lasers_a;                  // on station A, hit screen B
  std::vector<Laser> lasers_b;                  // on station B, hit screen A
  std::optional<DistanceMeter> distance_meter;  // on station A
  double nominal_distance_m = 100.0;

  // False (with a message naming the field) for: more than kMaxLasersPerStation lasers on a
  // station, no laser at all, non-finite values, zero or non-unit directions (|norm - 1| > 1e-6),
  // nominal_distance_m <= 0, or a beam that at the nominal pose is parallel to its target screen
  // or points away from it (A's beams need direction.z > 0, B's direction.z < 0).
  bool IsValid(std::string* error) const;

  // The paper's layout: 2 parallel lasers per station at origins (0, 1.0, 0) then (0, 0.9, 0),
  // directions A: (0, 0, 1), B: (0, 0, -1), stations 100 m apart, no distance meter.
  static ModuleGeometry Paper();

  // True when all beams of both stations are parallel to each other (the sign of a direction
  // does not matter): then z is unobservable from the spots.
  bool AllBeamsParallel() const;
};

// Which screen a spot is on. Screen A shows B's lasers; screen B shows A's lasers.
enum class Screen : int { kA = 0, kB = 1 };

// One laser spot as measured on a screen, in that screen's frame (its plane z = 0).
struct Spot {
  Screen screen = Screen::kA;
  int laser = 0;  // index into lasers_b for Screen::kA, into lasers_a for Screen::kB
  Eigen::Vector2d uv_m{0, 0};
  double sigma_m = 0.0;  // 1-sigma per coordinate; <= 0: the solver's default
};

// The measurements of one module at one instant.
struct Observation {
  std::vector<Spot> spots;
  std::optional<double> range_m;  // distance meter reading, if any
  double range_sigma_m = 0.001;
};

// Predicted spot of laser `laser` on `screen` at pose P, and optionally its 2x6 Jacobian
// d(uv)/dP (nullptr skips it). Returns false, leaving the outputs untouched, when the beam does
// not meet the screen (parallel to it, or the screen is behind the laser: s <= 0) or the laser
// index is out of range.
bool PredictSpot(const ModuleGeometry& geometry, const Vector6& P, Screen screen, int laser,
                 Eigen::Vector2d* uv, Eigen::Matrix<double, 2, 6>* J);

// Predicted distance-meter range at pose P and optionally its 1x6 Jacobian. False when no meter
// is configured or its beam does not meet screen B.
bool PredictRange(const ModuleGeometry& geometry, const Vector6& P, double* range,
                  Eigen::Matrix<double, 1, 6>* J);

// Every spot that meets its screen (screen A in lasers_b order, then screen B in lasers_a order),
// each with sigma_m, and the range if a meter is configured (range_sigma_m = sigma_m). For
// simulators.
Observation PredictAll(const ModuleGeometry& geometry, const Vector6& P, double sigma_m);

}  // namespace civnav::displacement
