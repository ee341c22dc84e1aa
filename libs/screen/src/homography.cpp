// The pixel <-> screen-metre homography from four corner marks (normalised DLT).
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>

#include "civnav/screen/screen.h"

namespace civnav::screen {
namespace {

using Corners = std::array<Eigen::Vector2d, 4>;

std::string Str(const Eigen::Vector2d& p) {
  return "(" + std::to_string(p.x()) + ", " + std::to_string(p.y()) + ")";
}

// Checks one set of corners; `what` names it in messages ("corners_px" or "corners_m").
void CheckCorners(const Corners& c, const char* what) {
  for (int i = 0; i < 4; ++i) {
    if (!c[i].allFinite()) {
      throw std::invalid_argument(std::string("Homography::FromCorners: ") + what + "[" +
                                  std::to_string(i) + "] is not finite");
    }
  }
  double scale = 0.0;  // the largest distance between two corners
  for (int i = 0; i < 4; ++i) {
    for (int j = i + 1; j < 4; ++j) scale = std::max(scale, (c[i] - c[j]).norm());
  }
  for (int i = 0; i < 4; ++i) {
    for (int j = i + 1; j < 4; ++j) {
      if ((c[i] - c[j]).norm() <= 1e-9 * scale || scale == 0.0) {
        throw std::invalid_argument(std::string("Homography::FromCorners: ") + what + "[" +
                                    std::to_string(i) + "] and " + what + "[" + std::to_string(j) +
                                    "] coincide at " + Str(c[i]));
      }
    }
  }
  // Three corners are collinear when their triangle's area is tiny relative to scale^2.
  for (int i = 0; i < 4; ++i) {
    for (int j = i + 1; j < 4; ++j) {
      for (int k = j + 1; k < 4; ++k) {
        const Eigen::Vector2d a = c[j] - c[i], b = c[k] - c[i];
        const double cross = a.x() * b.y() - a.y() * b.x();
        if (std::abs(cross) <= 1e-6 * scale * scale) {
          throw std::invalid_argument(std::string("Homography::FromCorners: ") + what + "[" +
                                      std::to_string(i) + "], [" + std::to_string(j) + "] and [" +
                                      std::to_string(k) + "] are collinear");
        }
      }
    }
  }
}

// Similarity T with T * [p 1] centred on the centroid, mean distance sqrt(2) (Hartley).
Eigen::Matrix3d Normaliser(const Corners& c) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : c) mean += p / 4.0;
  double d = 0.0;
  for (const auto& p : c) d += (p - mean).norm() / 4.0;
  const double s = std::sqrt(2.0) / d;
  Eigen::Matrix3d T = Eigen::Matrix3d::Identity();
  T(0, 0) = T(1, 1) = s;
  T.block<2, 1>(0, 2) = -s * mean;
  return T;
}

Eigen::Vector2d Apply(const Eigen::Matrix3d& M, const Eigen::Vector2d& p) {
  const Eigen::Vector3d q = M * p.homogeneous();
  return q.hnormalized();
}

}  // namespace

Homography::Homography() : H_(Eigen::Matrix3d::Identity()), Hinv_(Eigen::Matrix3d::Identity()) {}

Homography Homography::FromCorners(const Corners& corners_px, const Corners& corners_m) {
  CheckCorners(corners_px, "corners_px");
  CheckCorners(corners_m, "corners_m");
  const Eigen::Matrix3d Tp = Normaliser(corners_px), Tm = Normaliser(corners_m);
  // Each correspondence gives two rows of A h = 0 (h = the 9 entries of Hn, row-major), with
  // Hn mapping normalised pixels to normalised metres.
  Eigen::Matrix<double, 8, 9> A;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d x = Tp * corners_px[i].homogeneous();
    const Eigen::Vector3d u = Tm * corners_m[i].homogeneous();
    A.row(2 * i) << x.transpose(), Eigen::RowVector3d::Zero(), -u.x() * x.transpose();
    A.row(2 * i + 1) << Eigen::RowVector3d::Zero(), x.transpose(), -u.y() * x.transpose();
  }
  // The null vector: the eigenvector of A^T A with the smallest eigenvalue (9x9, symmetric).
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> eig(A.transpose() * A);
  const Eigen::Matrix<double, 9, 1> h = eig.eigenvectors().col(0);
  Eigen::Matrix3d Hn;
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  Eigen::Matrix3d H = Tm.inverse() * Hn * Tp;

  // Consistent orderings: w has the same sign at all four corners (the line at infinity of the
  // screen plane does not cross the quadrilateral).
  int positive = 0;
  for (const auto& p : corners_px) positive += (H.row(2).dot(p.homogeneous()) > 0.0) ? 1 : 0;
  if (positive != 0 && positive != 4) {
    throw std::invalid_argument(
        "Homography::FromCorners: corners_px and corners_m are ordered inconsistently (the map "
        "would fold the screen through the line at infinity; are two corners swapped?)");
  }
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const auto& p : corners_px) centroid += p / 4.0;
  H /= H.row(2).dot(centroid.homogeneous());
  Homography out;
  out.H_ = H;
  out.Hinv_ = H.inverse();
  if (!out.Hinv_.allFinite()) {
    throw std::invalid_argument("Homography::FromCorners: the fitted homography is singular");
  }
  return out;
}

Homography Homography::FromMatrix(const Eigen::Matrix3d& screen_H_px) {
  if (!screen_H_px.allFinite()) {
    throw std::invalid_argument("Homography::FromMatrix: the matrix is not finite");
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(screen_H_px);
  const Eigen::Vector3d s = svd.singularValues();
  if (!(s(0) > 0.0) || s(2) <= 1e-12 * s(0)) {
    throw std::invalid_argument("Homography::FromMatrix: the matrix is singular");
  }
  Homography out;
  out.H_ = screen_H_px / s(0);
  out.Hinv_ = out.H_.inverse();
  return out;
}

Eigen::Vector2d Homography::PixelToScreen(const Eigen::Vector2d& px) const { return Apply(H_, px); }

Eigen::Vector2d Homography::ScreenToPixel(const Eigen::Vector2d& uv_m) const {
  return Apply(Hinv_, uv_m);
}

Eigen::Matrix2d Homography::JacobianAt(const Eigen::Vector2d& px) const {
  // uv = (a, b) / w with (a, b, w) = H [px 1]: d(uv)/d(px) = (H[0:2, 0:2] - uv H[2, 0:2]) / w.
  const Eigen::Vector3d q = H_ * px.homogeneous();
  const Eigen::Vector2d uv = q.head<2>() / q.z();
  return (H_.topLeftCorner<2, 2>() - uv * H_.block<1, 2>(2, 0)) / q.z();
}

}  // namespace civnav::screen
