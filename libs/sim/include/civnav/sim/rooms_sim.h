// Synthetic rooms for the corner extractor (docs/corners.md, "Synthetic rooms"): seeded polygonal
// rooms (an L-shaped room: concave corners and one convex corner), doorways into a corridor
// behind, and boxes standing in the room; seen from random sensor poses by a structured-light
// model or a 2D lidar model, with the ground-truth corners of every profile.
//
// Frames and conventions are those of docs/corners.md: the profile frame is x_p lateral, z_p
// forward, the sensor (the camera centre, or the lidar) at its origin. Structured light: column u
// looks along x/z = (u - cx)/f, so columns grow with x_p. Lidar: beam k at angle a = -fov/2 +
// fov k/(beams-1), counter-clockwise from forward, x_p = -r sin(a), z_p = r cos(a), so beams run
// from +x_p to -x_p. Corner angles theta are atan2(dz, dx) of the line leaving the corner;
// theta1 belongs to the arm on the lower-column side; a hidden arm is a wildcard (angle 0).
// Knows nothing of LCM; reports errors through IsValid.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace civnav::sim {

struct Segment2 {
  Eigen::Vector2d a, b;
};

/// Distance along the unit ray u from `from` to the first segment hit; infinity if none.
double CastRay(const std::vector<Segment2>& walls, const Eigen::Vector2d& u,
               const Eigen::Vector2d& from = Eigen::Vector2d::Zero());

/// One room in world coordinates (metres): every wall segment (room walls split at doorways, the
/// corridor's walls, the boxes' faces) and the polygon vertices that are candidate corners, each
/// with its two incident edge directions (unit, pointing away from it; a free wall end at a
/// doorway has one, `e2` then zero).
struct RoomWorld {
  struct Vertex {
    Eigen::Vector2d p, e1, e2;
    bool one_sided = false;  // a free wall end (doorway jamb): only e1
  };
  std::vector<Segment2> walls;
  std::vector<Vertex> vertices;
  /// Where a sensor may stand: inside the room, 0.3 m clear of walls and boxes.
  std::vector<Eigen::Vector2d> room_polygon;  // counter-clockwise
  std::vector<std::vector<Eigen::Vector2d>> boxes;
};

struct RoomOptions {
  double min_size_m = 3.0, max_size_m = 7.0;  // room extent, each axis
  double notch_fraction_max = 0.4;            // L-shape notch, fraction of each side
  int doorways = 1;                           // gaps in the room walls, 0..4
  double doorway_width_m = 0.9;
  double corridor_m = 1.5;  // the walls behind the doorways: bounding box grown by this
  int boxes_min = 1, boxes_max = 2;
  double box_min_m = 0.3, box_max_m = 0.8;
};

/// Room `index` of the stream seeded by `seed` (the same pair gives the same room).
RoomWorld MakeRoom(const RoomOptions& o, uint64_t seed, int index);

struct SensorModel {
  enum class Kind { kStructuredLight, kLidar } kind = Kind::kStructuredLight;
  // structured light
  int columns = 640;
  double focal_px = 600, baseline_m = 0.1, stripe_sigma_px = 0.1;
  // lidar
  int beams = 361;
  double fov_rad = 3.14159265358979323846;
  double a_m = 0.005, b = 0.002, quantisation_m = 0.01;
  // both
  double max_range_m = 5.0;
  double min_range_m = 0.2;
  bool IsValid(std::string* error) const;
  /// Range resolution r(k) of a point at z (structured light: z^2 / (f b), metres per pixel of
  /// stripe shift); the lidar's quantum.
  double Resolution(double z_m) const;
};

struct SimPoint {
  int32_t column = 0;
  double x_m = 0, z_m = 0, resolution_m = 0;
  bool valid = false;  // a return within [min_range, max_range]
};

struct TruthCorner {
  double x_m = 0, z_m = 0, theta1_rad = 0, theta2_rad = 0;
  bool wild1 = false, wild2 = false;  // that arm is hidden (occlusion corner)
};

struct RoomsProfile {
  int room = 0;
  Eigen::Vector3d pose;  // sensor x, y, heading (rad) in the room frame; z_p along the heading
  std::vector<SimPoint> points;        // one per column / beam, in column order
  std::vector<TruthCorner> corners;    // in column order
  std::vector<TruthCorner> ambiguous;  // borderline corners (VisibleCorners)
};

struct GroundTruthOptions {
  /// An arm counts as visible when its points at 1 cm and at min_arm_m from the vertex are seen
  /// (in the field of view, within range, not hidden).
  double min_arm_m = 0.1;
  /// An arm seen at less than this from its rays (grazing) does not count as visible.
  double min_incidence_rad = 0.17453292519943295;  // 10 deg, the breakpoint rule's lambda
  /// Occlusion corner: the ray just past the vertex must hit at least this much farther.
  double min_jump_m = 0.1;
};

/// The ground-truth corners of the world seen from `pose`: vertices in the field of view and
/// range, not hidden, with both arms visible (a two-line corner), or one visible arm and, on the
/// other side, a next return (the profile's next valid point) farther by min_jump (an occlusion
/// corner: the near side, the hidden arm a wildcard; with no return up to the profile's end it
/// is not a corner). In column order. With `ambiguous`, the vertices whose classification
/// changes when the options are halved (min_incidence, min_arm (at least 2 cm), min_jump) are
/// left out and listed there instead: borderline cases (a grazing arm, a short arm, a small
/// jump) a detector may or may not report, which a scorer should neither require nor penalise.
std::vector<TruthCorner> VisibleCorners(const RoomWorld& w, const SensorModel& s,
                                        const Eigen::Vector3d& pose,
                                        const GroundTruthOptions& g = {},
                                        std::vector<TruthCorner>* ambiguous = nullptr);

/// One noiseless-geometry profile with seeded noise (structured light: sigma_px r(k) along the
/// camera ray; lidar: N(0, a + b r) along the beam, then quantised).
std::vector<SimPoint> SimulateProfile(const RoomWorld& w, const SensorModel& s,
                                      const Eigen::Vector3d& pose, uint64_t seed);

struct RoomsScenario {
  uint64_t seed = 1;
  int rooms = 10, profiles_per_room = 20;
  RoomOptions room;
  SensorModel sensor;
  GroundTruthOptions truth;
  double clearance_m = 0.3;  // sensor poses: this clear of every wall and box
  bool IsValid(std::string* error) const;
};

/// Every profile of the scenario, room by room; sensor poses drawn uniformly in the room, clear
/// of walls and boxes, heading uniform.
std::vector<RoomsProfile> SimulateRooms(const RoomsScenario& s);

}  // namespace civnav::sim
