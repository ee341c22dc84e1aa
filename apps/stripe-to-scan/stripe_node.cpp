#include "stripe_node.h"

#include <time.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "civnav/convert/structured_light.h"
#include "civnav/plot/plot.h"
#include "civnav/structured_light/camera_io.h"

namespace civnav::apps {
namespace {

namespace fs = std::filesystem;
namespace sl = civnav::structured_light;

// The largest image accepted (pixels); larger ones are rejected unread.
constexpr int64_t kMaxImagePixels = 8192 * 8192;
// Profiles drawn in profiles.png.
constexpr size_t kPlottedProfiles = 4;

double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

std::string Resolve(const fs::path& base, const std::string& file) {
  const fs::path p(file);
  return p.is_absolute() || base.empty() ? file : (base / p).string();
}

std::string Size(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

// The image's name in messages and tables: its file name where it has one.
std::string NameOf(const image_t& msg) {
  return msg.file_name.empty() ? msg.source : msg.file_name;
}

// A file name for an overlay PNG: letters, digits, '.', '-', '_' kept, the rest '_'.
std::string Safe(std::string s) {
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '-' && c != '_') c = '_';
  return s;
}

}  // namespace

std::string ResolveCameraSpec(const Config& config, const runtime::Options& options,
                              const std::string& spec) {
  if (options.values.count("--camera") != 0) return spec;  // from the command line: as given
  const fs::path base = fs::path(config.name()).parent_path();
  // "K_FILE,D_FILE" unless the whole text names an existing file (LoadCamera's rule).
  const std::string whole = Resolve(base, spec);
  std::error_code ec;
  const auto comma = spec.find(',');
  if (comma == std::string::npos || fs::exists(whole, ec)) return whole;
  return Resolve(base, spec.substr(0, comma)) + "," + Resolve(base, spec.substr(comma + 1));
}

StripeNode::StripeNode(const Config& config, const runtime::Options& options) : options_(options) {
  const sl::StripeSettings s = sl::LoadStripeSettings(config);
  reference_ = config.GetChoiceOr("detector", "path", "fast", {"fast", "reference"}) == "reference";
  reference_settings_ = s.reference;
  write_ply_ = config.GetBoolOr("results", "ply", false);
  overlay_frames_ = static_cast<int>(config.GetIntOr("results", "overlay_frames", 3, 0, 1000));
  if (write_ply_ && options.results_dir.empty())
    config.Fail("results", "ply", "a PLY file needs --results DIR");
  if (!s.camera)
    config.Fail("camera", "file",
                "no camera calibration: set [camera] file or give --camera FILE|K_FILE,D_FILE");
  if (!s.plane)
    config.Fail("laser", "plane",
                "no laser plane: set [laser] plane or give --laser-plane A,B,C,D (metres)");
  std::optional<sl::CameraIntrinsics> intrinsics;
  try {
    intrinsics = sl::LoadCamera(ResolveCameraSpec(config, options, *s.camera));
  } catch (const sl::CameraFileError& e) {
    config.Fail("camera", "file", e.what());
  }
  std::string error;
  auto plane = sl::LaserPlane::Create(*s.plane, &error);
  if (!plane) config.Fail("laser", "plane", error);
  builder_ =
      std::make_unique<sl::ProfileBuilder>(sl::Camera(*intrinsics), std::move(*plane), s.profile);
}

void StripeNode::Start(runtime::Context& ctx) {
  if (!options_.results_dir.empty()) {
    const fs::path dir(options_.results_dir);
    profiles_csv_ = std::make_unique<CsvWriter>(
        (dir / "profiles.csv").string(),
        std::vector<std::string>{"utime", "source", "column", "u_px", "v_px", "X_m", "Y_m", "Z_m",
                                 "x_m", "z_m", "resolution_m", "quality", "flags"});
    coverage_csv_ = std::make_unique<CsvWriter>(
        (dir / "coverage.csv").string(),
        std::vector<std::string>{"utime", "source", "columns_with_point", "columns"});
    if (write_ply_) {
      ply_body_path_ = (dir / "points.ply.part").string();
      ply_body_ = std::make_unique<std::ofstream>(ply_body_path_, std::ios::trunc);
      if (!*ply_body_) throw std::runtime_error("cannot write '" + ply_body_path_ + "'");
    }
  }
  ctx.Subscribe<image_t>(ctx.Channel("images"),
                         [this, &ctx](const image_t& m) { OnImage(ctx, m); });
}

void StripeNode::OnImage(runtime::Context& ctx, const image_t& msg) {
  const double cpu0 = ThreadCpuSeconds();
  const std::string name = NameOf(msg);
  if (static_cast<int64_t>(msg.width) * msg.height > kMaxImagePixels) {
    ctx.Reject("size", name + ": image of " + Size(msg.width, msg.height) +
                           " pixels is larger than the limit of 8192x8192");
    return;
  }
  // The calibration's size, checked before a compressed image is decoded.
  const sl::Camera& camera = builder_->triangulator().camera();
  if (camera.HasImageSize() &&
      (camera.intrinsics().width != msg.width || camera.intrinsics().height != msg.height)) {
    ctx.Reject("size", name + ": image of " + Size(msg.width, msg.height) +
                           ", the calibration is for " +
                           Size(camera.intrinsics().width, camera.intrinsics().height));
    return;
  }
  sl::ImageView view;
  std::string error;
  if (!convert::ToStripeImage(msg, &decoded_, &view, &error)) {
    ctx.Reject(runtime::RejectionKind(error), name + ": " + error);
    return;
  }
  if (!(reference_ ? builder_->BuildReference(view, reference_settings_, &profile_, &error)
                   : builder_->Build(view, &profile_, &error))) {
    ctx.Reject("size", name + ": " + error);
    return;
  }
  const sl::Profile& p = profile_;
  ++frames_;
  columns_ += p.columns;
  points_ += static_cast<int64_t>(p.points.size());
  masked_ += p.masked;
  empty_ += p.empty;
  gated_ += p.gated;
  unsupported_ += p.unsupported;
  rejected_ += p.rejected;
  int64_t saturated = 0;
  for (const auto& q : p.points) saturated += (q.flags & sl::kSaturated) ? 1 : 0;
  saturated_ += saturated;
  if (p.points.empty()) {
    ++empty_frames_;
    ctx.Count("empty_frame", name + ": no stripe found in any of its " + std::to_string(p.columns) +
                                 " columns (" + std::to_string(p.empty) +
                                 " without a region above the "
                                 "threshold, " +
                                 std::to_string(p.gated) +
                                 " outside the range "
                                 "gate, " +
                                 std::to_string(p.masked) + " masked)");
  }
  if (saturated > 0)
    ctx.Count("saturated_frame", name + ": " + std::to_string(saturated) +
                                     " columns with a saturated stripe (centre: the plateau's "
                                     "middle, flagged)");
  if (p.masked > 0)
    ctx.Count("masked_frame",
              name + ": " + std::to_string(p.masked) +
                  " stripe centres on pixels where the distortion folds (no point)");
  ctx.Publish(ctx.Channel("profiles"),
              convert::ToRangeProfileMessage(msg.utime, msg.source, msg.file_name, p));
  cpu_s_ += ThreadCpuSeconds() - cpu0;
  if (profiles_csv_) WriteResults(msg, view, p);
}

void StripeNode::WriteResults(const image_t& msg, const sl::ImageView& view, const sl::Profile& p) {
  const std::string name = NameOf(msg);
  for (const auto& q : p.points) {
    profiles_csv_->Begin()
        .Int(msg.utime)
        .Str(name)
        .Int(q.column)
        .Real(q.u_px)
        .Real(q.v_px)
        .Real(q.camera.x())
        .Real(q.camera.y())
        .Real(q.camera.z())
        .Real(q.x_m)
        .Real(q.z_m)
        .Real(q.resolution_m)
        .Real(std::clamp(q.peak_contrast / 255.0, 0.0, 1.0))
        .Int((q.flags & sl::kSaturated) ? range_point_t::FLAG_SATURATED : 0)
        .End();
  }
  coverage_csv_->Begin()
      .Int(msg.utime)
      .Str(name)
      .Int(static_cast<int64_t>(p.points.size()))
      .Int(p.columns)
      .End();
  if (ply_body_) {
    char line[96];
    for (const auto& q : p.points) {
      std::snprintf(line, sizeof line, "%.6f %.6f %.6f\n", q.camera.x(), q.camera.y(),
                    q.camera.z());
      *ply_body_ << line;
    }
    ply_vertices_ += p.points.size();
  }
  const fs::path dir(options_.results_dir);
  if (overlays_written_ < overlay_frames_) {
    plot::ImageOverlay o;
    o.width = view.width;
    o.height = view.height;
    o.stride = view.stride;
    o.data = view.data;
    std::vector<uint8_t> bgr;  // an RGB image is shown as BGR
    if (view.format == sl::ImageView::Format::kRgb8) {
      bgr.resize(static_cast<size_t>(view.width) * view.height * 3);
      for (int v = 0; v < view.height; ++v)
        for (int u = 0; u < view.width; ++u)
          for (int c = 0; c < 3; ++c)
            bgr[(static_cast<size_t>(v) * view.width + u) * 3 + c] =
                view.data[static_cast<size_t>(v) * view.stride + u * 3 + 2 - c];
      o.data = bgr.data();
      o.stride = view.width * 3;
    }
    o.channels = view.channels();
    o.color = 5;  // sky blue: visible on a red stripe and a dark background
    for (const auto& q : p.points) o.points.emplace_back(q.u_px, q.v_px);
    o.title = name + ": " + std::to_string(p.points.size()) + "/" + std::to_string(p.columns) +
              " columns";
    plot::SaveImagePng(
        o, (dir / ("stripe_" + std::to_string(overlays_written_) + "_" + Safe(name) + ".png"))
               .string());
    ++overlays_written_;
  }
  if (plotted_.size() < kPlottedProfiles) {
    PlottedProfile pp;
    pp.label = name;
    for (const auto& q : p.points) {
      pp.x.push_back(q.x_m);
      pp.z.push_back(q.z_m);
    }
    plotted_.push_back(std::move(pp));
  }
}

void StripeNode::Finish(runtime::Context& ctx) {
  ctx.SetSummaryField("frames", std::to_string(frames_));
  ctx.SetSummaryField("points", std::to_string(points_));
  ctx.SetSummaryField("columns", std::to_string(columns_));
  if (columns_ > 0)
    ctx.SetSummaryField("coverage", static_cast<double>(points_) / static_cast<double>(columns_));
  ctx.SetSummaryField("empty_frames", std::to_string(empty_frames_));
  ctx.SetSummaryField("empty_columns", std::to_string(empty_));
  ctx.SetSummaryField("gated_columns", std::to_string(gated_));
  ctx.SetSummaryField("unsupported_columns", std::to_string(unsupported_));
  ctx.SetSummaryField("masked_columns", std::to_string(masked_));
  ctx.SetSummaryField("rejected_columns", std::to_string(rejected_));
  ctx.SetSummaryField("saturated_columns", std::to_string(saturated_));
  ctx.SetSummaryField("cpu_s", cpu_s_);
  if (!profiles_csv_) return;
  profiles_csv_->Flush();
  coverage_csv_->Flush();
  const fs::path dir(options_.results_dir);
  plot::Axes ax;
  ax.title = "Range profiles in the laser plane (first frames; 2-98% of the points)";
  ax.xlabel = "x_p (m)";
  ax.ylabel = "z_p (m)";
  // Limits from the 2nd to the 98th percentile of the points, so that a few stray points (a
  // column that took something else than the stripe) do not squeeze the profiles.
  std::vector<double> xs, zs;
  for (const auto& pp : plotted_) {
    xs.insert(xs.end(), pp.x.begin(), pp.x.end());
    zs.insert(zs.end(), pp.z.begin(), pp.z.end());
  }
  auto limits = [](std::vector<double> v) -> std::optional<std::pair<double, double>> {
    if (v.size() < 10) return std::nullopt;
    std::sort(v.begin(), v.end());
    const double lo = v[v.size() * 2 / 100], hi = v[v.size() * 98 / 100];
    const double pad = std::max(0.1 * (hi - lo), 0.01);
    return std::make_pair(lo - pad, hi + pad);
  };
  ax.xlim = limits(xs);
  ax.ylim = limits(zs);
  for (const auto& pp : plotted_) {
    plot::Series s;
    s.label = pp.label;
    s.x = pp.x;
    s.y = pp.z;
    s.style = plot::Style::kPoints;
    s.marker_size = 1.5;
    ax.series.push_back(std::move(s));
  }
  plot::SavePng(ax, (dir / "profiles.png").string());
  if (ply_body_) {
    ply_body_->close();
    const std::string path = (dir / "points.ply").string();
    std::ofstream ply(path, std::ios::trunc);
    ply << "ply\nformat ascii 1.0\ncomment civnav stripe-to-scan: camera-frame points, metres "
           "(x right, y down, z forward)\nelement vertex "
        << ply_vertices_ << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    std::ifstream body(ply_body_path_);
    if (ply_vertices_ > 0) ply << body.rdbuf();
    ply.close();
    if (!ply) throw std::runtime_error("cannot write '" + path + "'");
    fs::remove(ply_body_path_);
  }
}

}  // namespace civnav::apps
