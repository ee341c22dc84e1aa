// civnav-sim, beacons stream: a robot among ID'd beacons (civnav/sim/beacons_sim.h) ->
//   CIVNAV_ODOMETRY       odometry_t: a zero increment at the true start pose, then the degraded
//                         increments (covariance zero) and the odometry pose composed from them
//   CIVNAV_BEACON_RANGES  beacon_ranges_t of the robot (tag_id -1) and of each walker's tag
//                         (tag_id 0, 1, ...), sigma_m = [ranges] sigma_m
//   GT_POSE               pose2d_t id -1: the robot's true pose at each odometry step
//   GT_BEACONS            beacon_map_t: the true beacons, once, at the start
//   GT_TAG_POSES          pose2d_t id = tag: each tag's true position at its ranging epochs
// every message at its own utime, in time order. Keys (all optional but [scenario] stream):
//   [scenario] stream = beacons, seed, duration_s, start_utime
//   [beacons]  count, first_id, z_m, area_x_m, area_y_m
//   [robot]    speed_m_s, lane_spacing_m, margin_m, odometry_rate_hz, turn_rate_rad_s (corners
//              on an arc of radius speed / turn rate, half turns on the spot; default 0.5 rad/s)
//   [odometry] heading_bias_rad_per_s, heading_bias_walk_rad_per_s_sqrt_s,
//              heading_noise_rad_per_sqrt_m, scale_noise  (civnav/sim/odometry_degrade.h)
//   [ranges]   rate_hz, one_beacon_per_epoch, max_range_m, sigma_m, scale, bias_m,
//              nlos_probability, nlos_max_excess_m, dropout_probability
//   [walkers]  count, speed_m_s, tag_rate_hz
#include "beacons.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include <civnav/beacon_map_t.hpp>
#include <civnav/beacon_ranges_t.hpp>
#include <civnav/odometry_t.hpp>
#include <civnav/pose2d_t.hpp>
#include "civnav/sim/beacons_sim.h"

namespace civnav::simapp {

namespace {

using civnav::Bounds;

class BeaconSimNode : public runtime::Node {
 public:
  explicit BeaconSimNode(const Config& c) {
    sim::BeaconScenario& s = s_;
    s.seed = static_cast<uint64_t>(c.GetIntOr("scenario", "seed", 1, 0, 0xffffffff));
    s.duration_s = c.GetDoubleOr("scenario", "duration_s", s.duration_s, Bounds::Positive());
    s.start_utime = c.GetIntOr("scenario", "start_utime", s.start_utime, 0);
    s.beacon_count = static_cast<int>(c.GetIntOr("beacons", "count", s.beacon_count, 1, 1000000));
    s.first_beacon_id =
        static_cast<int32_t>(c.GetIntOr("beacons", "first_id", s.first_beacon_id, 0, 1 << 30));
    s.beacon_z_m = c.GetDoubleOr("beacons", "z_m", s.beacon_z_m);
    s.area_x_m = c.GetDoubleOr("beacons", "area_x_m", s.area_x_m, Bounds::Positive());
    s.area_y_m = c.GetDoubleOr("beacons", "area_y_m", s.area_y_m, Bounds::Positive());
    s.speed_m_s = c.GetDoubleOr("robot", "speed_m_s", s.speed_m_s, Bounds::Positive());
    s.lane_spacing_m =
        c.GetDoubleOr("robot", "lane_spacing_m", s.lane_spacing_m, Bounds::Positive());
    s.margin_m = c.GetDoubleOr("robot", "margin_m", s.margin_m, Bounds::NonNegative());
    s.odometry_rate_hz =
        c.GetDoubleOr("robot", "odometry_rate_hz", s.odometry_rate_hz, Bounds::Open(0, 1e4));
    s.turn_rate_rad_s =
        c.GetDoubleOr("robot", "turn_rate_rad_s", s.turn_rate_rad_s, Bounds::Open(0, 100));
    auto& o = s.odometry;
    o.seed = s.seed + 1;
    o.heading_bias_rad_per_s = c.GetDoubleOr("odometry", "heading_bias_rad_per_s",
                                             o.heading_bias_rad_per_s, Bounds::NonNegative());
    o.heading_bias_walk_rad_per_s_sqrt_s =
        c.GetDoubleOr("odometry", "heading_bias_walk_rad_per_s_sqrt_s",
                      o.heading_bias_walk_rad_per_s_sqrt_s, Bounds::NonNegative());
    o.heading_noise_rad_per_sqrt_m =
        c.GetDoubleOr("odometry", "heading_noise_rad_per_sqrt_m", o.heading_noise_rad_per_sqrt_m,
                      Bounds::NonNegative());
    o.scale_noise = c.GetDoubleOr("odometry", "scale_noise", o.scale_noise, Bounds::NonNegative());
    s.range_rate_hz = c.GetDoubleOr("ranges", "rate_hz", s.range_rate_hz, Bounds::Open(0, 1e4));
    s.one_beacon_per_epoch = c.GetBoolOr("ranges", "one_beacon_per_epoch", s.one_beacon_per_epoch);
    s.max_range_m = c.GetDoubleOr("ranges", "max_range_m", s.max_range_m, Bounds::Positive());
    s.range_sigma_m = c.GetDoubleOr("ranges", "sigma_m", s.range_sigma_m, Bounds::NonNegative());
    s.range_scale = c.GetDoubleOr("ranges", "scale", s.range_scale, Bounds::Positive());
    s.range_bias_m = c.GetDoubleOr("ranges", "bias_m", s.range_bias_m);
    s.nlos_probability =
        c.GetDoubleOr("ranges", "nlos_probability", s.nlos_probability, Bounds::Between(0, 1));
    s.nlos_max_excess_m =
        c.GetDoubleOr("ranges", "nlos_max_excess_m", s.nlos_max_excess_m, Bounds::Positive());
    s.dropout_probability = c.GetDoubleOr("ranges", "dropout_probability", s.dropout_probability,
                                          Bounds::Between(0, 1));
    s.walkers = static_cast<int>(c.GetIntOr("walkers", "count", s.walkers, 0, 10000));
    s.walker_speed_m_s =
        c.GetDoubleOr("walkers", "speed_m_s", s.walker_speed_m_s, Bounds::Positive());
    s.tag_rate_hz = c.GetDoubleOr("walkers", "tag_rate_hz", s.tag_rate_hz, Bounds::Open(0, 1e4));
    std::string error;
    if (!s.IsValid(&error)) c.Fail("scenario", "", error);
  }

  void Start(runtime::Context& ctx) override {
    const sim::BeaconSimulation sim = sim::SimulateBeacons(s_);
    struct Event {
      int64_t utime;
      std::function<void()> publish;
    };
    std::vector<Event> events;
    const std::string source = "civnav-sim:beacons";
    auto pose_msg = [&](const sim::SimPose& p, int32_t id) {
      pose2d_t m{};
      m.utime = p.utime;
      m.source = source;
      m.id = id;
      m.x_m = p.x_m;
      m.y_m = p.y_m;
      m.theta_rad = p.theta_rad;
      return m;
    };
    {
      beacon_map_t map{};
      map.utime = sim.start.utime;
      map.source = source;
      for (const auto& b : sim.beacons) {
        beacon_t bt{};
        bt.id = b.id;
        bt.x_m = b.x_m;
        bt.y_m = b.y_m;
        bt.z_m = b.z_m;
        map.beacons.push_back(bt);
      }
      map.n_beacons = static_cast<int32_t>(map.beacons.size());
      events.push_back(
          {map.utime, [&ctx, map] { ctx.Publish(ctx.Channel("truth_beacons"), map); }});
    }
    // Odometry: a zero increment at the true start, then the measured increments composed.
    double x = sim.start.x_m, y = sim.start.y_m, th = sim.start.theta_rad;
    auto odo = [&](int64_t utime, const sim::OdometryIncrement& d) {
      x += std::cos(th) * d.dx_m - std::sin(th) * d.dy_m;
      y += std::sin(th) * d.dx_m + std::cos(th) * d.dy_m;
      th = std::remainder(th + d.dtheta_rad, 2 * M_PI);
      odometry_t m{};
      m.utime = utime;
      m.source = source;
      m.dx_m = d.dx_m;
      m.dy_m = d.dy_m;
      m.dtheta_rad = d.dtheta_rad;
      m.x_m = x;
      m.y_m = y;
      m.theta_rad = th;
      events.push_back({utime, [&ctx, m] { ctx.Publish(ctx.Channel("odometry"), m); }});
    };
    odo(sim.start.utime, {});
    const pose2d_t start_truth = pose_msg(sim.start, -1);
    events.push_back({sim.start.utime, [&ctx, start_truth] {
                        ctx.Publish(ctx.Channel("truth_pose"), start_truth);
                      }});
    for (const auto& o : sim.odometry) {
      odo(o.utime, o.increment);
      const pose2d_t t = pose_msg(o.truth, -1);
      events.push_back({o.utime, [&ctx, t] { ctx.Publish(ctx.Channel("truth_pose"), t); }});
    }
    for (const auto& r : sim.ranges) {
      beacon_ranges_t m{};
      m.utime = r.utime;
      m.source = source;
      m.tag_id = r.tag_id;
      for (const auto& x : r.ranges) m.ranges.push_back({x.beacon_id, x.range_m, s_.range_sigma_m});
      m.n_ranges = static_cast<int16_t>(std::min<size_t>(m.ranges.size(), 32767));
      m.ranges.resize(static_cast<size_t>(m.n_ranges));
      events.push_back({r.utime, [&ctx, m] { ctx.Publish(ctx.Channel("beacon_ranges"), m); }});
    }
    for (size_t i = 0; i < sim.tag_truth.size(); ++i) {
      const pose2d_t t = pose_msg(sim.tag_truth[i], sim.tag_ids[i]);
      events.push_back({t.utime, [&ctx, t] { ctx.Publish(ctx.Channel("truth_tags"), t); }});
    }
    std::stable_sort(events.begin(), events.end(),
                     [](const Event& a, const Event& b) { return a.utime < b.utime; });
    for (const auto& e : events) e.publish();
  }

 private:
  sim::BeaconScenario s_;
};

}  // namespace

std::unique_ptr<runtime::Node> MakeBeaconSimNode(const Config& c) {
  return std::make_unique<BeaconSimNode>(c);
}

}  // namespace civnav::simapp
