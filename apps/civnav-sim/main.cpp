// civnav-sim: a scenario INI -> an LCM log (or live LCM) of simulated sensor messages, with the
// ground truth on GT_* channels. Each message is written at its own utime, the scenario clock, so
// that a log replays at the scenario's pace; `--seed N` overrides [scenario] seed. This issue's
// stream: dual laser-vision modules (laser_spots_t on CIVNAV_SPOTS, true poses as displacement_t on
// GT_DISPLACEMENT, the true chain on GT_CHAIN).

#include "beacons.h"
#include "civnav/convert/displacement.h"
#include "civnav/convert/screen.h"
#include "civnav/displacement/config_io.h"
#include "civnav/runtime/program.h"
#include "civnav/screen/config_io.h"
#include "civnav/sim/displacement_sim.h"
#include "rooms.h"
#include "stripes.h"

namespace {

using civnav::Config;
using civnav::displacement::Vector6;

Vector6 Vec6(const Config& c, const std::string& section, const std::string& key,
             const std::vector<double>& fallback) {
  const auto v = c.GetDoublesOr(section, key, fallback, 6);
  Vector6 p;
  for (int i = 0; i < 6; ++i) p[i] = v[i];
  return p;
}

class SimNode : public civnav::runtime::Node {
 public:
  explicit SimNode(const Config& c) {
    // Kept with c, so that the provenance file shows the geometry simulated.
    const Config& estimator = c.LoadReferenced("scenario", "estimator_config");
    const std::string est = estimator.name();
    settings_ = civnav::displacement::LoadEstimatorSettings(estimator);

    civnav::sim::DisplacementScenario& s = scenario_;
    s.modules = settings_.modules;
    s.duration_s = c.GetDouble("scenario", "duration_s", civnav::Bounds::Positive());
    s.rate_hz = c.GetDouble("scenario", "rate_hz", civnav::Bounds::Open(0, 1e6));
    s.start_utime = c.GetIntOr("scenario", "start_utime", s.start_utime, 0);
    s.seed = static_cast<uint32_t>(c.GetIntOr("scenario", "seed", 1, 0, 0xffffffff));
    s.noise = c.GetChoiceOr("scenario", "noise", "uniform", {"uniform", "gaussian"}) == "uniform"
                  ? civnav::sim::DisplacementScenario::Noise::kUniform
                  : civnav::sim::DisplacementScenario::Noise::kGaussian;
    s.noise_m = c.GetDoubleOr("scenario", "noise_m", 0.001, civnav::Bounds::NonNegative());
    s.range_noise_m =
        c.GetDoubleOr("scenario", "range_noise_m", 0.001, civnav::Bounds::NonNegative());
    s.drop_probability =
        c.GetDoubleOr("scenario", "drop_probability", 0, civnav::Bounds{0, 1, false, true});
    split_ = c.GetBoolOr("scenario", "split_screens", false);
    images_ = c.GetChoiceOr("scenario", "output", "spots", {"spots", "images"}) == "images";
    if (images_) {
      // The screen cameras: their calibration from the estimator config, the rendering here.
      for (int i = 0; i < 2; ++i) {
        const char* section = i == 0 ? "camera_a" : "camera_b";
        cameras_[i] = civnav::screen::LoadCameraSettings(estimator, section);
        if (!cameras_[i])
          c.Fail("scenario", "output", std::string("images need [") + section + "] in " + est);
      }
      render_.width = static_cast<int>(c.GetIntOr("images", "width_px", 640, 16, 8192));
      render_.height = static_cast<int>(c.GetIntOr("images", "height_px", 480, 16, 8192));
      render_.spot_sigma_px =
          c.GetDoubleOr("images", "spot_sigma_px", 2.0, civnav::Bounds::Positive());
      render_.peak = c.GetDoubleOr("images", "peak", 200, civnav::Bounds::Between(1, 255));
      render_.background =
          c.GetDoubleOr("images", "background", 10, civnav::Bounds::Between(0, 254));
      render_.noise_sigma =
          c.GetDoubleOr("images", "noise_sigma", 2.0, civnav::Bounds::NonNegative());
    }
    split_offset_us_ = static_cast<int64_t>(
        1e6 * c.GetDoubleOr("scenario", "split_offset_s", 0.005, civnav::Bounds::NonNegative()));

    civnav::sim::ModuleMotion motion;
    motion.base = Vec6(c, "motion", "base", {0, 0, settings_.geometry.nominal_distance_m, 0, 0, 0});
    motion.amplitude = Vec6(c, "motion", "amplitude", {0, 0, 0, 0, 0, 0});
    motion.omega_rad_s = Vec6(c, "motion", "omega_rad_s", {0, 0, 0, 0, 0, 0});
    const double phase_step = c.GetDoubleOr("motion", "phase_step_rad", 0.0);
    // z along the beams: drift (settlement) and a thermal cycle, the same for every module.
    motion.z_drift_m_per_s = c.GetDoubleOr("motion", "z_drift_m_per_s", 0.0);
    motion.z_amplitude_m = c.GetDoubleOr("motion", "z_amplitude_m", 0.0);
    motion.z_period_s = c.GetDoubleOr("motion", "z_period_s", 0.0, civnav::Bounds::NonNegative());
    if (motion.z_amplitude_m != 0 && motion.z_period_s == 0)
      c.Fail("motion", "z_period_s", "must be > 0 when z_amplitude_m is not 0");
    // base z is for a module at [geometry] nominal_distance_m; a module with its own
    // ([module_<k>] nominal_distance_m) is shifted by the difference.
    for (int k = 0; k < s.modules; ++k) {
      civnav::sim::ModuleMotion mk = motion;
      mk.base[civnav::displacement::kZ] +=
          settings_.module_geometry[k].nominal_distance_m - settings_.geometry.nominal_distance_m;
      mk.phase_rad = Vector6::Constant(phase_step * k);
      s.motion.push_back(mk);
    }
    std::string error;
    if (!s.IsValid(&error)) c.Fail("scenario", "", error);
  }

  void Start(civnav::runtime::Context& ctx) override {
    namespace cv = civnav::convert;
    const auto frames = civnav::sim::SimulateDisplacement(settings_.module_geometry, scenario_);
    const civnav::displacement::Matrix6 zero = civnav::displacement::Matrix6::Zero();
    std::vector<Vector6> truth(static_cast<size_t>(scenario_.modules));
    std::vector<civnav::displacement::Matrix6> zeros(truth.size(), zero);
    size_t i = 0;
    while (i < frames.size()) {
      const int64_t utime = frames[i].utime;
      const size_t begin = i;
      for (; i < frames.size() && frames[i].utime == utime; ++i) {
        const auto& f = frames[i];
        truth[f.module] = f.truth;
        ctx.Publish(ctx.Channel("truth"),
                    cv::ToDisplacementMessage(f.utime, "truth", f.module, f.truth, zero));
        if (images_) {
          PublishImage(ctx, f, civnav::displacement::Screen::kA, f.utime, i);
          if (!split_) PublishImage(ctx, f, civnav::displacement::Screen::kB, f.utime, i);
        } else if (split_) {
          ctx.Publish(ctx.Channel("spots"), cv::ToSpotsMessage(f.utime, "sim_screen_a", f.module,
                                                               f.observation, cv::Screens::kOnlyA));
        } else {
          ctx.Publish(ctx.Channel("spots"), cv::ToSpotsMessage(f.utime, "sim", f.module,
                                                               f.observation, cv::Screens::kBoth));
        }
      }
      if (split_) {  // screen B's camera reports a little later, from another host
        for (size_t j = begin; j < i; ++j) {
          const auto& f = frames[j];
          if (images_) {
            PublishImage(ctx, f, civnav::displacement::Screen::kB, f.utime + split_offset_us_, j);
            continue;
          }
          ctx.Publish(ctx.Channel("spots"),
                      cv::ToSpotsMessage(f.utime + split_offset_us_, "sim_screen_b", f.module,
                                         f.observation, cv::Screens::kOnlyB));
        }
      }
      ctx.Publish(
          ctx.Channel("truth_chain"),
          cv::ToChainMessage(utime, "truth",
                             civnav::displacement::ComposeChain(truth, zeros, settings_.mounts)));
    }
  }

 private:
  // Renders what the camera behind `screen` sees of frame f (the spots of that screen) and
  // publishes it; each image has its own noise seed.
  void PublishImage(civnav::runtime::Context& ctx, const civnav::sim::SimFrame& f,
                    civnav::displacement::Screen screen, int64_t utime, size_t index) {
    const int cam = screen == civnav::displacement::Screen::kA ? 0 : 1;
    std::vector<Eigen::Vector2d> spots_m;
    for (const auto& s : f.observation.spots)
      if (s.screen == screen) spots_m.push_back(s.uv_m);
    civnav::screen::RenderOptions r = render_;
    r.seed = scenario_.seed * 7919u + static_cast<uint32_t>(2 * index + cam);
    ctx.Publish(ctx.Channel("images"),
                civnav::convert::ToImageMessage(
                    utime, cameras_[cam]->source, f.module, r.width, r.height,
                    civnav::screen::RenderSpots(spots_m, cameras_[cam]->homography, r)));
  }

  civnav::displacement::EstimatorSettings settings_;
  bool images_ = false;
  std::optional<civnav::screen::CameraSettings> cameras_[2];
  civnav::screen::RenderOptions render_;
  civnav::sim::DisplacementScenario scenario_;
  bool split_ = false;
  int64_t split_offset_us_ = 5000;
};

}  // namespace

int main(int argc, char** argv) {
  const civnav::runtime::ProgramSpec spec{
      "civnav-sim",
      "Simulates sensors with ground truth from a scenario INI and publishes the messages (e.g.\n"
      "into a log with --out 'file://sim.lcmlog?mode=w'). Dual laser-vision modules: the geometry\n"
      "comes from the estimator config named by [scenario] estimator_config; the true motion of\n"
      "every module is base + amplitude * sin(omega t + k * phase_step), and z also moves by\n"
      "z_drift_m_per_s * t + z_amplitude_m * sin(2 pi t / z_period_s) ([motion]). With\n"
      "[scenario] stream = beacons: a robot among ID'd beacons with degraded odometry, noisy\n"
      "ranges (scale, bias, NLOS, dropouts) and walkers with tags (config/beacons_*.ini).\n"
      "With [scenario] stream = rooms: seeded polygonal rooms with doorways and boxes seen by a\n"
      "structured-light or lidar model, with the true corners (config/rooms_*_scenario.ini).\n"
      "With [scenario] stream = stripes: GRAY8 line-laser stripe images of those rooms through a\n"
      "stated camera and laser plane, with reflections, noise and the true stripe centres and\n"
      "profile points (config/stripes_*_scenario.ini).",
      {{"spots", "CIVNAV_SPOTS", "out: laser_spots_t"},
       {"truth", "GT_DISPLACEMENT", "out: displacement_t, true module poses"},
       {"truth_chain", "GT_CHAIN", "out: chain_t, true station poses"},
       {"images", "CIVNAV_SCREEN_IMAGES",
        "out: image_t of the screen cameras ([scenario] output = images)"},
       {"odometry", "CIVNAV_ODOMETRY", "out: odometry_t ([scenario] stream = beacons)"},
       {"beacon_ranges", "CIVNAV_BEACON_RANGES", "out: beacon_ranges_t (robot and tags)"},
       {"truth_pose", "GT_POSE", "out: pose2d_t, the robot's true pose"},
       {"truth_beacons", "GT_BEACONS", "out: beacon_map_t, the true beacons"},
       {"truth_tags", "GT_TAG_POSES", "out: pose2d_t, the tags' true positions"},
       {"profiles", "CIVNAV_RANGE_PROFILES", "out: range_profile_t ([scenario] stream = rooms)"},
       {"truth_corners", "GT_CORNERS", "out: corner_list_t, the visible true corners"},
       {"truth_corners_ambiguous", "GT_CORNERS_AMBIGUOUS",
        "out: corner_list_t, borderline true corners (neither required nor false)"},
       {"stripe_images", "CIVNAV_STRIPE_IMAGES", "out: image_t ([scenario] stream = stripes)"},
       {"truth_stripes", "GT_STRIPE_CENTRES",
        "out: range_profile_t, the true stripe centre and profile point of each column"},
       {"truth_reflections", "GT_STRIPE_REFLECTIONS",
        "out: range_profile_t, the columns with a secondary reflection and its centre"}},
      false,
      {{"--seed", "N", "seed of the simulated noise, 0 .. 4294967295", "scenario", "seed"}}};
  return civnav::runtime::Main(
      argc, argv, spec,
      [](const Config& c,
         const civnav::runtime::Options&) -> std::unique_ptr<civnav::runtime::Node> {
        // [scenario] stream: displacement (the modules, the default) or beacons (beacons.cpp).
        const std::string stream = c.GetChoiceOr("scenario", "stream", "displacement",
                                                 {"displacement", "beacons", "rooms", "stripes"});
        if (stream == "beacons") return civnav::simapp::MakeBeaconSimNode(c);
        if (stream == "rooms") return civnav::simapp::MakeRoomsSimNode(c);
        if (stream == "stripes") return civnav::simapp::MakeStripesSimNode(c);
        return std::make_unique<SimNode>(c);
      });
}
