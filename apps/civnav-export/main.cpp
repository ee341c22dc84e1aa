// civnav-export: civnav messages -> other tools' files, so that their programs run on exactly what
// civnav saw.
//
//   civnav-export rawlog IN.lcmlog --out FILE.rawlog [--odometry-channel NAME]
//                 [--ranges-channel NAME]
//
// `rawlog`: the odometry (odometry_t, default CIVNAV_ODOMETRY) and the robot's beacon ranges
// (beacon_ranges_t with tag_id -1, default CIVNAV_BEACON_RANGES) of an LCM log become an MRPT
// action/sensory-frame rawlog (writer: civnav/datasets/rawlog.h), in the log's order: each
// odometry message one CActionRobotMovement2D (its covariance as a Gaussian exactly; a zero
// covariance, "not given", as a raw odometry reading with MRPT's default motion model), then one
// sensory frame holding a CObservationBeaconRanges per ranges message up to the next odometry
// (stdError the largest sigma_m of the message). Stamps are the utimes. A message that does not
// decode or fails validation, ranges of a person's tag (tag_id != -1) and other channels are
// counted and left out. Exit status: 0 done, 2 usage or start-up error, 1 failure while writing.
#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <array>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <civnav/beacon_ranges_t.hpp>
#include <civnav/odometry_t.hpp>
#include "civnav/datasets/rawlog.h"
#include "civnav/runtime/program.h"
#include "civnav/runtime/validate.h"

namespace {

namespace rawlog = civnav::datasets::rawlog;

const char* const kUsage =
    "Usage:\n"
    "  civnav-export rawlog IN.lcmlog --out FILE.rawlog [--odometry-channel NAME]\n"
    "                [--ranges-channel NAME]\n"
    "  odometry_t (default CIVNAV_ODOMETRY) and the robot's beacon_ranges_t (default\n"
    "  CIVNAV_BEACON_RANGES) -> an MRPT rawlog of CActionRobotMovement2D and\n"
    "  CObservationBeaconRanges (action/sensory-frame pairs), for MRPT's rbpf-slam\n";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

template <class T>
bool DecodeValid(const lcm::LogEvent& e, T* m, std::map<std::string, int64_t>* rejected) {
  if (m->decode(e.data, 0, e.datalen) != e.datalen) {
    ++(*rejected)["undecodable"];
    return false;
  }
  const std::string why = civnav::runtime::Validate(*m);
  if (!why.empty()) {
    ++(*rejected)[civnav::runtime::RejectionKind(why)];
    return false;
  }
  return true;
}

int ExportRawlog(const std::vector<std::string>& args) {
  std::string in_path;
  std::map<std::string, std::string> opt = {{"--out", ""},
                                            {"--odometry-channel", "CIVNAV_ODOMETRY"},
                                            {"--ranges-channel", "CIVNAV_BEACON_RANGES"}};
  std::map<std::string, bool> given;
  for (size_t i = 0; i < args.size(); ++i) {
    if (args[i].rfind("--", 0) == 0) {
      if (!opt.count(args[i])) throw UsageError("unknown option '" + args[i] + "'");
      if (i + 1 >= args.size()) throw UsageError("option '" + args[i] + "' needs a value");
      if (given[args[i]]) throw UsageError("option '" + args[i] + "' given twice");
      given[args[i]] = true;
      opt[args[i]] = args[i + 1];
      ++i;
    } else if (in_path.empty()) {
      in_path = args[i];
    } else {
      throw UsageError("rawlog takes one IN.lcmlog");
    }
  }
  if (in_path.empty()) throw UsageError("rawlog needs IN.lcmlog");
  if (opt["--out"].empty()) throw UsageError("--out FILE.rawlog is required");
  lcm::LogFile in(in_path, "r");
  if (!in.good()) throw UsageError("cannot read LCM log '" + in_path + "'");
  std::unique_ptr<rawlog::Writer> writer;
  try {
    writer = std::make_unique<rawlog::Writer>(opt["--out"]);
  } catch (const std::exception& e) {
    throw UsageError(e.what());
  }

  int64_t odometry = 0, ranges = 0, events = 0, other_channels = 0, tags = 0;
  std::map<std::string, int64_t> rejected;
  for (const lcm::LogEvent* e = in.readNextEvent(); e; e = in.readNextEvent()) {
    ++events;
    if (e->channel == opt["--odometry-channel"]) {
      civnav::odometry_t m;
      if (!DecodeValid(*e, &m, &rejected)) continue;
      std::array<double, 9> cov{};
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) cov[3 * i + j] = m.covariance[i][j];
      }
      writer->AddOdometry(m.utime, {m.dx_m, m.dy_m, m.dtheta_rad}, cov);
      ++odometry;
    } else if (e->channel == opt["--ranges-channel"]) {
      civnav::beacon_ranges_t m;
      if (!DecodeValid(*e, &m, &rejected)) continue;
      if (m.tag_id != -1) {
        ++tags;
        continue;
      }
      std::vector<rawlog::BeaconRange> r;
      double sigma = 0;
      for (const auto& x : m.ranges) {
        rawlog::BeaconRange b;
        b.beacon_id = x.beacon_id;
        b.range_m = x.range_m;
        r.push_back(b);
        sigma = std::max(sigma, x.sigma_m);
      }
      writer->AddBeaconRanges(m.utime, r, sigma, m.source);
      ++ranges;
    } else {
      ++other_channels;
    }
  }
  writer->Close();
  std::string rej;
  int64_t rejected_total = 0;
  for (const auto& [kind, n] : rejected) {
    rej += (rej.empty() ? "" : ", ") + kind + " " + std::to_string(n);
    rejected_total += n;
  }
  std::cout << "civnav-export rawlog: events " << events << ", odometry " << odometry
            << ", beacon ranges " << ranges << ", tag ranges left out " << tags
            << ", other channels left out " << other_channels << ", rejected " << rejected_total
            << (rej.empty() ? "" : " (" + rej + ")") << ", rawlog entries "
            << writer->entries_written() << " -> " << opt["--out"] << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (!args.empty() && (args[0] == "--help" || args[0] == "-h")) {
    std::cout << kUsage;
    return 0;
  }
  if (!args.empty() && args[0] == "--version") {
    std::cout << "civnav-export " << civnav::runtime::Version() << "\n";
    return 0;
  }
  if (args.empty() || args[0] != "rawlog") {
    std::cerr << (args.empty()
                      ? "civnav-export: no format given\n"
                      : "civnav-export: unknown format '" + args[0] + "' (known: rawlog)\n")
              << kUsage;
    return 2;
  }
  try {
    return ExportRawlog(std::vector<std::string>(args.begin() + 1, args.end()));
  } catch (const UsageError& e) {
    std::cerr << "civnav-export rawlog: " << e.what() << "\n" << kUsage;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "civnav-export rawlog: " << e.what() << "\n";
    return 1;
  }
}
