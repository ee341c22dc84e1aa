// Writes the figures of docs/stripe.md and prints their tables:
//   civnav_stripe_figures OUT_DIR
// fig3_resolution.png: the range resolution r along the centre image column against the range
// z_p, for the geometry stated below (the paper's Figure 3 in kind).
// Then, on images rendered as in tests/structured_light (640x480 grey, one Gaussian stripe per
// column at a known sub-pixel row, background 20, peak 204 = 80% of full scale, noise sigma 5.1 =
// 2% of full scale, seeded), the default fast detector's centre error against the Cramer-Rao
// bound, the share of reflection columns where it keeps the right region, and the agreement of
// the fast and the reference path in raw pixels.
// With KHERA_DIR (../shared/data/stripe/khera): the real images through ProfileBuilder with the
// transcribed calibration and plane, red-green colour, threshold 40, expected width 3 px:
// coverage and counts per image, khera_profiles.png (x_p, z_p of three images) and
// khera_img0040_stripe.png (the centres drawn on the image).
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include <algorithm>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "civnav/plot/plot.h"
#include "civnav/structured_light/camera_io.h"
#include "civnav/structured_light/detect.h"
#include "civnav/structured_light/profile.h"
#include "civnav/structured_light/triangulate.h"
#include "test_util.h"  // tests/structured_light: the renderer the tests use

using namespace civnav::structured_light;

namespace {

namespace t = civnav::structured_light::testing;
constexpr int kW = 640, kH = 480;
double TrueCentre(int u) { return 240 + 60 * std::sin(u / 90.0) + 0.013 * u; }

// The Cramer-Rao bound of the centre of A exp(-(v - c)^2 / (2 s^2)) sampled at integer rows in
// white noise of sigma n (amplitude and background unknown: decoupled from c by symmetry):
// sd(c) >= n / sqrt(sum_v (dI/dc)^2), averaged over the sub-pixel phase of c.
double CramerRao(double amplitude, double s, double n) {
  double sum_var = 0;
  const int phases = 100;
  for (int i = 0; i < phases; ++i) {
    const double c = 100 + (i + 0.5) / phases;
    double fisher = 0;
    for (int v = 50; v < 150; ++v) {
      const double d = v - c;
      const double g = amplitude * d / (s * s) * std::exp(-0.5 * d * d / (s * s));
      fisher += g * g;
    }
    sum_var += n * n / fisher;
  }
  return std::sqrt(sum_var / phases);
}

void DetectionTables(DetectorSettings::Continuity continuity) {
  const double amplitude = 204, noise = 5.1;
  std::printf(
      "| stripe sigma (px) | centroid RMS (px) | parabola RMS | gaussian RMS | CRB (px) | "
      "centroid / CRB | right region, reflection columns | fast vs reference RMS (px, "
      "same region) | other region |\n|---|---|---|---|---|---|---|---|---|\n");
  const Camera cam(t::DistortedCamera());
  for (double sigma : {1.0, 2.0, 3.0}) {
    DetectorSettings s;
    s.continuity = continuity;
    s.expected_width_px = 2.3548 * sigma;
    double rms[3];
    IntensityImage im;
    for (int m = 0; m < 3; ++m) {
      double sum2 = 0;
      int n = 0;
      for (unsigned seed = 1; seed <= 8; ++seed) {
        im = t::Render(
            kW, kH, 20,
            [&](int u) {
              return std::vector<t::Line>{{TrueCentre(u), sigma, amplitude}};
            },
            noise, seed);
        s.centre = static_cast<DetectorSettings::Centre>(m);
        const auto d = DetectStripe(im, s);
        for (int u = 0; u < kW; ++u)
          if (d.columns[u].found) {
            sum2 += std::pow(d.columns[u].row - TrueCentre(u), 2);
            ++n;
          }
      }
      rms[m] = std::sqrt(sum2 / n);
    }
    s.centre = DetectorSettings::Centre::kCentroid;
    // 8-bit rounding adds 1/12 of a level's variance to the noise.
    const double crb = CramerRao(amplitude, sigma, std::sqrt(noise * noise + 1.0 / 12));
    // Reflections: 20% of the columns, 30-120% of the peak, 1-3x the width, 10-100 px away.
    int with = 0, right = 0;
    for (unsigned seed = 1; seed <= 8; ++seed) {
      std::mt19937 rng(100 + seed);
      std::uniform_real_distribution<double> p(0, 1), amp(0.3, 1.2), wid(1, 3), dist(10, 100);
      std::vector<t::Line> refl(kW);
      std::vector<bool> has(kW);
      for (int u = 0; u < kW; ++u) {
        has[u] = p(rng) < 0.2;
        const double side = p(rng) < 0.5 ? -1 : 1;
        refl[u] = {TrueCentre(u) + side * dist(rng), sigma * wid(rng), amplitude * amp(rng)};
      }
      const IntensityImage ri = t::Render(
          kW, kH, 20,
          [&](int u) {
            std::vector<t::Line> l{{TrueCentre(u), sigma, amplitude}};
            if (has[u]) l.push_back(refl[u]);
            return l;
          },
          noise, seed);
      const auto d = DetectStripe(ri, s);
      for (int u = 0; u < kW; ++u)
        if (has[u]) {
          ++with;
          right += d.columns[u].found && std::abs(d.columns[u].row - TrueCentre(u)) < 2;
        }
    }
    // Two paths on the last plain image.
    const auto fast = DetectStripe(im, s);
    ReferenceSettings rs;
    rs.kernel_rows = 2 * static_cast<int>(std::round(sigma)) + 1;
    double sum2 = 0;
    int same = 0, other = 0;
    for (const ReferenceCentre& c : DetectReference(im, cam, rs)) {
      const int k = static_cast<int>(std::floor(c.raw.x()));
      if (k < 0 || k + 1 >= kW || !fast.columns[k].found || !fast.columns[k + 1].found) continue;
      const double a = c.raw.x() - k;
      const double dv = c.raw.y() - ((1 - a) * fast.columns[k].row + a * fast.columns[k + 1].row);
      if (std::abs(dv) < 2) {
        sum2 += dv * dv;
        ++same;
      } else {
        ++other;
      }
    }
    std::printf(
        "| %.0f | %.4f | %.4f | %.4f | %.4f | %.2f | %d / %d (%.1f%%) | %.3f (%d columns) | "
        "%d |\n",
        sigma, rms[0], rms[1], rms[2], crb, rms[0] / crb, right, with, 100.0 * right / with,
        std::sqrt(sum2 / same), same, other);
  }
}

void Khera(const std::string& dir, const std::string& out) {
  const std::string calib = dir + "/calib_transcribed.yaml";
  const CameraIntrinsics k = LoadCamera(calib);
  cv::FileStorage fs(calib, cv::FileStorage::READ);
  std::vector<double> abcd;
  fs["laser_plane_ABCD"] >> abcd;
  ProfileSettings ps;
  ps.detector.threshold = 40;
  ps.detector.expected_width_px = 3;
  ps.detector.colour = *LaserColour::Parse("red-green", nullptr);
  ps.max_range_m = 5;
  ProfileBuilder b(Camera(k), LaserPlane(Eigen::Vector4d(abcd[0], abcd[1], abcd[2], abcd[3])), ps);
  civnav::plot::Axes ax;
  ax.title = "Khera images: profiles on the laser plane (transcribed calibration)";
  ax.xlabel = "x_p (m)";
  ax.ylabel = "z_p (m)";
  ax.xlim = std::make_pair(-0.5, 0.5);
  ax.ylim = std::make_pair(0.0, 1.0);
  std::printf(
      "\n| image | points / columns | empty | gated | masked | rejected | median r (mm/px) "
      "| median z_p (m) |\n|---|---|---|---|---|---|---|---|\n");
  for (const char* name : {"img0002", "img0010", "img0020", "img0030", "img0040", "img0050",
                           "img0060", "img0070", "img0080", "img0086"}) {
    const cv::Mat im = cv::imread(dir + "/" + name + ".jpg", cv::IMREAD_COLOR);
    if (im.empty()) continue;
    const ImageView view{im.cols, im.rows, static_cast<int>(im.step), ImageView::Format::kBgr8,
                         im.data};
    Profile p;
    std::string error;
    if (!b.Build(view, &p, &error)) {
      std::printf("| %s | error: %s |\n", name, error.c_str());
      continue;
    }
    std::vector<double> r, z;
    civnav::plot::Series s;
    s.label = name;
    s.style = civnav::plot::Style::kPoints;
    s.marker_size = 1.5;
    for (const ProfilePoint& q : p.points) {
      r.push_back(1e3 * q.resolution_m);
      z.push_back(q.z_m);
      s.x.push_back(q.x_m);
      s.y.push_back(q.z_m);
    }
    auto median = [](std::vector<double> v) {
      if (v.empty()) return std::nan("");
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      return v[v.size() / 2];
    };
    std::printf("| %s | %zu / %lld | %lld | %lld | %lld | %lld | %.2f | %.3f |\n", name,
                p.points.size(), static_cast<long long>(p.columns), static_cast<long long>(p.empty),
                static_cast<long long>(p.gated), static_cast<long long>(p.masked),
                static_cast<long long>(p.rejected), median(r), median(z));
    const std::string n = name;
    if (n == "img0002" || n == "img0040" || n == "img0086") ax.series.push_back(s);
    if (n == "img0040") {
      cv::Mat draw = im.clone();
      for (const ProfilePoint& q : p.points)
        cv::circle(draw, cv::Point(q.column, static_cast<int>(std::lround(q.v_px))), 0,
                   cv::Scalar(255, 255, 0), -1);
      cv::imwrite(out + "/khera_img0040_stripe.png", draw);
    }
  }
  civnav::plot::SavePng(ax, out + "/khera_profiles.png");
  std::printf("wrote %s/khera_profiles.png, %s/khera_img0040_stripe.png\n", out.c_str(),
              out.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 && argc != 3) {
    std::fprintf(stderr, "usage: %s OUT_DIR [KHERA_DIR]\n", argv[0]);
    return 2;
  }
  const std::string out = argv[1];
  // A 640x480 camera (fx = fy = 500 px, centred, no distortion) and the paper's form of the laser
  // plane for three tilts alpha at P_Y = 0.1 m.
  CameraIntrinsics k;
  k.fx = k.fy = 500;
  k.cx = 319.5;
  k.cy = 239.5;
  k.width = 640;
  k.height = 480;
  civnav::plot::Axes ax;
  ax.title = "Range resolution along the centre column (P_Y = 0.1 m, fx = fy = 500 px)";
  ax.xlabel = "range z_p (m)";
  ax.ylabel = "r (mm per pixel)";
  std::printf("| alpha (deg) | z_p = 0.5 m | 1 m | 2 m | 4 m | 8 m |\n|---|---|---|---|---|---|\n");
  for (double alpha_deg : {10.0, 20.0, 30.0}) {
    const Triangulator t(Camera(k), LaserPlane::Paper(alpha_deg * M_PI / 180, 0.1));
    civnav::plot::Series s;
    s.label = "alpha = " + std::to_string(static_cast<int>(alpha_deg)) + " deg";
    for (double v = 0; v <= 479; v += 0.25) {
      const auto p = t.Triangulate({319.5, v});
      if (!p || p->profile.z() > 5 || p->profile.z() < 0.1) continue;
      s.x.push_back(p->profile.z());
      s.y.push_back(1e3 * p->resolution_m);
    }
    ax.series.push_back(s);
    std::printf("| %.0f |", alpha_deg);
    for (double z : {0.5, 1.0, 2.0, 4.0, 8.0}) {
      // The row whose point lies at range z: bisection on v (range grows with v here).
      double lo = 0, hi = 479;
      const auto range = [&](double v) {
        const auto p = t.Triangulate({319.5, v});
        return p ? p->profile.z() : 1e300;
      };
      if (range(lo) > z || range(hi) < z) {
        std::printf(" - |");
        continue;
      }
      for (int i = 0; i < 60; ++i) ((range(0.5 * (lo + hi)) < z) ? lo : hi) = 0.5 * (lo + hi);
      std::printf(" %.3g mm (v = %.1f) |", 1e3 * t.Triangulate({319.5, lo})->resolution_m, lo);
    }
    std::printf("\n");
  }
  civnav::plot::SavePng(ax, out + "/fig3_resolution.png");
  std::printf("wrote %s/fig3_resolution.png\n\n", out.c_str());
  std::printf("[detector] continuity = neighbours (the default)\n\n");
  DetectionTables(DetectorSettings::Continuity::kNeighbours);
  std::printf("\n[detector] continuity = path\n\n");
  DetectionTables(DetectorSettings::Continuity::kPath);
  if (argc == 3) Khera(argv[2], out);
  return 0;
}
