#include "civnav/screen/config_io.h"

namespace civnav::screen {

std::optional<CameraSettings> LoadCameraSettings(const Config& c, const std::string& section) {
  if (!c.HasSection(section)) return std::nullopt;
  CameraSettings s;
  s.source = c.GetString(section, "source");
  const auto px = c.GetDoubles(section, "corners_px", 8);
  const auto m = c.GetDoubles(section, "corners_m", 8);
  std::array<Eigen::Vector2d, 4> corners_px, corners_m;
  for (size_t i = 0; i < 4; ++i) {
    corners_px[i] = {px[2 * i], px[2 * i + 1]};
    corners_m[i] = {m[2 * i], m[2 * i + 1]};
  }
  try {
    s.homography = Homography::FromCorners(corners_px, corners_m);
  } catch (const std::invalid_argument& e) {
    c.Fail(section, "corners_px", e.what());
  }
  DetectorOptions& d = s.detector;
  d.threshold = c.GetDoubleOr(section, "threshold", d.threshold, Bounds::Open(0, 1));
  d.min_area_px = static_cast<int>(c.GetIntOr(section, "min_area_px", d.min_area_px, 1, 1 << 24));
  d.max_area_px = static_cast<int>(c.GetIntOr(section, "max_area_px", d.max_area_px, 1, 1 << 24));
  d.max_spots = static_cast<int>(c.GetIntOr(section, "max_spots", d.max_spots, 1, 1024));
  d.pixel_sigma = c.GetDoubleOr(section, "pixel_sigma", d.pixel_sigma, Bounds::Positive());
  std::string error;
  if (!d.IsValid(&error)) c.Fail(section, "", error);
  s.gate_m = c.GetDoubleOr(section, "gate_m", s.gate_m, Bounds::Positive());
  return s;
}

}  // namespace civnav::screen
