#include "civnav/datasets/plaza.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "civnav/datasets/files.h"
#include "civnav/datasets/text_table.h"

namespace civnav::datasets::plaza {

namespace {

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The one file of `files` ending in `suffix`; "" when none; throws when several.
std::string FindOne(const std::string& folder, const std::vector<std::string>& files,
                    const std::string& suffix) {
  std::string found;
  for (const auto& name : files) {
    if (!EndsWith(std::filesystem::path(name).filename().string(), suffix)) continue;
    if (!found.empty()) {
      throw std::runtime_error(folder + ": more than one *" + suffix + " (" + found + ", " + name +
                               ")");
    }
    found = name;
  }
  return found;
}

}  // namespace

std::vector<OdometryStep> ReadOdometry(const std::string& path, std::vector<Issue>* issues) {
  std::vector<OdometryStep> out;
  ForEachTextRow(path, issues, [&](const std::vector<std::string>& f) -> std::string {
    double v[3];
    std::string why = ParseRealFields(f, 3, "time distance heading_change", v);
    if (!why.empty()) return why;
    if (v[0] < 0) return "negative time";
    out.push_back({v[0], v[1], v[2]});
    return "";
  });
  return out;
}

std::vector<Range> ReadRanges(const std::string& path, std::vector<Issue>* issues) {
  std::vector<Range> out;
  ForEachTextRow(path, issues, [&](const std::vector<std::string>& f) -> std::string {
    double v[4];
    std::string why = ParseRealFields(f, 4, "time sender_id beacon_id range", v);
    if (!why.empty()) return why;
    Range r;
    r.t_s = v[0];
    r.range_m = v[3];
    if (!ParseIntegral(f[1], &r.sender_id)) return "sender_id '" + f[1] + "' is not an integer";
    if (!ParseIntegral(f[2], &r.beacon_id)) return "beacon_id '" + f[2] + "' is not an integer";
    if (r.t_s < 0) return "negative time";
    if (r.range_m < 0) return "negative range";
    out.push_back(r);
    return "";
  });
  return out;
}

std::vector<StampedPose> ReadGroundTruth(const std::string& path, std::vector<Issue>* issues) {
  std::vector<StampedPose> out;
  ForEachTextRow(path, issues, [&](const std::vector<std::string>& f) -> std::string {
    double v[4];
    std::string why = ParseRealFields(f, 4, "time x y heading", v);
    if (!why.empty()) return why;
    if (v[0] < 0) return "negative time";
    out.push_back({v[0], {v[1], v[2], v[3]}});
    return "";
  });
  return out;
}

std::vector<SurveyedBeacon> ReadSurvey(const std::string& path, std::vector<Issue>* issues) {
  std::vector<SurveyedBeacon> out;
  ForEachTextRow(path, issues, [&](const std::vector<std::string>& f) -> std::string {
    double v[3];
    std::string why = ParseRealFields(f, 3, "beacon_id x y", v);
    if (!why.empty()) return why;
    SurveyedBeacon b;
    if (!ParseIntegral(f[0], &b.id)) return "beacon_id '" + f[0] + "' is not an integer";
    for (const auto& other : out) {
      if (other.id == b.id) return "beacon " + std::to_string(b.id) + " surveyed twice";
    }
    b.x_m = v[1];
    b.y_m = v[2];
    out.push_back(b);
    return "";
  });
  return out;
}

Dataset ReadFolder(const std::string& folder) {
  const std::vector<std::string> files = ListFilesNaturally(folder, {".txt"});
  Dataset d;
  d.folder = folder;
  const std::string dr = FindOne(folder, files, "_DR.txt");
  const std::string td = FindOne(folder, files, "_TD.txt");
  if (dr.empty()) throw std::runtime_error(folder + ": no *_DR.txt (odometry) in the folder");
  if (td.empty()) throw std::runtime_error(folder + ": no *_TD.txt (ranges) in the folder");
  const std::string dr_name = std::filesystem::path(dr).filename().string();
  d.name = dr_name.substr(0, dr_name.size() - std::strlen("_DR.txt"));
  d.odometry_file = dr;
  d.ranges_file = td;
  d.ground_truth_file = FindOne(folder, files, "_GT.txt");
  d.survey_file = FindOne(folder, files, "_TL.txt");
  d.odometry = ReadOdometry(d.odometry_file, &d.issues);
  d.ranges = ReadRanges(d.ranges_file, &d.issues);
  if (d.has_ground_truth()) d.ground_truth = ReadGroundTruth(d.ground_truth_file, &d.issues);
  if (d.has_survey()) d.survey = ReadSurvey(d.survey_file, &d.issues);
  return d;
}

int64_t SecondsToUtime(double t_s) { return static_cast<int64_t>(std::llround(t_s * 1e6)); }

Pose StepIncrement(const OdometryStep& step) {
  const double half = 0.5 * step.dtheta_rad;
  return {step.distance_m * std::cos(half), step.distance_m * std::sin(half), step.dtheta_rad};
}

std::vector<Pose> IntegrateOdometry(const Pose& start, const std::vector<OdometryStep>& steps) {
  std::vector<Pose> out;
  out.reserve(steps.size() + 1);
  out.push_back(start);
  for (const auto& s : steps) out.push_back(Compose(out.back(), StepIncrement(s)));
  return out;
}

}  // namespace civnav::datasets::plaza
