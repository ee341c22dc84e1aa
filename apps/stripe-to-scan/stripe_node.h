// stripe-to-scan's node: image_t in, one range_profile_t out per accepted image, and the result
// files. The algorithm is libs/structured_light's ProfileBuilder; this only converts, counts and
// writes.
#pragma once

#include <cstdint>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <civnav/image_t.hpp>

#include "civnav/core/config.h"
#include "civnav/core/csv.h"
#include "civnav/runtime/program.h"
#include "civnav/structured_light/profile.h"

namespace civnav::apps {

// The camera spec of a configuration: `[camera] file` (FILE or K_FILE,D_FILE) resolved against the
// config file's folder when it came from the file, kept as given when it came from --camera.
// Throws ConfigError when neither names a camera.
std::string ResolveCameraSpec(const Config& config, const runtime::Options& options,
                              const std::string& spec);

class StripeNode : public runtime::Node {
 public:
  StripeNode(const Config& config, const runtime::Options& options);
  void Start(runtime::Context& ctx) override;
  void Finish(runtime::Context& ctx) override;

 private:
  void OnImage(runtime::Context& ctx, const image_t& msg);
  void WriteResults(const image_t& msg, const structured_light::ImageView& view,
                    const structured_light::Profile& profile);

  runtime::Options options_;
  std::unique_ptr<structured_light::ProfileBuilder> builder_;
  bool reference_ = false;  // [detector] path = reference: the paper's path
  structured_light::ReferenceSettings reference_settings_;
  bool write_ply_ = false;
  int overlay_frames_ = 3;

  std::vector<uint8_t> decoded_;  // a compressed image's pixels, reused
  structured_light::Profile profile_;

  std::unique_ptr<CsvWriter> profiles_csv_, coverage_csv_;
  std::string ply_body_path_;
  std::unique_ptr<std::ofstream> ply_body_;  // vertices, joined with the header at the end
  uint64_t ply_vertices_ = 0;
  int overlays_written_ = 0;
  struct PlottedProfile {
    std::string label;
    std::vector<double> x, z;
  };
  std::vector<PlottedProfile> plotted_;  // the first few frames' profiles, for profiles.png

  uint64_t frames_ = 0, empty_frames_ = 0;
  int64_t columns_ = 0, points_ = 0, masked_ = 0, empty_ = 0, gated_ = 0, unsupported_ = 0,
          rejected_ = 0, saturated_ = 0;
  double cpu_s_ = 0;  // thread CPU time spent on images (decode, detection, triangulation)
};

}  // namespace civnav::apps
