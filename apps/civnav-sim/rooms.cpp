// civnav-sim, rooms stream: seeded synthetic rooms seen by a structured-light or a lidar model
// (civnav/sim/rooms_sim.h) ->
//   CIVNAV_RANGE_PROFILES  range_profile_t, one per sensor pose: the points with a return, in
//                          column order (column = image column or beam index, columns = all of
//                          them), x_m z_m in the profile frame, resolution_m r(k) (lidar: the
//                          quantum), quality 1; X_m Y_m Z_m = (x_m, 0, z_m)
//   GT_CORNERS             corner_list_t at the profile's utime: the visible true corners, no
//                          segments, segment indices -1, covariance 0, a hidden arm's angle 0
//                          with its WILDCARD_* flag
//   GT_CORNERS_AMBIGUOUS   corner_list_t, the same form: borderline corners (a grazing or short
//                          arm, a small jump; sim::VisibleCorners) that civnav-eval neither
//                          requires nor counts as false when detected
// Keys ([scenario] stream = rooms; the rest optional, defaults of rooms_sim.h):
//   [scenario] seed, rooms, profiles_per_room, start_utime, rate_hz, name
//   [sensor]   model = structured_light | lidar, min_range_m, max_range_m;
//              structured light: columns, focal_px, baseline_m, stripe_sigma_px;
//              lidar: beams, fov_deg, a_m, b, quantisation_m
//   [rooms]    min_size_m, max_size_m, notch_fraction_max, doorways, doorway_width_m,
//              corridor_m, boxes_min, boxes_max, box_min_m, box_max_m, clearance_m
//   [truth]    min_arm_m, min_incidence_deg, min_jump_m
#include "rooms.h"

#include <cmath>

#include <civnav/corner_list_t.hpp>
#include <civnav/range_profile_t.hpp>
#include "civnav/sim/rooms_sim.h"

namespace civnav::simapp {

namespace {

using civnav::Bounds;

class RoomsSimNode : public runtime::Node {
 public:
  explicit RoomsSimNode(const Config& c) {
    sim::RoomsScenario& s = s_;
    s.seed = static_cast<uint64_t>(c.GetIntOr("scenario", "seed", 1, 0, 0xffffffff));
    s.rooms = static_cast<int>(c.GetIntOr("scenario", "rooms", s.rooms, 1, 100000));
    s.profiles_per_room = static_cast<int>(
        c.GetIntOr("scenario", "profiles_per_room", s.profiles_per_room, 1, 100000));
    start_utime_ = c.GetIntOr("scenario", "start_utime", start_utime_, 0);
    rate_hz_ = c.GetDoubleOr("scenario", "rate_hz", rate_hz_, Bounds::Open(0, 1e6));
    source_ = "civnav-sim:rooms:" + c.GetStringOr("scenario", "name", "rooms");
    auto& m = s.sensor;
    const bool sl = c.GetChoiceOr("sensor", "model", "structured_light",
                                  {"structured_light", "lidar"}) == "structured_light";
    m.kind = sl ? sim::SensorModel::Kind::kStructuredLight : sim::SensorModel::Kind::kLidar;
    if (sl) {
      m.columns = static_cast<int>(c.GetIntOr("sensor", "columns", m.columns, 16, 100000));
      m.focal_px = c.GetDouble("sensor", "focal_px", Bounds::Positive());
      m.baseline_m = c.GetDouble("sensor", "baseline_m", Bounds::Positive());
      m.stripe_sigma_px = c.GetDouble("sensor", "stripe_sigma_px", Bounds::NonNegative());
    } else {
      m.beams = static_cast<int>(c.GetIntOr("sensor", "beams", m.beams, 16, 100000));
      m.fov_rad = c.GetDouble("sensor", "fov_deg", Bounds{0, 360, true, false}) * M_PI / 180;
      m.a_m = c.GetDouble("sensor", "a_m", Bounds::NonNegative());
      m.b = c.GetDouble("sensor", "b", Bounds::NonNegative());
      m.quantisation_m = c.GetDouble("sensor", "quantisation_m", Bounds::NonNegative());
    }
    m.min_range_m = c.GetDoubleOr("sensor", "min_range_m", m.min_range_m, Bounds::NonNegative());
    m.max_range_m = c.GetDouble("sensor", "max_range_m", Bounds::Positive());
    auto& r = s.room;
    r.min_size_m = c.GetDoubleOr("rooms", "min_size_m", r.min_size_m, Bounds::Positive());
    r.max_size_m = c.GetDoubleOr("rooms", "max_size_m", r.max_size_m, Bounds::Positive());
    r.notch_fraction_max =
        c.GetDoubleOr("rooms", "notch_fraction_max", r.notch_fraction_max, Bounds::Positive());
    r.doorways = static_cast<int>(c.GetIntOr("rooms", "doorways", r.doorways, 0, 4));
    r.doorway_width_m =
        c.GetDoubleOr("rooms", "doorway_width_m", r.doorway_width_m, Bounds::Positive());
    r.corridor_m = c.GetDoubleOr("rooms", "corridor_m", r.corridor_m, Bounds::Positive());
    r.boxes_min = static_cast<int>(c.GetIntOr("rooms", "boxes_min", r.boxes_min, 0, 20));
    r.boxes_max = static_cast<int>(c.GetIntOr("rooms", "boxes_max", r.boxes_max, 0, 20));
    r.box_min_m = c.GetDoubleOr("rooms", "box_min_m", r.box_min_m, Bounds::Positive());
    r.box_max_m = c.GetDoubleOr("rooms", "box_max_m", r.box_max_m, Bounds::Positive());
    s.clearance_m = c.GetDoubleOr("rooms", "clearance_m", s.clearance_m, Bounds::Positive());
    auto& t = s.truth;
    t.min_arm_m = c.GetDoubleOr("truth", "min_arm_m", t.min_arm_m, Bounds::Positive());
    t.min_incidence_rad = c.GetDoubleOr("truth", "min_incidence_deg",
                                        t.min_incidence_rad * 180 / M_PI, Bounds::Between(0, 89)) *
                          M_PI / 180;
    t.min_jump_m = c.GetDoubleOr("truth", "min_jump_m", t.min_jump_m, Bounds::Positive());
    std::string error;
    if (!s.IsValid(&error)) c.Fail("scenario", "", error);
  }

  void Start(runtime::Context& ctx) override {
    const auto profiles = sim::SimulateRooms(s_);
    const bool sl = s_.sensor.kind == sim::SensorModel::Kind::kStructuredLight;
    for (size_t i = 0; i < profiles.size(); ++i) {
      const sim::RoomsProfile& p = profiles[i];
      const int64_t utime =
          start_utime_ +
          static_cast<int64_t>(std::llround(1e6 * static_cast<double>(i) / rate_hz_));
      range_profile_t m{};
      m.utime = utime;
      m.source = source_;
      m.columns = sl ? s_.sensor.columns : s_.sensor.beams;
      for (const sim::SimPoint& q : p.points) {
        if (!q.valid) continue;
        range_point_t r{};
        r.column = q.column;
        r.u_px = sl ? q.column : 0;
        r.X_m = q.x_m;
        r.Z_m = q.z_m;
        r.x_m = q.x_m;
        r.z_m = q.z_m;
        r.resolution_m = q.resolution_m;
        r.quality = 1;
        m.points.push_back(r);
      }
      m.n_points = static_cast<int32_t>(m.points.size());
      ctx.Publish(ctx.Channel("profiles"), m);
      ctx.Publish(ctx.Channel("truth_corners"), Truth(utime, ":truth", p.corners));
      ctx.Publish(ctx.Channel("truth_corners_ambiguous"), Truth(utime, ":ambiguous", p.ambiguous));
    }
  }

 private:
  corner_list_t Truth(int64_t utime, const std::string& suffix,
                      const std::vector<sim::TruthCorner>& corners) const {
    corner_list_t gt{};
    gt.utime = utime;
    gt.source = source_ + suffix;
    for (const sim::TruthCorner& t : corners) {
      corner_t k{};
      k.x_m = t.x_m;
      k.z_m = t.z_m;
      k.theta1_rad = t.wild1 ? 0 : t.theta1_rad;
      k.theta2_rad = t.wild2 ? 0 : t.theta2_rad;
      k.flags = static_cast<int8_t>((t.wild1 ? corner_t::WILDCARD_1 : 0) |
                                    (t.wild2 ? corner_t::WILDCARD_2 : 0));
      k.segment1 = k.segment2 = -1;
      gt.corners.push_back(k);
    }
    gt.n_corners = static_cast<int32_t>(gt.corners.size());
    return gt;
  }

  sim::RoomsScenario s_;
  int64_t start_utime_ = 1000000;
  double rate_hz_ = 10;
  std::string source_;
};

}  // namespace

std::unique_ptr<runtime::Node> MakeRoomsSimNode(const Config& c) {
  return std::make_unique<RoomsSimNode>(c);
}

}  // namespace civnav::simapp
