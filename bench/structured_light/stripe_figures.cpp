// Writes the figures of docs/stripe.md and prints their tables:
//   civnav_stripe_figures OUT_DIR
// fig3_resolution.png: the range resolution r along the centre image column against the range
// z_p, for the geometry stated below (the paper's Figure 3 in kind).
#include <cmath>
#include <cstdio>
#include <string>

#include "civnav/plot/plot.h"
#include "civnav/structured_light/triangulate.h"

using namespace civnav::structured_light;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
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
  ax.log_y = true;
  std::printf("| alpha (deg) | z_p = 0.5 m | 1 m | 2 m | 4 m | 8 m |\n|---|---|---|---|---|---|\n");
  for (double alpha_deg : {10.0, 20.0, 30.0}) {
    const Triangulator t(Camera(k), LaserPlane::Paper(alpha_deg * M_PI / 180, 0.1));
    civnav::plot::Series s;
    s.label = "alpha = " + std::to_string(static_cast<int>(alpha_deg)) + " deg";
    for (double v = 0; v <= 479; v += 0.25) {
      const auto p = t.Triangulate({319.5, v});
      if (!p || p->profile.z() > 10 || p->profile.z() < 0.1) continue;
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
  std::printf("wrote %s/fig3_resolution.png\n", out.c_str());
  return 0;
}
