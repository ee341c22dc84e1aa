// The corner extractor's settings from an INI file, strictly (libs/core Config: unknown keys stay
// errors for the program's CheckAllUsed, every error names file, section and key).
//
//   [noise]
//   model = lidar | structured_light
//   ; lidar:            a_m (required), b = 0, quantisation_m = 0, sigma_angle_rad = 0
//   ; structured_light: sigma_px (required), camera_centre_m = 0 0   (x_p z_p of the camera
//   ;                   centre in the profile frame)
//   [corners]
//   threshold = adaptive | fixed       ; fixed: tau = split_floor_m everywhere (c = 0)
//   split_c = 5                        ; adaptive only (an error with threshold = fixed)
//   split_floor_m = 0                  ; required (> 0) with threshold = fixed
//   breakpoint_lambda_deg = 10, breakpoint_sigma_factor = 3, min_segment_points = 5,
//   merge_probability = 0.999, fit_iterations = 0, refine_window = 10,
//   min_corner_angle_deg = 30, min_arm_length_m = 0.05, max_corner_gap_m = 0.2,
//   occlusion_corners = true,
//   break_column_gap = 0, occlusion_jump_sigma = 0, occlusion_min_incidence_deg = 0,
//   drop_short_inner_pieces = false, min_segment_length_m = 0
//                                      ; (one key per line in the file; these are the defaults)
#pragma once

#include "civnav/core/config.h"
#include "civnav/features/extractor.h"
#include "civnav/features/noise.h"

namespace civnav::features {

struct CornerSettings {
  NoiseModel noise;
  ExtractorOptions options;
  bool adaptive = true;  ///< threshold = adaptive (else the fixed baseline)
};

/// Reads [noise] and [corners]. Throws ConfigError naming file, section and key.
CornerSettings LoadCornerSettings(const Config& c);

}  // namespace civnav::features
