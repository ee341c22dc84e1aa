// Synthetic screen images: Gaussian spots on a dark background with Gaussian noise.
#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>

#include "civnav/screen/screen.h"

namespace civnav::screen {
namespace {

// Standard normal samples from std::mt19937's raw output (Marsaglia's polar method), identical on
// every platform, unlike std::normal_distribution whose algorithm the standard leaves open.
class Normal {
 public:
  explicit Normal(uint32_t seed) : engine_(seed) {}
  double operator()() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double x, y, s;
    do {
      x = Uniform();
      y = Uniform();
      s = x * x + y * y;
    } while (s >= 1.0 || s == 0.0);
    const double f = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = y * f;
    has_spare_ = true;
    return x * f;
  }

 private:
  double Uniform() {  // in (-1, 1), 32 random bits
    return (static_cast<double>(engine_()) + 0.5) * (2.0 / 4294967296.0) - 1.0;
  }
  std::mt19937 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace

std::vector<uint8_t> RenderSpots(const std::vector<Eigen::Vector2d>& spots_m, const Homography& h,
                                 const RenderOptions& o) {
  std::ostringstream why;
  if (o.width <= 0 || o.height <= 0) {
    why << "size " << o.width << " x " << o.height << " is not positive";
  } else if (!(o.spot_sigma_px > 0.0 && std::isfinite(o.spot_sigma_px))) {
    why << "spot_sigma_px = " << o.spot_sigma_px << " must be finite and > 0";
  } else if (!(o.noise_sigma >= 0.0 && std::isfinite(o.noise_sigma))) {
    why << "noise_sigma = " << o.noise_sigma << " must be finite and >= 0";
  } else if (!std::isfinite(o.peak) || !std::isfinite(o.background)) {
    why << "peak and background must be finite";
  }
  if (!why.str().empty()) throw std::invalid_argument("RenderSpots: " + why.str());

  const int W = o.width, H = o.height;
  std::vector<double> image(static_cast<size_t>(W) * H, o.background);
  const double reach = 6.0 * o.spot_sigma_px;  // exp(-18) of the peak beyond it: negligible
  const double k = -0.5 / (o.spot_sigma_px * o.spot_sigma_px);
  for (size_t s = 0; s < spots_m.size(); ++s) {
    if (!spots_m[s].allFinite()) {
      throw std::invalid_argument("RenderSpots: spots_m[" + std::to_string(s) + "] is not finite");
    }
    const Eigen::Vector2d p = h.ScreenToPixel(spots_m[s]);
    if (!p.allFinite()) continue;  // at infinity: not in the image
    const double x0 = std::max(0.0, std::ceil(p.x() - reach));
    const double x1 = std::min(W - 1.0, std::floor(p.x() + reach));
    const double y0 = std::max(0.0, std::ceil(p.y() - reach));
    const double y1 = std::min(H - 1.0, std::floor(p.y() + reach));
    for (int r = static_cast<int>(y0); r <= static_cast<int>(y1); ++r) {
      for (int c = static_cast<int>(x0); c <= static_cast<int>(x1); ++c) {
        const double dx = c - p.x(), dy = r - p.y();
        image[static_cast<size_t>(r) * W + c] += o.peak * std::exp(k * (dx * dx + dy * dy));
      }
    }
  }
  Normal normal(o.seed);
  std::vector<uint8_t> out(image.size());
  for (size_t i = 0; i < image.size(); ++i) {
    const double v = image[i] + (o.noise_sigma > 0.0 ? o.noise_sigma * normal() : 0.0);
    out[i] = static_cast<uint8_t>(std::clamp(std::round(v), 0.0, 255.0));
  }
  return out;
}

ImageView Gray8View(const std::vector<uint8_t>& pixels, int width, int height) {
  if (width <= 0 || height <= 0 || pixels.size() != static_cast<size_t>(width) * height) {
    throw std::invalid_argument("Gray8View: " + std::to_string(pixels.size()) +
                                " bytes do not make a " + std::to_string(width) + " x " +
                                std::to_string(height) + " image");
  }
  ImageView v;
  v.width = width;
  v.height = height;
  v.row_stride = width;
  v.format = PixelFormat::kGray8;
  v.data = pixels.data();
  return v;
}

}  // namespace civnav::screen
