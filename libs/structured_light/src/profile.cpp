#include "civnav/structured_light/profile.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace civnav::structured_light {
namespace {

const DetectorSettings& ValidDetectorSettings(const ProfileSettings& s) {
  std::string error;
  if (!s.IsValid(&error)) throw std::invalid_argument("structured_light::ProfileBuilder: " + error);
  return s.detector;
}

// std::lround (half away from zero) without the library call: the truncation and the exact
// fractional part x - t (|x| < 2^62). Beyond that, std::lround.
long RoundHalfAway(double x) {
  if (!(std::abs(x) < 4.0e18)) return std::lround(x);
  const long t = static_cast<long>(x);
  const double f = x - static_cast<double>(t);
  return t + (f >= 0.5) - (f <= -0.5);
}

}  // namespace

bool ProfileSettings::IsValid(std::string* error) const {
  std::string e;
  if (!detector.IsValid(&e)) {
    if (error) *error = e;
    return false;
  }
  if (!(min_range_m > 0 && std::isfinite(max_range_m) && max_range_m > min_range_m)) {
    if (error) {
      std::ostringstream m;
      m << "range gate [" << min_range_m << ", " << max_range_m
        << "] m must have 0 < min < max < inf";
      *error = m.str();
    }
    return false;
  }
  return true;
}

ProfileBuilder::ProfileBuilder(Camera camera, LaserPlane plane, ProfileSettings settings)
    : triangulator_(std::move(camera), std::move(plane)),
      settings_(std::move(settings)),
      detector_(ValidDetectorSettings(settings_)) {
  if (triangulator_.camera().HasImageSize()) Prepare();
}

void ProfileBuilder::Prepare() {
  mask_ = BuildValidityMask(triangulator_.camera());
  const int W = mask_.width, H = mask_.height;
  gate_.assign(W, {1.0, 0.0});  // empty interval
  for (int u = 0; u < W; ++u) {
    int first = -1, last = -1;
    for (int v = 0; v < H; ++v) {
      // A masked pixel stays inside the gate, so that a centre there is counted as masked.
      if (mask_.at(u, v)) {
        const auto p = triangulator_.Triangulate(Eigen::Vector2d(u, v));
        if (!p) continue;
        const double range = p->camera.norm();
        if (range < settings_.min_range_m || range > settings_.max_range_m) continue;
      }
      if (first < 0) first = v;
      last = v;
    }
    // Half a pixel of slack: a sub-pixel centre next to the last row in the gate stays in.
    if (first >= 0) gate_[u] = {first - 0.5, last + 0.5};
  }
  rays_ = ColumnRayTable(triangulator_.camera());
}

bool ProfileBuilder::Build(const ImageView& image, Profile* out, std::string* error) {
  if (!image.IsValid(error)) return false;
  Camera& cam = triangulator_.camera();
  const bool had_size = cam.HasImageSize();
  if (!cam.SetImageSize(image.width, image.height, error)) return false;
  if (!had_size || mask_.valid.empty()) Prepare();
  detector_.Detect(image, &gate_, &detection_);
  const Detection& det = detection_;
  Profile& p = *out;
  p.points.clear();
  p.columns = image.width;
  p.empty = det.empty;
  p.gated = det.gated;
  p.unsupported = det.unsupported;
  p.masked = p.rejected = 0;
  int prev_u = -2;
  double prev_v = 0;
  Eigen::Vector2d prev_ray(0, 0);
  for (int u = 0; u < image.width; ++u) {
    const StripeCentre& c = det.columns[u];
    if (!c.found) continue;
    // The previous column's ray starts an exact undistortion (a pixel away: two or three Newton
    // steps instead of five to eight).
    const bool near = prev_u == u - 1 && std::abs(c.row - prev_v) < 4;
    ProfilePoint q;
    Eigen::Vector2d ray;
    const bool made = MakePoint(image.width, image.height, Eigen::Vector2d(u, c.row), &p, &q,
                                near ? &prev_ray : nullptr, &ray, true);
    if (ray.allFinite()) {
      prev_u = u;
      prev_v = c.row;
      prev_ray = ray;
    }
    if (!made) continue;
    q.peak_contrast = c.peak_contrast;
    q.width_px = c.width_px;
    q.flags = c.saturated ? kSaturated : 0u;
    p.points.push_back(q);
  }
  return true;
}

bool ProfileBuilder::MakePoint(int width, int height, const Eigen::Vector2d& raw, Profile* p,
                               ProfilePoint* q, const Eigen::Vector2d* start_ray,
                               Eigen::Vector2d* ray, bool tabled) {
  if (ray != nullptr) ray->setConstant(std::numeric_limits<double>::quiet_NaN());
  if (!raw.allFinite()) {
    ++p->masked;
    return false;
  }
  const long ur = RoundHalfAway(raw.x()), vr = RoundHalfAway(raw.y());
  if (ur < 0 || ur >= width || vr < 0 || vr >= height ||
      !mask_.at(static_cast<int>(ur), static_cast<int>(vr))) {
    ++p->masked;
    return false;
  }
  // An integer column's ray from the table where it is tabled; exact otherwise.
  Eigen::Vector2d tq, tdq;
  const bool from_table = tabled && raw.x() == static_cast<double>(ur) &&
                          rays_.Ray(static_cast<int>(ur), raw.y(), &tq, &tdq);
  const auto sp = from_table ? triangulator_.FromRay(raw, tq, tdq)
                             : triangulator_.Triangulate(raw, nullptr, start_ray);
  if (sp && ray != nullptr) *ray = sp->ray;
  if (!sp || !sp->camera.allFinite() || !std::isfinite(sp->resolution_m)) {
    ++p->rejected;
    return false;
  }
  const double range = sp->camera.norm();
  if (range < settings_.min_range_m || range > settings_.max_range_m) {
    ++p->gated;
    return false;
  }
  q->column = static_cast<int>(ur);
  q->u_px = raw.x();
  q->v_px = raw.y();
  q->camera = sp->camera;
  q->x_m = sp->profile.x();
  q->z_m = sp->profile.z();
  q->resolution_m = sp->resolution_m;
  return true;
}

bool ProfileBuilder::BuildReference(const ImageView& image, const ReferenceSettings& reference,
                                    Profile* out, std::string* error) {
  if (!image.IsValid(error)) return false;
  if (!reference.IsValid(error)) return false;
  Camera& cam = triangulator_.camera();
  const bool had_size = cam.HasImageSize();
  if (!cam.SetImageSize(image.width, image.height, error)) return false;
  if (!had_size || mask_.valid.empty()) Prepare();
  const IntensityImage intensity = ToIntensity(image, settings_.detector.colour);
  const std::vector<ReferenceCentre> centres = DetectReference(intensity, cam, reference);
  Profile p;
  p.columns = image.width;
  p.empty = image.width - static_cast<int64_t>(centres.size());
  for (const ReferenceCentre& c : centres) {
    ProfilePoint q;
    if (!MakePoint(image.width, image.height, c.raw, &p, &q)) continue;
    const double level = intensity.at(q.column, static_cast<int>(std::lround(q.v_px)));
    q.peak_contrast = std::max(0.0, level - reference.threshold);
    q.width_px = c.region_rows;
    q.flags = level >= settings_.detector.saturation_level ? kSaturated : 0u;
    p.points.push_back(q);
  }
  std::stable_sort(p.points.begin(), p.points.end(),
                   [](const ProfilePoint& a, const ProfilePoint& b) { return a.u_px < b.u_px; });
  *out = std::move(p);
  return true;
}

StripeSettings LoadStripeSettings(const Config& c) {
  StripeSettings s;
  DetectorSettings& d = s.profile.detector;
  const std::string D = "detector";
  d.threshold = c.GetDoubleOr(D, "threshold", d.threshold, Bounds{0, 255, false, true});
  d.expected_width_px =
      c.GetDoubleOr(D, "expected_width_px", d.expected_width_px, Bounds{0, 200, true, false});
  d.width_weight = c.GetDoubleOr(D, "width_weight", d.width_weight, Bounds::Between(0, 100));
  d.continuity_px =
      c.GetDoubleOr(D, "continuity_px", d.continuity_px, Bounds{0, 10000, true, false});
  d.continuity_weight =
      c.GetDoubleOr(D, "continuity_weight", d.continuity_weight, Bounds::Between(0, 100));
  d.continuity_columns =
      static_cast<int>(c.GetIntOr(D, "continuity_columns", d.continuity_columns, 0, 1000));
  const std::string continuity =
      c.GetChoiceOr(D, "continuity", "neighbours", {"neighbours", "path"});
  d.continuity = continuity == "path" ? DetectorSettings::Continuity::kPath
                                      : DetectorSettings::Continuity::kNeighbours;
  d.break_cost = c.GetDoubleOr(D, "break_cost", d.break_cost, Bounds::Between(0, 100));
  d.gap_score = c.GetDoubleOr(D, "gap_score", d.gap_score, Bounds::Between(-100, 100));
  d.background_margin_px =
      c.GetDoubleOr(D, "background_margin_px", d.background_margin_px, Bounds::Between(1, 1000));
  d.saturation_level =
      c.GetDoubleOr(D, "saturation_level", d.saturation_level, Bounds{0, 255, true, false});
  d.valley_depth = c.GetDoubleOr(D, "valley_depth", d.valley_depth, Bounds{0, 1, true, false});
  d.max_regions = static_cast<int>(c.GetIntOr(D, "max_regions", d.max_regions, 1, 1000));
  const std::string centre =
      c.GetChoiceOr(D, "centre", "centroid", {"centroid", "parabola", "gaussian"});
  d.centre = centre == "centroid"   ? DetectorSettings::Centre::kCentroid
             : centre == "parabola" ? DetectorSettings::Centre::kParabola
                                    : DetectorSettings::Centre::kGaussian;
  std::string error;
  if (const std::string name = c.GetStringOr(D, "colour", ""); !name.empty()) {
    const auto colour = LaserColour::Parse(name, &error);
    if (!colour) c.Fail(D, "colour", error);
    d.colour = *colour;
  }
  if (d.saturation_level <= d.threshold) c.Fail(D, "saturation_level", "must be above threshold");
  s.profile.min_range_m =
      c.GetDoubleOr("range", "min_m", s.profile.min_range_m, Bounds{0, 1e6, true, false});
  s.profile.max_range_m =
      c.GetDoubleOr("range", "max_m", s.profile.max_range_m, Bounds{0, 1e6, true, false});
  if (s.profile.max_range_m <= s.profile.min_range_m)
    c.Fail("range", "max_m", "must be above min_m");
  s.reference.kernel_rows =
      static_cast<int>(c.GetIntOr("reference", "kernel_rows", s.reference.kernel_rows, 1, 255));
  if (s.reference.kernel_rows % 2 == 0) c.Fail("reference", "kernel_rows", "must be odd");
  s.reference.threshold =
      c.GetDoubleOr("reference", "threshold", s.reference.threshold, Bounds{0, 255, false, true});
  // Getters mark a section known even when the key is absent, so a typo in any of these
  // sections stays a CheckAllUsed error.
  if (const std::string f = c.GetStringOr("camera", "file", ""); !f.empty()) s.camera = f;
  if (const std::string plane = c.GetStringOr("laser", "plane", ""); !plane.empty()) {
    Eigen::Vector4d abcd;
    if (!ParsePlane(plane, &abcd, &error)) c.Fail("laser", "plane", error);
    if (!LaserPlane::Create(abcd, &error)) c.Fail("laser", "plane", error);
    s.plane = abcd;
  }
  if (!s.profile.IsValid(&error)) c.Fail(D, "", error);
  return s;
}

}  // namespace civnav::structured_light
