#include "civnav/eval/scoring.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "civnav/core/chi2.h"

namespace civnav::eval {

double Nees(const Vector6& e, const Matrix6& c) { return e.dot(c.ldlt().solve(e)); }

double NeesGivenZ(const Vector6& e, const Matrix6& c) {
  const int idx[5] = {displacement::kX, displacement::kY, displacement::kTheta, displacement::kPhi,
                      displacement::kPsi};
  constexpr int z = displacement::kZ;
  Eigen::Matrix<double, 5, 5> c5;
  Eigen::Matrix<double, 5, 1> e5, cz;
  for (int i = 0; i < 5; ++i) {
    e5[i] = e[idx[i]];
    cz[i] = c(idx[i], z);
    for (int j = 0; j < 5; ++j) c5(i, j) = c(idx[i], idx[j]);
  }
  if (c(z, z) > 0) {
    c5 -= cz * cz.transpose() / c(z, z);
    e5 -= cz * (e[z] / c(z, z));
  }
  return e5.dot(c5.ldlt().solve(e5));
}

std::pair<double, double> NeesBand(int dof, size_t n, double probability) {
  if (n == 0 || dof < 1 || !(probability > 0 && probability < 1))
    throw std::invalid_argument("NeesBand: need n >= 1, dof >= 1 and 0 < probability < 1");
  const double tail = 0.5 * (1 - probability);
  const int k = dof * static_cast<int>(n);
  const double nd = static_cast<double>(n);
  return {ChiSquareQuantile(tail, k) / nd, ChiSquareQuantile(1 - tail, k) / nd};
}

void ErrorStats::Add(double t_s, const Vector6& e, const Matrix6& c) {
  ++n_;
  sum_ += e;
  sum_sq_ += e.cwiseProduct(e);
  sum_var_ += c.diagonal();
  nees6_ += Nees(e, c);
  nees5_ += NeesGivenZ(e, c);
  t_s_.push_back(t_s);
  err_.push_back(e);
  sigma_.push_back(c.diagonal().cwiseMax(0.0).cwiseSqrt());
}

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

double ErrorStats::Rmse(int i) const { return n_ ? std::sqrt(sum_sq_[i] / n_) : kNaN; }
double ErrorStats::MeanError(int i) const { return n_ ? sum_[i] / n_ : kNaN; }
double ErrorStats::RmsSigma(int i) const { return n_ ? std::sqrt(sum_var_[i] / n_) : kNaN; }
double ErrorStats::MeanNees() const { return n_ ? nees6_ / n_ : kNaN; }
double ErrorStats::MeanNeesGivenZ() const { return n_ ? nees5_ / n_ : kNaN; }

}  // namespace civnav::eval
