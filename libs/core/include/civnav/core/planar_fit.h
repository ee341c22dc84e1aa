// The least-squares planar fits shared by the programs and the scoring (Umeyama 1991 in 2D):
// the rigid transform (rotation and translation) or the similarity (with scale) that takes a set
// of points onto their partners. beacon-slam ties its map to surveyed beacons with the rigid fit;
// civnav-eval scores maps and paths after both fits.
#pragma once

#include <cstddef>
#include <vector>

namespace civnav::core {

/// q = scale * R(theta) * p + (tx, ty).
struct PlanarTransform {
  double theta = 0.0, scale = 1.0, tx = 0.0, ty = 0.0;
  void Apply(double x, double y, double* ox, double* oy) const;
  /// A covariance (sxx, sxy, syy) of a moved point: scale^2 R C R^T, in place.
  void Transform(double* sxx, double* sxy, double* syy) const;
};

/// Pairs (p, q) gathered one by one, then fitted: the centroids and the centred cross terms
/// C = sum p.q, S = sum p x q, spread = sum |p|^2 (two passes, so far-off coordinates keep their
/// precision).
class PlanarFit {
 public:
  void Add(double px, double py, double qx, double qy);
  size_t size() const { return pairs_.size(); }
  /// The spread of the p about their centroid (sum of squared distances); 0 for fewer than 2.
  double Spread() const;
  /// The rigid fit (scale 1). One pair: translation only; none: identity.
  PlanarTransform Rigid() const;
  /// The similarity fit (Umeyama's scale); scale 1 when the p have no spread.
  PlanarTransform Similarity() const;
  /// RMS distance between the moved p and their q; 0 when there are none.
  double Rms(const PlanarTransform& t) const;

 private:
  struct Moments {
    double pcx = 0, pcy = 0, qcx = 0, qcy = 0, c = 0, s = 0, pp = 0;
  };
  Moments Compute() const;
  static PlanarTransform From(const Moments& m, double scale);
  struct Pair {
    double px, py, qx, qy;
  };
  std::vector<Pair> pairs_;
};

}  // namespace civnav::core
