// Structured-light stripe images of a known scene with ground truth (docs/stripe.md,
// "Simulator"): a camera (civnav/structured_light/camera.h: K and Brown distortion) and a laser
// plane (laser.h) see a scene of walls, corners and boxes given in the laser plane's profile frame;
// each raw image column gets a pixel-integrated Gaussian stripe profile at the true sub-pixel row
// where that column meets the lit scene, plus ambient light, secondary reflections, blur and
// noise, all seeded. Knows nothing of LCM.
//
// The scene: 2D segments in the profile frame (x_p, z_p), extruded perpendicular to the laser
// plane (walls and box faces standing on it). The laser's emitter sits at the profile frame's
// origin (the foot of the perpendicular from the camera centre, e.g. straight above the camera),
// so a point of the plane is lit when it is the first hit from the origin in its direction; the
// camera's line of sight to it projects into the plane onto the same ray, so every lit point is
// also seen (no shadows).
//
// The true centre of column u is the raw row v where the pixel-column line (u, v) meets the
// plane at a lit point: a root of rho(u, v) - D(phi(u, v)), with rho the point's distance from
// the origin and D(phi) the first hit in its direction (found on a 1 px grid, refined by
// bisection to 1e-6 px, kept when the residual is continuous there, i.e. not a depth jump).
// A column with two roots (near a depth jump seen slanted) has both stripes rendered and no
// truth (`multiple`).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "civnav/sim/rooms_sim.h"
#include "civnav/structured_light/triangulate.h"

namespace civnav::sim {

struct StripeColumnTruth {
  bool stripe = false;    // a single lit point in this column (the truth below is set)
  bool multiple = false;  // two or more: rendered, no truth
  double v_px = 0;        // the true raw sub-pixel centre (row) of the stripe
  Eigen::Vector3d camera = Eigen::Vector3d::Zero();  // X_c, metres
  double x_m = 0, z_m = 0, resolution_m = 0;         // profile frame, r(k) (m per px)
  // The secondary reflection drawn for this column, if any (its own pixel-integrated Gaussian).
  bool reflection = false;
  double reflection_v_px = 0, reflection_amplitude = 0, reflection_sigma_px = 0;
};

/// The room's walls and box faces in the profile frame of a sensor at `pose` (x, y, heading in the
/// room frame; z_p along the heading, x_p to its right), as rooms_sim.h's profiles see them.
std::vector<Segment2> RoomInProfileFrame(const RoomWorld& w, const Eigen::Vector3d& pose);

/// The true stripe of every raw column: the roots described above. `max_range_m`: lit points
/// farther than this from the origin give no stripe (the laser fades). Needs the camera's image
/// size.
std::vector<StripeColumnTruth> TrueStripe(const std::vector<Segment2>& scene_profile_frame,
                                          const structured_light::Triangulator& tri,
                                          double max_range_m);

struct StripeRenderOptions {
  double amplitude = 204;       // peak of the continuous Gaussian above the ambient level, 0..255
  double stripe_sigma_px = 2;   // its sigma along the column, raw pixels
  double noise_sigma = 5.1;     // white Gaussian noise per pixel, intensity units
  double blur_sigma_px = 0;     // separable Gaussian blur of the noiseless image (0: none)
  double ambient = 20;          // ambient light at the top row
  double ambient_gradient = 0;  // added linearly from the top row (0) to the bottom row (this)
  // Secondary reflections: in `reflection_fraction` of the columns (each column independently),
  // amplitude U(amplitude_min, amplitude_max) x the true peak, sigma U(width_min, width_max) x
  // the stripe's, centre U(distance_min_px, distance_max_px) above or below the true one (either
  // side with probability 1/2; the other side when that one leaves the image).
  double reflection_fraction = 0.2;
  double reflection_amplitude_min = 0.3, reflection_amplitude_max = 1.2;
  double reflection_width_min = 1, reflection_width_max = 3;
  double reflection_distance_min_px = 10, reflection_distance_max_px = 100;
  bool IsValid(std::string* error) const;
};

/// The integral over the pixel [v - 1/2, v + 1/2] of A exp(-(t - c)^2 / (2 s^2)).
double PixelIntegratedGaussian(double v, double c, double s, double amplitude);

/// Draws each column's reflection (into `columns`) and renders the GRAY8 image, row-major,
/// width x height (`columns.size()` = width). Deterministic for a seed.
std::vector<uint8_t> RenderStripeImage(std::vector<StripeColumnTruth>* columns, int height,
                                       const StripeRenderOptions& o, uint64_t seed);

}  // namespace civnav::sim
