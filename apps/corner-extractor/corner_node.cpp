#include "corner_node.h"

#include <cmath>
#include <filesystem>
#include <limits>

#include "civnav/convert/features.h"
#include "civnav/plot/plot.h"

namespace civnav::apps {

namespace {

// The kind under which a profile is rejected: the skip reason in snake case.
std::string RejectKind(features::SkipReason r) {
  switch (r) {
    case features::SkipReason::kUnsortedColumns:
      return "unsorted_columns";
    case features::SkipReason::kNonFinite:
      return "non_finite";
    case features::SkipReason::kAllInvalid:
      return "all_invalid";
    case features::SkipReason::kTooFewPoints:
      return "too_few_points";
    case features::SkipReason::kNone:
      break;
  }
  return "none";
}

const std::vector<std::string> kCornerHeader = {"utime", "scan",       "id",         "x_m",
                                                "z_m",   "theta1_rad", "theta2_rad", "wild1",
                                                "wild2", "cxx",        "cxz",        "czz"};
const std::vector<std::string> kSegmentHeader = {
    "utime",      "scan",   "id",        "x0_m",  "z0_m", "x1_m", "z1_m", "first_point",
    "last_point", "points", "alpha_rad", "rho_m", "caa",  "car",  "crr",  "rms_m"};

plot::Series NamedSeries(const std::string& label, plot::Style style, int color) {
  plot::Series s;
  s.label = label;
  s.style = style;
  s.color = color;
  return s;
}

}  // namespace

CornerNode::CornerNode(const Config& config, const runtime::Options& options)
    : s_(features::LoadCornerSettings(config)),
      extractor_(s_.options, s_.noise),
      options_(options),
      profile_plots_(static_cast<int>(config.GetIntOr("results", "profile_plots", 4, 0, 1000))) {}

void CornerNode::Start(runtime::Context& ctx) {
  if (!options_.results_dir.empty()) {
    const std::filesystem::path dir(options_.results_dir);
    corners_csv_ = std::make_unique<CsvWriter>((dir / "corners.csv").string(), kCornerHeader);
    segments_csv_ = std::make_unique<CsvWriter>((dir / "segments.csv").string(), kSegmentHeader);
  }
  ctx.Subscribe<range_profile_t>(ctx.Channel("profiles"),
                                 [this, &ctx](const range_profile_t& m) { OnProfile(ctx, m); });
}

void CornerNode::OnProfile(runtime::Context& ctx, const range_profile_t& msg) {
  // Every message on the profile channel counts in `in`, the rejected ones too: this one's index.
  const int64_t scan = static_cast<int64_t>(ctx.counters().in) - 1;
  convert::ToProfilePoints(msg, &points_);
  const features::Features f = extractor_.Extract(points_);
  if (f.skipped != features::SkipReason::kNone) {
    ctx.Reject(RejectKind(f.skipped), "profile " + std::to_string(scan) + " (utime " +
                                          std::to_string(msg.utime) + ", " +
                                          std::to_string(msg.points.size()) +
                                          " points): " + features::ToString(f.skipped));
    return;
  }
  const corner_list_t list = convert::ToCornerList(msg.utime, msg.source, points_, f);
  ctx.Publish(ctx.Channel("corners"), list);
  if (corners_csv_) WriteRows(scan, msg.utime, list, f);
  if (!options_.results_dir.empty() && static_cast<int>(plotted_.size()) < profile_plots_ &&
      !f.corners.empty() && scan >= next_plot_scan_) {
    plotted_.push_back({scan, points_, f});
    next_plot_scan_ = scan + plot_spacing_;
  }
}

void CornerNode::WriteRows(int64_t scan, int64_t utime, const corner_list_t& list,
                           const features::Features& f) {
  for (size_t i = 0; i < list.corners.size(); ++i) {
    const corner_t& k = list.corners[i];
    corners_csv_->Begin()
        .Int(utime)
        .Int(scan)
        .Int(static_cast<int64_t>(i))
        .Real(k.x_m)
        .Real(k.z_m)
        .Real(k.theta1_rad)
        .Real(k.theta2_rad)
        .Int((k.flags & corner_t::WILDCARD_1) ? 1 : 0)
        .Int((k.flags & corner_t::WILDCARD_2) ? 1 : 0)
        .Real(k.covariance[0][0])
        .Real(k.covariance[0][1])
        .Real(k.covariance[1][1])
        .End();
  }
  for (size_t i = 0; i < list.segments.size(); ++i) {
    const line_segment_t& s = list.segments[i];
    const features::Segment& g = f.segments[i];
    segments_csv_->Begin()
        .Int(utime)
        .Int(scan)
        .Int(static_cast<int64_t>(i))
        .Real(s.x0_m)
        .Real(s.z0_m)
        .Real(s.x1_m)
        .Real(s.z1_m)
        .Int(s.first_point)
        .Int(s.last_point)
        .Int(g.points)
        .Real(g.line.alpha_rad)
        .Real(g.line.rho_m)
        .Real(g.line.covariance(0, 0))
        .Real(g.line.covariance(0, 1))
        .Real(g.line.covariance(1, 1))
        .Real(s.rms_m)
        .End();
  }
}

void CornerNode::Finish(runtime::Context& ctx) {
  const features::ExtractorSummary& s = extractor_.summary();
  ctx.SetSummaryField("profiles", std::to_string(s.profiles));
  ctx.SetSummaryField("segments", std::to_string(s.segments));
  ctx.SetSummaryField("corners", std::to_string(s.corners));
  ctx.SetSummaryField("occlusion_corners", std::to_string(s.occlusion_corners));
  if (s.degenerate > 0) ctx.Count("degenerate", std::to_string(s.degenerate) + " dropped");
  if (corners_csv_) corners_csv_->Flush();
  if (segments_csv_) segments_csv_->Flush();
  if (!options_.results_dir.empty()) WritePlots();
}

// Each plotted profile: its valid points, the segments, the corners, and each corner's visible
// arms (kArm along theta1 / theta2), in the profile frame with equal aspect.
void CornerNode::WritePlots() const {
  const double kArm = 0.3;  // metres
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::filesystem::path dir(options_.results_dir);
  for (const Plotted& p : plotted_) {
    plot::Axes ax;
    ax.title = "profile " + std::to_string(p.scan) + ": " +
               std::to_string(p.features.segments.size()) + " segments, " +
               std::to_string(p.features.corners.size()) + " corners";
    ax.xlabel = "x_p [m]";
    ax.ylabel = "z_p [m]";
    ax.equal_aspect = true;
    plot::Series pts = NamedSeries("points", plot::Style::kPoints, 6);
    pts.marker_size = 1.5;
    for (const features::ProfilePoint& q : p.points) {
      if (!q.valid) continue;
      pts.x.push_back(q.x_m);
      pts.y.push_back(q.z_m);
    }
    plot::Series seg = NamedSeries("segments", plot::Style::kLine, 0);
    seg.line_width = 2;
    for (const features::Segment& s : p.features.segments) {
      seg.x.insert(seg.x.end(), {s.start.x(), s.end.x(), nan});
      seg.y.insert(seg.y.end(), {s.start.y(), s.end.y(), nan});
    }
    plot::Series arms = NamedSeries("corner arms", plot::Style::kLine, 3);
    arms.line_width = 3;
    plot::Series cor = NamedSeries("corners", plot::Style::kPoints, 1);
    cor.marker_size = 5;
    for (const features::Corner& c : p.features.corners) {
      cor.x.push_back(c.position.x());
      cor.y.push_back(c.position.y());
      for (int side = 0; side < 2; ++side) {
        if (side == 0 ? c.wild1 : c.wild2) continue;
        const double t = side == 0 ? c.theta1_rad : c.theta2_rad;
        arms.x.insert(arms.x.end(), {c.position.x(), c.position.x() + kArm * std::cos(t), nan});
        arms.y.insert(arms.y.end(), {c.position.y(), c.position.y() + kArm * std::sin(t), nan});
      }
    }
    ax.series = {pts, seg, arms, cor};
    plot::Figure fig;
    fig.panels = {ax};
    fig.panel_width = 800;
    fig.panel_height = 720;
    plot::SavePng(fig, (dir / ("profile_" + std::to_string(p.scan) + ".png")).string());
  }
}

}  // namespace civnav::apps
