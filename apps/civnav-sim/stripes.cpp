// civnav-sim, stripes stream: line-laser stripe images of seeded rooms (civnav/sim/stripes_sim.h)
// seen by a stated camera and laser plane ->
//   CIVNAV_STRIPE_IMAGES   image_t, GRAY8, one per sensor pose (stripe-to-scan's input)
//   GT_STRIPE_CENTRES      range_profile_t at the image's utime: one point per column with a single
//                          true stripe: column = u_px = the raw column, v_px the true raw sub-pixel
//                          centre, X_m Y_m Z_m the camera-frame point, x_m z_m the profile-frame
//                          point, resolution_m r(k); the rendering: peak_contrast = the stripe's
//                          amplitude, width_px = its FWHM (2.3548 sqrt(sigma^2 + blur^2)),
//                          quality = the noise sigma / 255 (what civnav-eval's Cramer-Rao bound
//                          needs); columns = the image width
//   GT_STRIPE_REFLECTIONS  range_profile_t at the same utime: one point per column carrying a
//                          secondary reflection: column, u_px, v_px its centre, peak_contrast its
//                          amplitude, width_px its FWHM; the rest 0, quality 1
// Keys ([scenario] stream = stripes; the rest optional unless marked):
//   [scenario]    seed, rooms, frames_per_room, start_utime, rate_hz, name, source
//   [camera]      file (required; OpenCV FileStorage YAML/XML, ROS camera_info or K_FILE,D_FILE,
//                 relative paths from this file's folder: stripe-to-scan's [camera] file)
//   [laser]       plane = A,B,C,D (required; stripe-to-scan's [laser] plane / --laser-plane)
//   [image]       width_px, height_px (when the camera file has no size), amplitude,
//                 stripe_sigma_px, noise_sigma, blur_sigma_px, ambient, ambient_gradient,
//                 max_range_m
//   [reflections] fraction, amplitude_min, amplitude_max, width_min, width_max, distance_min_px,
//                 distance_max_px
//   [rooms]       min_size_m, max_size_m, doorways, boxes_min, boxes_max, clearance_m
#include "stripes.h"

#include <cmath>
#include <filesystem>

#include <civnav/range_profile_t.hpp>
#include "civnav/convert/screen.h"
#include "civnav/convert/structured_light.h"
#include "civnav/sim/stripes_sim.h"
#include "civnav/structured_light/camera_io.h"

namespace civnav::simapp {

namespace {

using civnav::Bounds;
namespace sl = civnav::structured_light;

// [camera] file relative to the scenario's folder ("K_FILE,D_FILE": each side).
std::string CameraPath(const Config& c) {
  const std::string spec = c.GetString("camera", "file");
  const std::filesystem::path base = std::filesystem::path(c.name()).parent_path();
  auto resolve = [&](const std::string& f) {
    return std::filesystem::path(f).is_absolute() ? f : (base / f).string();
  };
  const auto comma = spec.find(',');
  if (comma == std::string::npos || std::filesystem::exists(resolve(spec))) return resolve(spec);
  return resolve(spec.substr(0, comma)) + "," + resolve(spec.substr(comma + 1));
}

sl::Triangulator LoadGeometry(const Config& c) {
  sl::CameraIntrinsics k;
  try {
    k = sl::LoadCamera(CameraPath(c));
  } catch (const std::exception& e) {
    c.Fail("camera", "file", e.what());
  }
  const int w =
      static_cast<int>(c.GetIntOr("image", "width_px", k.HasImageSize() ? k.width : 640, 16, 8192));
  const int h = static_cast<int>(
      c.GetIntOr("image", "height_px", k.HasImageSize() ? k.height : 480, 16, 8192));
  if (k.HasImageSize() && (k.width != w || k.height != h))
    c.Fail("image", "width_px",
           "the camera file says " + std::to_string(k.width) + "x" + std::to_string(k.height));
  k.width = w;
  k.height = h;
  Eigen::Vector4d abcd;
  std::string error;
  if (!sl::ParsePlane(c.GetString("laser", "plane"), &abcd, &error))
    c.Fail("laser", "plane", error);
  const auto plane = sl::LaserPlane::Create(abcd, &error);
  if (!plane) c.Fail("laser", "plane", error);
  try {
    return sl::Triangulator(sl::Camera(k), *plane);
  } catch (const std::exception& e) {
    c.Fail("camera", "file", e.what());
  }
  throw std::logic_error("unreachable");
}

class StripesSimNode : public runtime::Node {
 public:
  explicit StripesSimNode(const Config& c) : tri_(LoadGeometry(c)) {
    rooms_.seed = static_cast<uint64_t>(c.GetIntOr("scenario", "seed", 1, 0, 0xffffffff));
    rooms_.rooms = static_cast<int>(c.GetIntOr("scenario", "rooms", 2, 1, 100000));
    rooms_.profiles_per_room =
        static_cast<int>(c.GetIntOr("scenario", "frames_per_room", 5, 1, 100000));
    start_utime_ = c.GetIntOr("scenario", "start_utime", start_utime_, 0);
    rate_hz_ = c.GetDoubleOr("scenario", "rate_hz", rate_hz_, Bounds::Open(0, 1e6));
    name_ = "civnav-sim:stripes:" + c.GetStringOr("scenario", "name", "stripes");
    source_ = c.GetStringOr("scenario", "source", "sim_stripe_camera");
    sim::StripeRenderOptions& o = render_;
    o.amplitude = c.GetDoubleOr("image", "amplitude", o.amplitude, Bounds{0, 255, true, false});
    o.stripe_sigma_px =
        c.GetDoubleOr("image", "stripe_sigma_px", o.stripe_sigma_px, Bounds::Open(0, 100));
    o.noise_sigma =
        c.GetDoubleOr("image", "noise_sigma", o.noise_sigma, Bounds{0, 255, false, true});
    o.blur_sigma_px =
        c.GetDoubleOr("image", "blur_sigma_px", o.blur_sigma_px, Bounds{0, 50, false, true});
    o.ambient = c.GetDoubleOr("image", "ambient", o.ambient, Bounds::Between(0, 255));
    o.ambient_gradient =
        c.GetDoubleOr("image", "ambient_gradient", o.ambient_gradient, Bounds::Between(-255, 255));
    max_range_m_ = c.GetDoubleOr("image", "max_range_m", max_range_m_, Bounds::Positive());
    o.reflection_fraction =
        c.GetDoubleOr("reflections", "fraction", o.reflection_fraction, Bounds::Between(0, 1));
    o.reflection_amplitude_min = c.GetDoubleOr("reflections", "amplitude_min",
                                               o.reflection_amplitude_min, Bounds::NonNegative());
    o.reflection_amplitude_max = c.GetDoubleOr("reflections", "amplitude_max",
                                               o.reflection_amplitude_max, Bounds::NonNegative());
    o.reflection_width_min =
        c.GetDoubleOr("reflections", "width_min", o.reflection_width_min, Bounds::Positive());
    o.reflection_width_max =
        c.GetDoubleOr("reflections", "width_max", o.reflection_width_max, Bounds::Positive());
    o.reflection_distance_min_px = c.GetDoubleOr(
        "reflections", "distance_min_px", o.reflection_distance_min_px, Bounds::NonNegative());
    o.reflection_distance_max_px = c.GetDoubleOr(
        "reflections", "distance_max_px", o.reflection_distance_max_px, Bounds::NonNegative());
    std::string error;
    if (!o.IsValid(&error)) c.Fail("reflections", "", error);
    auto& r = rooms_.room;
    r.min_size_m = c.GetDoubleOr("rooms", "min_size_m", r.min_size_m, Bounds::Positive());
    r.max_size_m = c.GetDoubleOr("rooms", "max_size_m", r.max_size_m, Bounds::Positive());
    r.doorways = static_cast<int>(c.GetIntOr("rooms", "doorways", r.doorways, 0, 4));
    r.boxes_min = static_cast<int>(c.GetIntOr("rooms", "boxes_min", r.boxes_min, 0, 20));
    r.boxes_max = static_cast<int>(c.GetIntOr("rooms", "boxes_max", r.boxes_max, 0, 20));
    rooms_.clearance_m =
        c.GetDoubleOr("rooms", "clearance_m", rooms_.clearance_m, Bounds::Positive());
    if (!rooms_.IsValid(&error)) c.Fail("rooms", "", error);
  }

  void Start(runtime::Context& ctx) override {
    // The rooms stream's rooms and sensor poses; its own profiles are not used.
    const auto poses = sim::SimulateRooms(rooms_);
    const auto& k = tri_.camera().intrinsics();
    int room = -1;
    sim::RoomWorld world;
    for (size_t i = 0; i < poses.size(); ++i) {
      if (poses[i].room != room) {
        room = poses[i].room;
        world = sim::MakeRoom(rooms_.room, rooms_.seed, room);
      }
      auto truth =
          sim::TrueStripe(sim::RoomInProfileFrame(world, poses[i].pose), tri_, max_range_m_);
      auto pixels = sim::RenderStripeImage(&truth, k.height, render_,
                                           rooms_.seed * 0x9E3779B97F4A7C15ull + i);
      const int64_t utime =
          start_utime_ +
          static_cast<int64_t>(std::llround(1e6 * static_cast<double>(i) / rate_hz_));
      ctx.Publish(
          ctx.Channel("stripe_images"),
          convert::ToImageMessage(utime, source_, -1, k.width, k.height, std::move(pixels)));
      ctx.Publish(ctx.Channel("truth_stripes"), Centres(utime, truth));
      ctx.Publish(ctx.Channel("truth_reflections"), Reflections(utime, truth));
    }
  }

 private:
  // The truth as a profile message (convert::ToRangeProfileMessage); `quality` then carries the
  // noise sigma / 255 for the centres, 1 for the reflections.
  range_profile_t Centres(int64_t utime, const std::vector<sim::StripeColumnTruth>& truth) const {
    sl::Profile p;
    p.columns = static_cast<int64_t>(truth.size());
    const double fwhm =
        2.3548200450309493 * std::hypot(render_.stripe_sigma_px, render_.blur_sigma_px);
    for (size_t u = 0; u < truth.size(); ++u) {
      const sim::StripeColumnTruth& t = truth[u];
      if (t.stripe)
        p.points.push_back({static_cast<int>(u), static_cast<double>(u), t.v_px, t.camera, t.x_m,
                            t.z_m, t.resolution_m, render_.amplitude, fwhm, 0});
    }
    range_profile_t m = convert::ToRangeProfileMessage(utime, name_ + ":centres", "", p);
    for (range_point_t& q : m.points) q.quality = static_cast<float>(render_.noise_sigma / 255);
    return m;
  }

  range_profile_t Reflections(int64_t utime,
                              const std::vector<sim::StripeColumnTruth>& truth) const {
    sl::Profile p;
    p.columns = static_cast<int64_t>(truth.size());
    for (size_t u = 0; u < truth.size(); ++u) {
      const sim::StripeColumnTruth& t = truth[u];
      if (t.reflection)
        p.points.push_back({static_cast<int>(u), static_cast<double>(u), t.reflection_v_px,
                            Eigen::Vector3d::Zero(), 0, 0, 0, t.reflection_amplitude,
                            2.3548200450309493 * t.reflection_sigma_px, 0});
    }
    range_profile_t m = convert::ToRangeProfileMessage(utime, name_ + ":reflections", "", p);
    for (range_point_t& q : m.points) q.quality = 1;
    return m;
  }

  sl::Triangulator tri_;
  sim::RoomsScenario rooms_;
  sim::StripeRenderOptions render_;
  double max_range_m_ = 8;
  int64_t start_utime_ = 1000000;
  double rate_hz_ = 10;
  std::string name_, source_;
};

}  // namespace

std::unique_ptr<runtime::Node> MakeStripesSimNode(const Config& c) {
  return std::make_unique<StripesSimNode>(c);
}

}  // namespace civnav::simapp
