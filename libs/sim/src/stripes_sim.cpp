#include "civnav/sim/stripes_sim.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace civnav::sim {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// rho - D(phi) at raw pixel (u, v): NaN where the pixel has no point in front of the camera or
// the lit point in its direction is beyond max_range.
struct Residual {
  const std::vector<Segment2>& scene;
  const structured_light::Triangulator& tri;
  double max_range_m;
  double operator()(double u, double v, structured_light::StripePoint* out = nullptr) const {
    const auto p = tri.Triangulate(Eigen::Vector2d(u, v));
    if (!p) return kNaN;
    const Eigen::Vector2d q(p->profile.x(), p->profile.z());
    const double rho = q.norm();
    if (!(rho > 1e-9)) return kNaN;
    const double d = CastRay(scene, q / rho);
    if (!(d <= max_range_m)) return kNaN;
    if (out) *out = *p;
    return rho - d;
  }
};

}  // namespace

std::vector<Segment2> RoomInProfileFrame(const RoomWorld& w, const Eigen::Vector3d& pose) {
  const Eigen::Vector2d o(pose.x(), pose.y());
  const Eigen::Vector2d forward(std::cos(pose.z()), std::sin(pose.z()));
  const Eigen::Vector2d right(std::sin(pose.z()), -std::cos(pose.z()));
  auto to = [&](const Eigen::Vector2d& p) {
    return Eigen::Vector2d((p - o).dot(right), (p - o).dot(forward));
  };
  std::vector<Segment2> out;
  out.reserve(w.walls.size());
  for (const Segment2& s : w.walls) out.push_back({to(s.a), to(s.b)});
  return out;
}

std::vector<StripeColumnTruth> TrueStripe(const std::vector<Segment2>& scene,
                                          const structured_light::Triangulator& tri,
                                          double max_range_m) {
  const auto& k = tri.camera().intrinsics();
  if (!k.HasImageSize()) throw std::invalid_argument("TrueStripe: the camera has no image size");
  const Residual f{scene, tri, max_range_m};
  std::vector<StripeColumnTruth> out(static_cast<size_t>(k.width));
  std::vector<double> grid(static_cast<size_t>(k.height));
  for (int u = 0; u < k.width; ++u) {
    for (int v = 0; v < k.height; ++v) grid[v] = f(u, v);
    int roots = 0;
    for (int v = 0; v + 1 < k.height; ++v) {
      double lo = v, hi = v + 1, flo = grid[v], fhi = grid[v + 1];
      if (!std::isfinite(flo) || !std::isfinite(fhi)) continue;
      if (flo == 0 && v > 0 && grid[v - 1] == 0) continue;
      if ((flo > 0) == (fhi > 0) && flo != 0) continue;
      for (int it = 0; it < 24 && flo != 0; ++it) {  // 2^-24 px
        const double mid = 0.5 * (lo + hi);
        const double fm = f(u, mid);
        if (!std::isfinite(fm)) break;
        if ((fm > 0) == (flo > 0)) {
          lo = mid;
          flo = fm;
        } else {
          hi = mid;
        }
      }
      const double root = flo == 0 ? lo : 0.5 * (lo + hi);
      structured_light::StripePoint p;
      const double fr = f(u, root, &p);
      // A depth jump flips the sign too; its residual stays the size of the jump.
      if (!std::isfinite(fr) || std::abs(fr) > 1e-5) continue;
      StripeColumnTruth& t = out[u];
      if (++roots == 1) {
        t.stripe = true;
        t.v_px = root;
        t.camera = p.camera;
        t.x_m = p.profile.x();
        t.z_m = p.profile.z();
        t.resolution_m = p.resolution_m;
      } else {
        t.multiple = true;
        t.stripe = false;
        t.v_px = std::min(t.v_px, root);
        t.reflection_v_px = root;  // the second root, rendered as a second stripe
      }
    }
  }
  return out;
}

bool StripeRenderOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (!(amplitude > 0 && amplitude <= 255)) return fail("amplitude must be in (0, 255]");
  if (!(stripe_sigma_px > 0 && stripe_sigma_px < 100)) return fail("stripe_sigma_px: (0, 100)");
  if (!(noise_sigma >= 0 && noise_sigma < 255)) return fail("noise_sigma must be in [0, 255)");
  if (!(blur_sigma_px >= 0 && blur_sigma_px < 50)) return fail("blur_sigma_px must be in [0, 50)");
  if (!(ambient >= 0 && ambient <= 255) || !std::isfinite(ambient_gradient))
    return fail("ambient must be in [0, 255] and ambient_gradient finite");
  if (!(reflection_fraction >= 0 && reflection_fraction <= 1))
    return fail("reflection fraction must be in [0, 1]");
  if (!(reflection_amplitude_min >= 0 && reflection_amplitude_min <= reflection_amplitude_max))
    return fail("reflection amplitudes: 0 <= min <= max");
  if (!(reflection_width_min > 0 && reflection_width_min <= reflection_width_max))
    return fail("reflection widths: 0 < min <= max");
  if (!(reflection_distance_min_px >= 0 &&
        reflection_distance_min_px <= reflection_distance_max_px))
    return fail("reflection distances: 0 <= min <= max");
  return true;
}

double PixelIntegratedGaussian(double v, double c, double s, double amplitude) {
  const double k = 1 / (s * std::sqrt(2.0));
  return amplitude * s * std::sqrt(M_PI / 2) *
         (std::erf((v + 0.5 - c) * k) - std::erf((v - 0.5 - c) * k));
}

std::vector<uint8_t> RenderStripeImage(std::vector<StripeColumnTruth>* columns, int height,
                                       const StripeRenderOptions& o, uint64_t seed) {
  std::string error;
  if (!o.IsValid(&error)) throw std::invalid_argument("RenderStripeImage: " + error);
  const int w = static_cast<int>(columns->size()), h = height;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  std::vector<double> im(static_cast<size_t>(w) * h);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
      im[static_cast<size_t>(v) * w + u] = o.ambient + o.ambient_gradient * v / std::max(1, h - 1);
  auto add = [&](int u, double c, double s, double a) {
    const int lo = std::max(0, static_cast<int>(std::floor(c - 6 * s - 1)));
    const int hi = std::min(h - 1, static_cast<int>(std::ceil(c + 6 * s + 1)));
    for (int v = lo; v <= hi; ++v)
      im[static_cast<size_t>(v) * w + u] += PixelIntegratedGaussian(v, c, s, a);
  };
  const double s = o.stripe_sigma_px;
  for (int u = 0; u < w; ++u) {
    StripeColumnTruth& t = (*columns)[u];
    // Five draws per column whatever happens, so that one column's outcome leaves the others'.
    const bool has = U(rng) < o.reflection_fraction;
    const double side = U(rng) < 0.5 ? -1 : 1;
    const double amp = o.reflection_amplitude_min +
                       (o.reflection_amplitude_max - o.reflection_amplitude_min) * U(rng);
    const double wid =
        o.reflection_width_min + (o.reflection_width_max - o.reflection_width_min) * U(rng);
    const double dist = o.reflection_distance_min_px +
                        (o.reflection_distance_max_px - o.reflection_distance_min_px) * U(rng);
    if (t.multiple) {
      add(u, t.v_px, s, o.amplitude);
      add(u, t.reflection_v_px, s, o.amplitude);
      t.reflection_v_px = 0;
      continue;
    }
    t.reflection = false;
    if (!t.stripe) continue;
    add(u, t.v_px, s, o.amplitude);
    if (!has) continue;
    double c = t.v_px + side * dist;
    if (c < 0 || c > h - 1) c = t.v_px - side * dist;
    if (c < 0 || c > h - 1) continue;
    t.reflection = true;
    t.reflection_v_px = c;
    t.reflection_amplitude = amp * o.amplitude;
    t.reflection_sigma_px = wid * s;
    add(u, c, t.reflection_sigma_px, t.reflection_amplitude);
  }
  if (o.blur_sigma_px > 0) {
    const int r = static_cast<int>(std::ceil(4 * o.blur_sigma_px));
    std::vector<double> k(2 * r + 1);
    double sum = 0;
    for (int i = -r; i <= r; ++i)
      sum += k[i + r] = std::exp(-0.5 * i * i / (o.blur_sigma_px * o.blur_sigma_px));
    for (double& x : k) x /= sum;
    std::vector<double> tmp(im.size());
    for (int v = 0; v < h; ++v)  // along rows
      for (int u = 0; u < w; ++u) {
        double a = 0;
        for (int i = -r; i <= r; ++i)
          a += k[i + r] * im[static_cast<size_t>(v) * w + std::clamp(u + i, 0, w - 1)];
        tmp[static_cast<size_t>(v) * w + u] = a;
      }
    for (int v = 0; v < h; ++v)  // along columns
      for (int u = 0; u < w; ++u) {
        double a = 0;
        for (int i = -r; i <= r; ++i)
          a += k[i + r] * tmp[static_cast<size_t>(std::clamp(v + i, 0, h - 1)) * w + u];
        im[static_cast<size_t>(v) * w + u] = a;
      }
  }
  std::normal_distribution<double> noise(0, 1);
  std::vector<uint8_t> out(im.size());
  for (size_t i = 0; i < im.size(); ++i)
    out[i] =
        static_cast<uint8_t>(std::clamp(std::lround(im[i] + o.noise_sigma * noise(rng)), 0L, 255L));
  return out;
}

}  // namespace civnav::sim
