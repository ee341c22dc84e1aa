#include "civnav/structured_light/calibrate.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <random>
#include <sstream>

namespace civnav::structured_light {
namespace {

std::vector<cv::Point3f> ToCv(const std::vector<Eigen::Vector3d>& p) {
  std::vector<cv::Point3f> out;
  out.reserve(p.size());
  for (const auto& x : p)
    out.emplace_back(static_cast<float>(x.x()), static_cast<float>(x.y()),
                     static_cast<float>(x.z()));
  return out;
}
std::vector<cv::Point2f> ToCv(const std::vector<Eigen::Vector2d>& p) {
  std::vector<cv::Point2f> out;
  out.reserve(p.size());
  for (const auto& x : p) out.emplace_back(static_cast<float>(x.x()), static_cast<float>(x.y()));
  return out;
}

cv::Mat CameraMatrix(const CameraIntrinsics& k) {
  return (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
}
cv::Mat Distortion(const CameraIntrinsics& k) {
  return (cv::Mat_<double>(1, 5) << k.k1, k.k2, k.p1, k.p2, k.k3);
}

double ViewRms(const std::vector<cv::Point3f>& object, const std::vector<cv::Point2f>& image,
               const cv::Mat& rvec, const cv::Mat& tvec, const cv::Mat& K, const cv::Mat& D) {
  std::vector<cv::Point2f> projected;
  cv::projectPoints(object, rvec, tvec, K, D, projected);
  double s = 0;
  for (size_t i = 0; i < image.size(); ++i) {
    const cv::Point2f e = projected[i] - image[i];
    s += e.x * e.x + e.y * e.y;
  }
  return std::sqrt(s / image.size());
}

// Least-squares plane through `p` (indices `idx`): n.X + d = 0, with the singular values of the
// centred points.
struct Lsq {
  Eigen::Vector3d n;
  double d;
  Eigen::Vector3d singular;
};
Lsq FitLsq(const std::vector<Eigen::Vector3d>& p, const std::vector<int>& idx) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int i : idx) c += p[i];
  c /= static_cast<double>(idx.size());
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  for (int i : idx) S += (p[i] - c) * (p[i] - c).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(S);  // ascending eigenvalues
  Lsq out;
  out.n = es.eigenvectors().col(0);
  out.d = -out.n.dot(c);
  out.singular = es.eigenvalues().cwiseMax(0).cwiseSqrt().reverse();
  return out;
}

}  // namespace

CameraCalibration CalibrateCamera(const std::vector<std::vector<Eigen::Vector2d>>& views,
                                  const BoardSpec& board, int width, int height,
                                  const CameraCalibrationOptions& options) {
  std::string error;
  if (!board.IsValid(&error)) throw CalibrationError(error);
  if (width <= 0 || height <= 0) throw CalibrationError("image size must be positive");
  const int min_views = std::max(3, options.min_views);
  if (static_cast<int>(views.size()) < min_views) {
    std::ostringstream m;
    m << "too few views with the board found: " << views.size() << ", need at least " << min_views;
    throw CalibrationError(m.str());
  }
  const auto object = ToCv(board.ObjectPoints());
  std::vector<std::vector<cv::Point3f>> objects;
  std::vector<std::vector<cv::Point2f>> images;
  for (size_t v = 0; v < views.size(); ++v) {
    if (views[v].size() != object.size()) {
      std::ostringstream m;
      m << "view " << v << " has " << views[v].size() << " points, the board " << object.size();
      throw CalibrationError(m.str());
    }
    objects.push_back(object);
    images.push_back(ToCv(views[v]));
  }
  int flags = 0;
  if (options.fix_k3) flags |= cv::CALIB_FIX_K3;
  if (options.fix_aspect_ratio) flags |= cv::CALIB_FIX_ASPECT_RATIO;
  if (options.zero_tangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  cv::Mat K = cv::Mat::eye(3, 3, CV_64F), D = cv::Mat::zeros(1, 5, CV_64F);
  std::vector<cv::Mat> rvecs, tvecs;
  double rms = 0;
  try {
    rms = cv::calibrateCamera(
        objects, images, cv::Size(width, height), K, D, rvecs, tvecs, flags,
        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  } catch (const cv::Exception& e) {
    throw CalibrationError(std::string("calibrateCamera failed: ") + e.what());
  }
  CameraCalibration out;
  CameraIntrinsics& k = out.intrinsics;
  k.fx = K.at<double>(0, 0);
  k.fy = K.at<double>(1, 1);
  k.cx = K.at<double>(0, 2);
  k.cy = K.at<double>(1, 2);
  const double* d = D.ptr<double>();
  k.k1 = d[0];
  k.k2 = d[1];
  k.p1 = d[2];
  k.p2 = d[3];
  k.k3 = D.total() > 4 ? d[4] : 0;
  k.width = width;
  k.height = height;
  if (!k.IsValid(&error) || !std::isfinite(rms))
    throw CalibrationError("calibration gave an invalid camera: " + error);
  out.rms_px = rms;
  for (size_t v = 0; v < views.size(); ++v)
    out.view_rms_px.push_back(ViewRms(objects[v], images[v], rvecs[v], tvecs[v], K, D));
  return out;
}

std::optional<BoardPose> EstimateBoardPose(const Camera& camera, const BoardSpec& board,
                                           const std::vector<Eigen::Vector2d>& points) {
  std::string error;
  if (!board.IsValid(&error)) return std::nullopt;
  const auto object = ToCv(board.ObjectPoints());
  if (points.size() != object.size()) return std::nullopt;
  const auto image = ToCv(points);
  const cv::Mat K = CameraMatrix(camera.intrinsics()), D = Distortion(camera.intrinsics());
  cv::Mat rvec, tvec;
  try {
    if (!cv::solvePnP(object, image, K, D, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE))
      return std::nullopt;
  } catch (const cv::Exception&) {
    return std::nullopt;
  }
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  BoardPose pose;
  for (int i = 0; i < 3; ++i) {
    pose.t[i] = tvec.at<double>(i);
    for (int j = 0; j < 3; ++j) pose.R(i, j) = R.at<double>(i, j);
  }
  if (!pose.R.allFinite() || !pose.t.allFinite() || !(pose.t.z() > 0)) return std::nullopt;
  pose.rms_px = ViewRms(object, image, rvec, tvec, K, D);
  return pose;
}

TargetPlane BoardTarget(const BoardPose& pose, const BoardSpec& board, double margin_m) {
  TargetPlane t;
  t.normal = pose.R.col(2);
  t.offset = -t.normal.dot(pose.t);
  t.pose = pose;
  t.extent = board.Extent() + Eigen::Vector4d(-margin_m, margin_m, -margin_m, margin_m);
  return t;
}

TargetPlane FlatTarget(double distance_m) {
  if (!(distance_m > 0 && std::isfinite(distance_m)))
    throw std::invalid_argument("structured_light::FlatTarget: distance must be finite and > 0");
  TargetPlane t;
  t.normal = Eigen::Vector3d::UnitZ();
  t.offset = -distance_m;
  return t;
}

IntensityImage StripeIntensity(const ImageView& stripe, const ImageView* board_image,
                               const LaserColour& colour) {
  IntensityImage out = ToIntensity(stripe, colour);
  if (!board_image) return out;
  if (board_image->width != stripe.width || board_image->height != stripe.height ||
      board_image->format != stripe.format)
    throw std::invalid_argument(
        "structured_light::StripeIntensity: the board image's size or format is not the stripe "
        "image's");
  const IntensityImage off = ToIntensity(*board_image, colour);
  for (size_t i = 0; i < out.data.size(); ++i)
    out.data[i] = static_cast<uint8_t>(std::max(0, int{out.data[i]} - int{off.data[i]}));
  return out;
}

StripeOnTarget StripePointsOnTarget(const Camera& camera, const IntensityImage& stripe,
                                    const DetectorSettings& detector, const TargetPlane& target) {
  const auto& k = camera.intrinsics();
  if (k.HasImageSize() && (k.width != stripe.width || k.height != stripe.height))
    throw std::invalid_argument(
        "structured_light::StripePointsOnTarget: the image size is not the camera's");
  const Detection det = DetectStripe(stripe, detector);
  StripeOnTarget out;
  out.columns = stripe.width;
  for (int u = 0; u < stripe.width; ++u) {
    const StripeCentre& c = det.columns[u];
    if (!c.found) continue;
    ++out.found;
    const Eigen::Vector2d pixel(u, c.row);
    const auto q = camera.Undistort(pixel);
    if (!q) {
      ++out.no_ray;
      continue;
    }
    const Eigen::Vector3d ray(q->x(), q->y(), 1);
    const double nr = target.normal.dot(ray);
    const double s = std::abs(nr) > 1e-12 ? -target.offset / nr : -1;
    if (!(s > 0) || !std::isfinite(s)) {
      ++out.no_ray;
      continue;
    }
    const Eigen::Vector3d X = s * ray;
    if (target.pose) {
      const Eigen::Vector3d b = target.pose->R.transpose() * (X - target.pose->t);
      if (b.x() < target.extent[0] || b.x() > target.extent[1] || b.y() < target.extent[2] ||
          b.y() > target.extent[3]) {
        ++out.off_target;
        out.off_target_pixels.push_back(pixel);
        continue;
      }
    }
    out.points.push_back(X);
    out.pixels.push_back(pixel);
  }
  return out;
}

PlaneFit FitLaserPlane(const std::vector<std::vector<Eigen::Vector3d>>& views,
                       const PlaneFitOptions& options) {
  if (!(options.inlier_threshold_m > 0 && std::isfinite(options.inlier_threshold_m)))
    throw CalibrationError("plane fit: the inlier threshold must be finite and > 0");
  if (options.iterations < 1) throw CalibrationError("plane fit: iterations must be >= 1");
  std::vector<Eigen::Vector3d> p;
  std::vector<int> view_of;
  for (size_t v = 0; v < views.size(); ++v)
    for (const auto& x : views[v]) {
      if (!x.allFinite()) continue;
      p.push_back(x);
      view_of.push_back(static_cast<int>(v));
    }
  const int n = static_cast<int>(p.size());
  if (n < 3) throw CalibrationError("plane fit: fewer than 3 stripe points on the targets");
  double scale = 0;  // the cloud's size, for the degeneracy test of a sample
  {
    Eigen::Vector3d lo = p[0], hi = p[0];
    for (const auto& x : p) {
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
    }
    scale = (hi - lo).norm();
  }
  const double thr = options.inlier_threshold_m;
  auto inliers_of = [&](const Eigen::Vector3d& nn, double d) {
    std::vector<int> in;
    for (int i = 0; i < n; ++i)
      if (std::abs(nn.dot(p[i]) + d) <= thr) in.push_back(i);
    return in;
  };
  // RANSAC: the sample whose plane has the most inliers (ties: the smaller sum of distances).
  std::mt19937 rng(options.seed);
  std::uniform_int_distribution<int> pick(0, n - 1);
  std::vector<int> best;
  double best_cost = 0;
  for (int it = 0; it < options.iterations; ++it) {
    const int a = pick(rng), b = pick(rng), c = pick(rng);
    Eigen::Vector3d nn = (p[b] - p[a]).cross(p[c] - p[a]);
    const double len = nn.norm();
    // Collinear samples (e.g. three points of one view's line) define no plane.
    if (!(len > 1e-6 * scale * scale)) continue;
    nn /= len;
    const double d = -nn.dot(p[a]);
    double cost = 0;
    int count = 0;
    for (int i = 0; i < n; ++i) {
      const double e = std::abs(nn.dot(p[i]) + d);
      if (e <= thr) {
        ++count;
        cost += e;
      }
    }
    if (count > static_cast<int>(best.size()) ||
        (count == static_cast<int>(best.size()) && count > 0 && cost < best_cost)) {
      best = inliers_of(nn, d);
      best_cost = cost;
    }
  }
  if (best.size() < 3)
    throw CalibrationError("plane fit: no three stripe points from different views span a plane");
  // Least-squares refinement and re-selection until the inlier set is stable.
  Lsq fit = FitLsq(p, best);
  for (int round = 0; round < 20; ++round) {
    std::vector<int> next = inliers_of(fit.n, fit.d);
    if (next.size() < 3) break;
    const bool same = next == best;
    best = std::move(next);
    fit = FitLsq(p, best);
    if (same) break;
  }
  PlaneFit out;
  out.view_inliers.assign(views.size(), 0);
  out.view_outliers.assign(views.size(), 0);
  std::vector<char> is_in(n, 0);
  for (int i : best) is_in[i] = 1;
  double ss = 0;
  for (int i = 0; i < n; ++i) {
    if (is_in[i]) {
      const double e = fit.n.dot(p[i]) + fit.d;
      ss += e * e;
      ++out.view_inliers[view_of[i]];
    } else {
      ++out.view_outliers[view_of[i]];
    }
  }
  out.inliers = static_cast<int>(best.size());
  out.outliers = n - out.inliers;
  out.rms_m = std::sqrt(ss / out.inliers);
  out.views_used = static_cast<int>(
      std::count_if(out.view_inliers.begin(), out.view_inliers.end(), [](int c) { return c > 0; }));
  if (out.views_used < 2)
    throw CalibrationError(
        "plane fit: the stripe points of fewer than two views fit one plane; a plane needs "
        "views at two or more board poses");
  // One line (every view's stripe parallel or coincident): the second singular value is small.
  if (!(fit.singular[1] > 10 * thr * std::sqrt(static_cast<double>(out.inliers))))
    throw CalibrationError(
        "plane fit: the stripe points lie on one line (board poses too alike); tilt or move the "
        "board between views");
  double sign = fit.d < 0 ? -1 : 1;
  out.abcd << sign * fit.n, sign * fit.d;
  if (!out.abcd.allFinite() || !std::isfinite(out.rms_m))
    throw CalibrationError("plane fit: not finite");
  return out;
}

}  // namespace civnav::structured_light
