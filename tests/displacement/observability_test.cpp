// What the spots determine: sigma_psi of the paper's layout, and how a distance meter or toed-in
// beams shrink sigma_z, sigma_theta, sigma_phi.
#include <gtest/gtest.h>

#include <cstdio>

#include "civnav/displacement/solver.h"
#include "test_util.h"

namespace civnav::displacement {
namespace {

using testing::PaperTruth;

using testing::kA;
using testing::kSigma;

Vector6 Sigmas(const ModuleGeometry& g, const SolverOptions& o, int* rank = nullptr) {
  Matrix6 C;
  EXPECT_TRUE(
      CovarianceAt(g, o, PredictAll(g, PaperTruth(), kSigma), PaperTruth(), &C, nullptr, rank));
  EXPECT_TRUE(C.allFinite());
  return C.diagonal().cwiseSqrt();
}

ModuleGeometry ToedIn(double toe_rad) {
  ModuleGeometry g = ModuleGeometry::Paper();
  g.lasers_a[0].direction = Eigen::Vector3d(toe_rad, 0, 1).normalized();
  g.lasers_a[1].direction = Eigen::Vector3d(-toe_rad, 0, 1).normalized();
  g.lasers_b[0].direction = Eigen::Vector3d(toe_rad, 0, -1).normalized();
  g.lasers_b[1].direction = Eigen::Vector3d(-toe_rad, 0, -1).normalized();
  return g;
}

TEST(Observability, SigmaPsiOfThePaperLayout) {
  const Vector6 s = Sigmas(ModuleGeometry::Paper(), SolverOptions{});
  std::printf("paper layout, +-1 mm uniform: sigma_psi = %.3f mrad\n", s[kPsi] * 1e3);
  EXPECT_NEAR(s[kPsi], 5.8e-3, 0.1 * 5.8e-3);
  // x, y are known to the spots' sub-millimetre level; z only through the prior.
  EXPECT_LT(s[kX], 1e-3);
  EXPECT_LT(s[kY], 1e-3);
  EXPECT_NEAR(s[kZ], 0.05, 1e-4);
}

// Without the prior, z is known only through the second-order dependence of screen B's spots on
// theta and phi: the smallest singular value of the column-scaled Jacobian is tiny but above
// 1e-9 of the largest. With the default rcond (1e-9) that direction is kept and z gets an honest,
// enormous sigma; with rcond = 1e-6 it is truncated (rank 5), its variance stays huge and finite.
TEST(Observability, ParallelBeamsWithoutPriorLeaveZUndetermined) {
  SolverOptions o;
  o.z_prior_sigma_m = 0;
  int rank = 0;
  Vector6 s = Sigmas(ModuleGeometry::Paper(), o, &rank);
  EXPECT_EQ(rank, 6);
  EXPECT_GT(s[kZ], 1e4);
  o.rcond = 1e-6;
  s = Sigmas(ModuleGeometry::Paper(), o, &rank);
  EXPECT_EQ(rank, 5);
  EXPECT_GT(s[kZ], 1e4);  // huge but finite
  EXPECT_TRUE(std::isfinite(s[kZ]));
}

TEST(Observability, DistanceMeterAndToedInBeamsShrinkZThetaPhi) {
  const SolverOptions o;  // z prior sigma 0.05 m kept in all three
  const Vector6 parallel = Sigmas(ModuleGeometry::Paper(), o);
  ModuleGeometry with_meter = ModuleGeometry::Paper();
  with_meter.distance_meter = DistanceMeter{};
  const Vector6 meter = Sigmas(with_meter, o);
  const Vector6 toed = Sigmas(ToedIn(0.005), o);
  SolverOptions no_prior;
  no_prior.z_prior_sigma_m = 0;
  int rank = 0;
  const Vector6 toed_only = Sigmas(ToedIn(0.005), no_prior, &rank);
  EXPECT_EQ(rank, 6);
  std::printf("%-28s %12s %14s %14s\n", "configuration", "sigma_z [m]", "sigma_th [urad]",
              "sigma_phi [urad]");
  auto row = [](const char* name, const Vector6& s) {
    std::printf("%-28s %12.3e %14.4f %14.4f\n", name, s[kZ], s[kTheta] * 1e6, s[kPhi] * 1e6);
  };
  row("parallel (z prior 5 cm)", parallel);
  row("parallel + distance meter", meter);
  row("toed-in 5 mrad (z prior)", toed);
  row("toed-in 5 mrad (no prior)", toed_only);
  // Both additions shrink all three; for z the meter beats the toed-in beams, while the toed-in
  // beams also give screen B's spots first-order sensitivity to the tilts (theta, phi).
  for (int i : {kZ, kTheta, kPhi}) {
    EXPECT_LT(meter[i], parallel[i]) << i;
    EXPECT_LT(toed[i], parallel[i]) << i;
  }
  EXPECT_LT(meter[kZ], toed[kZ]);
  EXPECT_LT(toed[kTheta], meter[kTheta]);
  EXPECT_LT(toed[kPhi], meter[kPhi]);
  EXPECT_LT(toed_only[kZ], 1.0);  // z observable from toed-in beams alone
  EXPECT_LT(meter[kZ], 2 * kSigma);
}

}  // namespace
}  // namespace civnav::displacement
