// Shared fixtures of the structured_light tests: a distorted camera and stripe images rendered
// with known centres.
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "civnav/structured_light/camera.h"
#include "civnav/structured_light/detect.h"
#include "civnav/structured_light/laser.h"

namespace civnav::structured_light::testing {

// A 640x480 camera with OpenCV-typical barrel distortion (it does not fold in the image).
inline CameraIntrinsics DistortedCamera() {
  CameraIntrinsics k;
  k.fx = 600;
  k.fy = 610;
  k.cx = 319.5;
  k.cy = 241.0;
  k.k1 = -0.30;
  k.k2 = 0.12;
  k.p1 = 0.001;
  k.p2 = -0.0005;
  k.k3 = -0.01;
  k.width = 640;
  k.height = 480;
  return k;
}

// One Gaussian line profile along a column: value(v) = amplitude exp(-(v - centre)^2 / (2 s^2)).
struct Line {
  double centre = 0, sigma = 1, amplitude = 0;
};

// A grey image: background + the lines of each column (point-sampled) + Gaussian noise (seeded),
// rounded and clipped to [0, 255].
inline IntensityImage Render(int width, int height, double background,
                             const std::function<std::vector<Line>(int)>& lines_of_column,
                             double noise_sigma, unsigned seed) {
  IntensityImage im;
  im.width = width;
  im.height = height;
  im.data.assign(static_cast<size_t>(width) * height, 0);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, noise_sigma > 0 ? noise_sigma : 1);
  std::vector<double> col(height);
  for (int u = 0; u < width; ++u) {
    std::fill(col.begin(), col.end(), background);
    for (const Line& l : lines_of_column(u))
      for (int v = 0; v < height; ++v) {
        const double d = (v - l.centre) / l.sigma;
        if (std::abs(d) < 8) col[v] += l.amplitude * std::exp(-0.5 * d * d);
      }
    for (int v = 0; v < height; ++v) {
      const double x = col[v] + (noise_sigma > 0 ? noise(rng) : 0.0);
      im.data[static_cast<size_t>(v) * width + u] =
          static_cast<uint8_t>(std::clamp(std::lround(x), 0L, 255L));
    }
  }
  return im;
}

// The raw row of the stripe a flat wall at profile range z_p = wall_z draws in column u (NaN where
// the wall's line does not reach the column), from the geometry alone: points (x, 0, wall_z) of
// the profile frame projected through the distortion, interpolated at the column.
inline double StripeRow(const Camera& cam, const LaserPlane& plane, double wall_z, int u) {
  double prev_u = NAN, prev_v = NAN;
  for (double x = -3; x <= 3; x += 0.0005) {
    const Eigen::Vector3d X = plane.ToCamera({x, 0, wall_z});
    const Eigen::Vector2d px = cam.Distort(X.head<2>() / X.z());
    if (std::isfinite(prev_u) && prev_u <= u && px.x() > u)
      return prev_v + (px.y() - prev_v) * (u - prev_u) / (px.x() - prev_u);
    prev_u = px.x();
    prev_v = px.y();
  }
  return NAN;
}

inline double Rms(const std::vector<double>& e) {
  double s = 0;
  for (double x : e) s += x * x;
  return e.empty() ? NAN : std::sqrt(s / e.size());
}

}  // namespace civnav::structured_light::testing
