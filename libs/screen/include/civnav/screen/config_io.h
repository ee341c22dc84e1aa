// Reading a screen camera's settings from a strict civnav::Config (INI).
//
//   [camera_a]                      ; the camera behind screen A (it sees station B's lasers)
//   source = screen_a_cam           ; the image_t.source its images carry
//   corners_px = x0 y0 x1 y1 x2 y2 x3 y3   ; the screen's four corner marks in the image
//                                   ;   (pixel centres, (0,0) = centre of the top-left pixel)
//   corners_m = u0 v0 u1 v1 u2 v2 u3 v3    ; the same marks in the screen station's frame (m)
//   threshold = 0.5                 ; optional, DetectorOptions (see screen.h)
//   min_area_px = 3, max_area_px = 2000, max_spots = 16, pixel_sigma = 0.3   ; optional
//   gate_m = 0.05                   ; a detection farther than this from a laser's predicted
//                                   ;   spot is not that laser's (the assignment rule, screen.h)
// and [camera_b] the same for screen B. Degenerate corner marks and bad options throw
// civnav::ConfigError naming the file, section and key.
#pragma once

#include <optional>
#include <string>

#include "civnav/core/config.h"
#include "civnav/screen/screen.h"

namespace civnav::screen {

struct CameraSettings {
  std::string source;
  Homography homography;
  DetectorOptions detector;
  double gate_m = 0.05;
};

/// The camera in `section`, or nullopt when the section is absent.
std::optional<CameraSettings> LoadCameraSettings(const Config& config, const std::string& section);

}  // namespace civnav::screen
