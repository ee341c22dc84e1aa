#include "civnav/features/config_io.h"

#include <cmath>
#include <string>

namespace civnav::features {

CornerSettings LoadCornerSettings(const Config& c) {
  CornerSettings s;
  const std::string model = c.GetChoice("noise", "model", {"lidar", "structured_light"});
  NoiseModel& m = s.noise;
  if (model == "lidar") {
    for (const char* key : {"sigma_px", "camera_centre_m"})
      if (c.Has("noise", key)) c.Fail("noise", key, "is a structured_light key (model = lidar)");
    m.kind = NoiseModel::Kind::kLidar;
    m.a_m = c.GetDouble("noise", "a_m", Bounds::NonNegative());
    m.b = c.GetDoubleOr("noise", "b", 0.0, Bounds::NonNegative());
    m.quantisation_m = c.GetDoubleOr("noise", "quantisation_m", 0.0, Bounds::NonNegative());
    m.sigma_angle_rad = c.GetDoubleOr("noise", "sigma_angle_rad", 0.0, Bounds::NonNegative());
  } else {
    for (const char* key : {"a_m", "b", "quantisation_m", "sigma_angle_rad"})
      if (c.Has("noise", key)) c.Fail("noise", key, "is a lidar key (model = structured_light)");
    m.kind = NoiseModel::Kind::kStructuredLight;
    m.sigma_px = c.GetDouble("noise", "sigma_px", Bounds::Positive());
    const auto centre = c.GetDoublesOr("noise", "camera_centre_m", {0.0, 0.0}, 2);
    m.camera_centre_m = {centre[0], centre[1]};
  }
  std::string error;
  if (!m.IsValid(&error)) c.Fail("noise", "", error);

  ExtractorOptions& o = s.options;
  const char* k = "corners";
  s.adaptive = c.GetChoice(k, "threshold", {"adaptive", "fixed"}) == "adaptive";
  if (s.adaptive) {
    o.split_c = c.GetDoubleOr(k, "split_c", o.split_c, Bounds::Positive());
    o.split_floor_m = c.GetDoubleOr(k, "split_floor_m", 0.0, Bounds::NonNegative());
  } else {
    if (c.Has(k, "split_c"))
      c.Fail(k, "split_c", "is not used with threshold = fixed (the fixed baseline has c = 0)");
    o.split_c = 0;
    o.split_floor_m = c.GetDouble(k, "split_floor_m", Bounds::Positive());
  }
  const double deg = M_PI / 180.0;
  o.breakpoint_lambda_rad =
      deg * c.GetDoubleOr(k, "breakpoint_lambda_deg", 10.0, Bounds::Open(0, 90));
  o.breakpoint_sigma_factor =
      c.GetDoubleOr(k, "breakpoint_sigma_factor", o.breakpoint_sigma_factor, Bounds::NonNegative());
  o.min_segment_points =
      static_cast<int>(c.GetIntOr(k, "min_segment_points", o.min_segment_points, 2, 100000));
  o.min_segment_length_m =
      c.GetDoubleOr(k, "min_segment_length_m", o.min_segment_length_m, Bounds::NonNegative());
  o.merge_probability = c.GetDoubleOr(k, "merge_probability", o.merge_probability,
                                      Bounds{0, 1, false, true});  // [0, 1)
  o.fit_iterations = static_cast<int>(c.GetIntOr(k, "fit_iterations", o.fit_iterations, 0, 100));
  o.refine_window = static_cast<int>(c.GetIntOr(k, "refine_window", o.refine_window, 0, 100000));
  o.min_corner_angle_rad =
      deg * c.GetDoubleOr(k, "min_corner_angle_deg", 30.0, Bounds::Open(0, 90));
  o.min_arm_length_m =
      c.GetDoubleOr(k, "min_arm_length_m", o.min_arm_length_m, Bounds::NonNegative());
  o.max_corner_gap_m = c.GetDoubleOr(k, "max_corner_gap_m", o.max_corner_gap_m, Bounds::Positive());
  o.occlusion_corners = c.GetBoolOr(k, "occlusion_corners", o.occlusion_corners);
  o.break_column_gap =
      static_cast<int>(c.GetIntOr(k, "break_column_gap", o.break_column_gap, 0, 100000));
  o.occlusion_jump_sigma =
      c.GetDoubleOr(k, "occlusion_jump_sigma", o.occlusion_jump_sigma, Bounds::NonNegative());
  o.drop_short_inner_pieces = c.GetBoolOr(k, "drop_short_inner_pieces", o.drop_short_inner_pieces);
  o.occlusion_min_incidence_rad =
      deg * c.GetDoubleOr(k, "occlusion_min_incidence_deg", 0.0, Bounds{0, 90, false, true});
  if (!o.IsValid(&error)) c.Fail(k, "", error);
  return s;
}

}  // namespace civnav::features
