#include "civnav/sim/rooms_sim.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <utility>

namespace civnav::sim {

namespace {

using V2 = Eigen::Vector2d;

double Cross(const V2& a, const V2& b) { return a.x() * b.y() - a.y() * b.x(); }

bool InsidePolygon(const std::vector<V2>& poly, const V2& p) {
  bool in = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const V2& a = poly[i];
    const V2& b = poly[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x())
      in = !in;
  }
  return in;
}

double DistanceToSegment(const Segment2& s, const V2& p) {
  const V2 e = s.b - s.a;
  const double t = std::clamp((p - s.a).dot(e) / e.squaredNorm(), 0.0, 1.0);
  return (s.a + t * e - p).norm();
}

double DistanceToWalls(const std::vector<Segment2>& walls, const V2& p) {
  double d = std::numeric_limits<double>::infinity();
  for (const Segment2& s : walls) d = std::min(d, DistanceToSegment(s, p));
  return d;
}

// Adds the closed polygon's edges and its vertices (each with its two edge directions).
void AddPolygon(const std::vector<V2>& poly, RoomWorld* w) {
  const size_t n = poly.size();
  for (size_t i = 0; i < n; ++i) {
    const V2& p = poly[i];
    const V2& next = poly[(i + 1) % n];
    const V2& prev = poly[(i + n - 1) % n];
    w->walls.push_back({p, next});
    w->vertices.push_back({p, (next - p).normalized(), (prev - p).normalized(), false});
  }
}

// The sensor frame: x_p to the right of the heading, z_p along it.
struct Frame {
  V2 origin, forward, right;
  explicit Frame(const Eigen::Vector3d& pose)
      : origin(pose.x(), pose.y()),
        forward(std::cos(pose.z()), std::sin(pose.z())),
        right(std::sin(pose.z()), -std::cos(pose.z())) {}
  V2 Point(const V2& q) const { return Dir(q - origin); }
  V2 Dir(const V2& d) const { return {d.dot(right), d.dot(forward)}; }
};

std::vector<Segment2> InSensorFrame(const RoomWorld& w, const Frame& f) {
  std::vector<Segment2> out;
  out.reserve(w.walls.size());
  for (const Segment2& s : w.walls) out.push_back({f.Point(s.a), f.Point(s.b)});
  return out;
}

// The (fractional) column of a direction in the profile frame; NaN outside the model's reach.
double ColumnOf(const SensorModel& s, const V2& d) {
  if (s.kind == SensorModel::Kind::kStructuredLight) {
    if (d.y() <= 1e-9) return std::numeric_limits<double>::quiet_NaN();
    return 0.5 * (s.columns - 1) + s.focal_px * d.x() / d.y();
  }
  const double a = std::atan2(-d.x(), d.y());
  return (a + s.fov_rad / 2) / s.fov_rad * (s.beams - 1);
}

int Columns(const SensorModel& s) {
  return s.kind == SensorModel::Kind::kStructuredLight ? s.columns : s.beams;
}

// The unit ray of (fractional) column c.
V2 RayOf(const SensorModel& s, double c) {
  if (s.kind == SensorModel::Kind::kStructuredLight)
    return V2((c - 0.5 * (s.columns - 1)) / s.focal_px, 1.0).normalized();
  const double a = -s.fov_rad / 2 + s.fov_rad * c / (s.beams - 1);
  return {-std::sin(a), std::cos(a)};
}

bool InView(const SensorModel& s, const V2& p, double margin_columns) {
  const double c = ColumnOf(s, p);
  const double r = p.norm();
  return std::isfinite(c) && c >= margin_columns && c <= Columns(s) - 1 - margin_columns &&
         r >= s.min_range_m && r <= s.max_range_m;
}

bool Seen(const std::vector<Segment2>& walls, const SensorModel& s, const V2& p) {
  if (!InView(s, p, 0.5)) return false;
  const double r = p.norm();
  return CastRay(walls, p / r) >= r - 1e-7;
}

}  // namespace

double CastRay(const std::vector<Segment2>& walls, const V2& u, const V2& from) {
  double best = std::numeric_limits<double>::infinity();
  for (const Segment2& wall : walls) {
    const V2 a = wall.a - from;
    const V2 e = wall.b - wall.a;
    const double den = Cross(u, e);  // u t = a + e s
    if (std::abs(den) < 1e-12) continue;
    const double t = Cross(a, e) / den;
    const double s = Cross(a, u) / den;
    if (t > 1e-9 && s >= -1e-12 && s <= 1 + 1e-12) best = std::min(best, t);
  }
  return best;
}

bool SensorModel::IsValid(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (kind == Kind::kStructuredLight) {
    if (columns < 16) return fail("columns must be >= 16");
    if (!(focal_px > 0) || !(baseline_m > 0)) return fail("focal_px and baseline_m must be > 0");
    if (!(stripe_sigma_px >= 0)) return fail("stripe_sigma_px must be >= 0");
  } else {
    if (beams < 16) return fail("beams must be >= 16");
    if (!(fov_rad > 0) || fov_rad > 2 * M_PI) return fail("fov must be in (0, 360] deg");
    if (!(a_m >= 0) || !(b >= 0) || !(quantisation_m >= 0))
      return fail("a_m, b and quantisation_m must be >= 0");
  }
  if (!(min_range_m >= 0) || !(max_range_m > min_range_m))
    return fail("max_range_m must be > min_range_m >= 0");
  return true;
}

double SensorModel::Resolution(double z_m) const {
  if (kind == Kind::kStructuredLight) return z_m * z_m / (focal_px * baseline_m);
  return quantisation_m;
}

RoomWorld MakeRoom(const RoomOptions& o, uint64_t seed, int index) {
  std::mt19937_64 rng(seed * 1000003ull + static_cast<uint64_t>(index) * 7919ull + 17ull);
  std::uniform_real_distribution<double> U(0, 1);
  auto uni = [&](double lo, double hi) { return lo + (hi - lo) * U(rng); };
  const double W = uni(o.min_size_m, o.max_size_m), D = uni(o.min_size_m, o.max_size_m);
  const double nw = std::max(0.6, uni(0.2, o.notch_fraction_max) * W);
  const double nd = std::max(0.6, uni(0.2, o.notch_fraction_max) * D);
  // An L-shaped room, counter-clockwise; (W - nw, D - nd) is its convex (reflex) corner.
  const std::vector<V2> poly{{0, 0}, {W, 0}, {W, D - nd}, {W - nw, D - nd}, {W - nw, D}, {0, D}};
  RoomWorld w;
  w.room_polygon = poly;
  // Doorways: gaps in distinct edges long enough for the door and 0.4 m at each side.
  std::vector<int> edges;
  for (int i = 0; i < static_cast<int>(poly.size()); ++i)
    if ((poly[(i + 1) % poly.size()] - poly[i]).norm() >= o.doorway_width_m + 0.8)
      edges.push_back(i);
  std::shuffle(edges.begin(), edges.end(), rng);
  const size_t doors = std::min<size_t>(static_cast<size_t>(std::max(o.doorways, 0)), edges.size());
  std::vector<double> gap(poly.size(), -1);
  for (size_t k = 0; k < doors; ++k) {
    const int i = edges[k];
    const double L = (poly[(i + 1) % poly.size()] - poly[i]).norm();
    gap[i] = uni(0.4 + o.doorway_width_m / 2, L - 0.4 - o.doorway_width_m / 2);
  }
  const size_t n = poly.size();
  for (size_t i = 0; i < n; ++i) {
    const V2& p = poly[i];
    const V2& next = poly[(i + 1) % n];
    const V2& prev = poly[(i + n - 1) % n];
    w.vertices.push_back({p, (next - p).normalized(), (prev - p).normalized(), false});
    if (gap[i] < 0) {
      w.walls.push_back({p, next});
      continue;
    }
    const V2 e = (next - p).normalized();
    const V2 j1 = p + (gap[i] - o.doorway_width_m / 2) * e;
    const V2 j2 = p + (gap[i] + o.doorway_width_m / 2) * e;
    w.walls.push_back({p, j1});
    w.walls.push_back({j2, next});
    w.vertices.push_back({j1, -e, V2::Zero(), true});
    w.vertices.push_back({j2, e, V2::Zero(), true});
  }
  // The corridor behind the doorways: the bounding box grown by corridor_m.
  const double c = o.corridor_m;
  AddPolygon({{-c, -c}, {W + c, -c}, {W + c, D + c}, {-c, D + c}}, &w);
  // Boxes: rectangles turned at random, 0.3 m clear of the walls and of each other.
  std::uniform_int_distribution<int> count(o.boxes_min, std::max(o.boxes_min, o.boxes_max));
  const int boxes = count(rng);
  for (int b = 0, tries = 0; b < boxes && tries < 500; ++tries) {
    const V2 centre(uni(0, W), uni(0, D));
    const double sx = uni(o.box_min_m, o.box_max_m), sy = uni(o.box_min_m, o.box_max_m);
    const Eigen::Rotation2Dd R(uni(0, M_PI));
    std::vector<V2> box;
    for (const V2& k : {V2(-1, -1), V2(1, -1), V2(1, 1), V2(-1, 1)})
      box.push_back(centre + R * V2(k.x() * sx / 2, k.y() * sy / 2));
    bool ok = true;
    for (const V2& q : box) ok = ok && InsidePolygon(poly, q) && DistanceToWalls(w.walls, q) >= 0.3;
    for (const auto& other : w.boxes)
      ok = ok && (other[0] + other[2] - box[0] - box[2]).norm() / 2 >
                     0.3 + (other[0] - other[2]).norm() / 2 + (box[0] - box[2]).norm() / 2;
    if (!ok) continue;
    AddPolygon(box, &w);
    w.boxes.push_back(box);
    ++b;
  }
  return w;
}

namespace {

// The corner vertex v is with options g, if any, and its column.
std::optional<std::pair<double, TruthCorner>> Classify(const std::vector<Segment2>& walls,
                                                       const SensorModel& s, const Frame& f,
                                                       const RoomWorld::Vertex& v,
                                                       const GroundTruthOptions& g) {
  const V2 p = f.Point(v.p);
  if (!Seen(walls, s, p)) return std::nullopt;
  const double min_sin = std::sin(g.min_incidence_rad);
  const V2 arms[2] = {f.Dir(v.e1), f.Dir(v.e2)};
  bool visible[2] = {false, false};
  for (int i = 0; i < (v.one_sided ? 1 : 2); ++i) {
    const V2& e = arms[i];
    bool ok = true;
    for (double d : {0.01, g.min_arm_m}) {
      const V2 q = p + d * e;
      ok = ok && Seen(walls, s, q) && std::abs(Cross(q.normalized(), e)) >= min_sin;
    }
    visible[i] = ok;
  }
  const double col = ColumnOf(s, p);
  auto side = [&](int i) { return ColumnOf(s, p + 0.01 * arms[i]) < col ? 0 : 1; };  // 0: lower
  TruthCorner t;
  t.x_m = p.x();
  t.z_m = p.y();
  if (visible[0] && visible[1]) {
    const int lo = side(0) == 0 ? 0 : 1;
    t.theta1_rad = std::atan2(arms[lo].y(), arms[lo].x());
    t.theta2_rad = std::atan2(arms[1 - lo].y(), arms[1 - lo].x());
    return std::make_pair(col, t);
  }
  if (!visible[0] && !visible[1]) return std::nullopt;
  const int a = visible[0] ? 0 : 1;
  const bool arm_low = side(a) == 0;
  // The hidden side is the other one: the next return there (the profile's next valid point)
  // must be farther by min_jump; with no return up to the profile's end (as at the field of
  // view's edge) the profile cannot tell an occluding edge from the end of what it sees.
  double beyond = std::numeric_limits<double>::infinity();
  const int n = Columns(s);
  for (double c = arm_low ? std::floor(col) + 1 : std::ceil(col) - 1; c >= 0 && c <= n - 1;
       c += arm_low ? 1 : -1) {
    const double r = CastRay(walls, RayOf(s, c));
    if (r >= s.min_range_m && r <= s.max_range_m) {
      beyond = r;
      break;
    }
  }
  if (!std::isfinite(beyond) || !(beyond > p.norm() + g.min_jump_m)) return std::nullopt;
  const double theta = std::atan2(arms[a].y(), arms[a].x());
  if (arm_low) {
    t.theta1_rad = theta;
    t.wild2 = true;
  } else {
    t.theta2_rad = theta;
    t.wild1 = true;
  }
  return std::make_pair(col, t);
}

}  // namespace

std::vector<TruthCorner> VisibleCorners(const RoomWorld& w, const SensorModel& s,
                                        const Eigen::Vector3d& pose, const GroundTruthOptions& g,
                                        std::vector<TruthCorner>* ambiguous) {
  const Frame f(pose);
  const std::vector<Segment2> walls = InSensorFrame(w, f);
  GroundTruthOptions lenient = g;
  lenient.min_incidence_rad = g.min_incidence_rad / 2;
  lenient.min_arm_m = std::max(0.02, g.min_arm_m / 2);
  lenient.min_jump_m = g.min_jump_m / 2;
  std::vector<std::pair<double, TruthCorner>> found, unsure;
  for (const RoomWorld::Vertex& v : w.vertices) {
    const auto strict = Classify(walls, s, f, v, g);
    if (ambiguous == nullptr) {
      if (strict) found.push_back(*strict);
      continue;
    }
    const auto loose = Classify(walls, s, f, v, lenient);
    const bool same = strict.has_value() == loose.has_value() &&
                      (!strict || (strict->second.wild1 == loose->second.wild1 &&
                                   strict->second.wild2 == loose->second.wild2));
    if (same && strict) found.push_back(*strict);
    if (!same) unsure.push_back(strict ? *strict : *loose);
  }
  auto sorted = [](std::vector<std::pair<double, TruthCorner>> v) {
    std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    std::vector<TruthCorner> out;
    for (const auto& x : v) out.push_back(x.second);
    return out;
  };
  if (ambiguous != nullptr) *ambiguous = sorted(unsure);
  return sorted(found);
}

std::vector<SimPoint> SimulateProfile(const RoomWorld& w, const SensorModel& s,
                                      const Eigen::Vector3d& pose, uint64_t seed) {
  const Frame f(pose);
  const std::vector<Segment2> walls = InSensorFrame(w, f);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, 1);
  std::vector<SimPoint> out;
  const int n = Columns(s);
  out.reserve(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) {
    const V2 ray = RayOf(s, k);
    const double t = CastRay(walls, ray);
    const double noise = g(rng);  // drawn for every column, so that the noise stays aligned
    SimPoint p;
    p.column = k;
    if (!std::isfinite(t) || t < s.min_range_m || t > s.max_range_m) {
      out.push_back(p);
      continue;
    }
    p.valid = true;
    if (s.kind == SensorModel::Kind::kStructuredLight) {
      const V2 q = t * ray;
      p.resolution_m = s.Resolution(q.y());
      const V2 noisy = q + s.stripe_sigma_px * p.resolution_m * noise * ray;
      p.x_m = noisy.x();
      p.z_m = noisy.y();
    } else {
      double r = t + (s.a_m + s.b * t) * noise;
      if (s.quantisation_m > 0) r = s.quantisation_m * std::round(r / s.quantisation_m);
      p.resolution_m = s.quantisation_m;
      p.x_m = r * ray.x();
      p.z_m = r * ray.y();
    }
    out.push_back(p);
  }
  return out;
}

bool RoomsScenario::IsValid(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (rooms < 1 || profiles_per_room < 1) return fail("rooms and profiles_per_room must be >= 1");
  if (!(room.min_size_m >= 2) || !(room.max_size_m >= room.min_size_m))
    return fail("room sizes: need 2 <= min_size_m <= max_size_m");
  if (room.doorways < 0 || room.doorways > 4) return fail("doorways must be in 0..4");
  if (!(room.doorway_width_m > 0.2) || !(room.corridor_m > 0.3))
    return fail("doorway_width_m must be > 0.2 and corridor_m > 0.3");
  if (room.boxes_min < 0 || room.boxes_max < room.boxes_min) return fail("boxes: 0 <= min <= max");
  if (!(room.box_min_m >= 0.2) || !(room.box_max_m >= room.box_min_m))
    return fail("box sizes: need 0.2 <= box_min_m <= box_max_m");
  if (!(room.notch_fraction_max > 0.2) || room.notch_fraction_max > 0.6)
    return fail("notch_fraction_max must be in (0.2, 0.6]");
  if (!(clearance_m > 0)) return fail("clearance_m must be > 0");
  if (!(truth.min_arm_m > 0.01) || !(truth.min_jump_m > 0))
    return fail("truth: min_arm_m must be > 0.01 and min_jump_m > 0");
  return sensor.IsValid(error);
}

std::vector<RoomsProfile> SimulateRooms(const RoomsScenario& s) {
  std::vector<RoomsProfile> out;
  for (int r = 0; r < s.rooms; ++r) {
    const RoomWorld w = MakeRoom(s.room, s.seed, r);
    std::mt19937_64 rng(s.seed * 2654435761ull + static_cast<uint64_t>(r));
    std::uniform_real_distribution<double> U(0, 1);
    double xmax = 0, ymax = 0;
    for (const V2& p : w.room_polygon) {
      xmax = std::max(xmax, p.x());
      ymax = std::max(ymax, p.y());
    }
    for (int k = 0, tries = 0; k < s.profiles_per_room && tries < 100000; ++tries) {
      const V2 pos(U(rng) * xmax, U(rng) * ymax);
      const double heading = (2 * U(rng) - 1) * M_PI;
      if (!InsidePolygon(w.room_polygon, pos) || DistanceToWalls(w.walls, pos) < s.clearance_m)
        continue;
      bool in_box = false;
      for (const auto& b : w.boxes) in_box = in_box || InsidePolygon(b, pos);
      if (in_box) continue;
      RoomsProfile p;
      p.room = r;
      p.pose = Eigen::Vector3d(pos.x(), pos.y(), heading);
      p.points = SimulateProfile(w, s.sensor, p.pose, s.seed * 1315423911ull + out.size());
      p.corners = VisibleCorners(w, s.sensor, p.pose, s.truth, &p.ambiguous);
      out.push_back(std::move(p));
      ++k;
    }
  }
  return out;
}

}  // namespace civnav::sim
