// civnav-import spots: a CSV of laser spots -> laser_spots_t messages.
//
//   civnav-import spots FILE.csv --out URL|PATH [--channel NAME]
//
// `spots`: a CSV with the header utime,module,screen,laser,u_m,v_m[,sigma_m] (one spot per row;
// `screen` is A or B, `laser` the index in config order of the emitting laser on the other
// station, u_m and v_m the spot in the screen station's frame; the optional sigma_m is the 1-sigma
// of each coordinate in metres, 0 or empty for the estimator's [geometry] spot_sigma_m) becomes
// laser_spots_t messages on CIVNAV_SPOTS, one per run of consecutive rows with the same utime and
// module. `--out` is a plain path or a `file://x.lcmlog?mode=w` URL, written as an LCM log whose
// event timestamps are the messages' utimes (so lcm-logplayer replays it at its own pace), or any
// other LCM URL (`udpm://...`), published to. Every importer writes non-decreasing utime per
// channel and strictly increasing utime per module: when a source's clock repeats or goes
// backwards, it and every later message are shifted by the same offset (to just after the previous
// message), so the spacing is kept; the number of messages restamped is reported. A row that does
// not parse, a second spot of the same laser and screen in one message, or more than 16 spots in
// one are reported with their line numbers and skipped.
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <optional>

#include <civnav/laser_spots_t.hpp>
#include "civnav/core/csv.h"
#include "civnav/displacement/solver.h"
#include "importer.h"

namespace civnav::import {

namespace {

// Two screens, each lit by at most 8 lasers of the other station.
constexpr size_t kMaxSpotsPerMessage = 16;

int RunSpots(const std::string& path, const std::string& out_target, const std::string& channel) {
  civnav::CsvReader csv(path);
  const char* const names[6] = {"utime", "module", "screen", "laser", "u_m", "v_m"};
  int col[6];
  for (int i = 0; i < 6; ++i) {
    col[i] = csv.Column(names[i]);
    if (col[i] < 0) {
      throw StartupError(path + ": header lacks column '" + names[i] +
                         "' (expected utime,module,screen,laser,u_m,v_m)");
    }
  }
  const int sigma_col = csv.Column("sigma_m");  // optional
  Output out(out_target);
  uint64_t rows = 0, skipped = 0, messages = 0, restamped = 0;
  std::optional<civnav::laser_spots_t> msg;
  int64_t source_utime = 0;
  int64_t last_channel_utime = std::numeric_limits<int64_t>::min();
  std::map<int, int64_t> last_module_utime;

  // Restamping shifts the source's clock: after a jump back (or a repeat) every later message
  // moves by the same offset, so the spacing of the messages is kept.
  int64_t offset = 0;
  auto flush = [&]() {
    if (!msg) return;
    const auto it = last_module_utime.find(msg->module);
    int64_t min_utime = last_channel_utime;
    if (it != last_module_utime.end()) min_utime = std::max(min_utime, it->second + 1);
    int64_t utime = msg->utime + offset;
    if (utime < min_utime) {
      offset += min_utime - utime;
      utime = min_utime;
    }
    if (offset != 0) ++restamped;
    msg->utime = utime;
    msg->n_spots = static_cast<int16_t>(msg->spots.size());
    msg->n_distances = 0;
    out.Write(channel, *msg);
    ++messages;
    last_channel_utime = utime;
    last_module_utime[msg->module] = utime;
    msg.reset();
  };

  std::vector<std::string> f;
  while (csv.Next(&f)) {
    ++rows;
    auto reject = [&](const std::string& why) {
      std::cerr << "civnav-import: " << path << ":" << csv.line() << ": " << why << "\n";
      ++skipped;
    };
    if (f.size() != csv.header().size()) {
      reject("expected " + std::to_string(csv.header().size()) + " fields, got " +
             std::to_string(f.size()));
      continue;
    }
    long long utime = 0, module = 0, laser = 0;
    double u = 0, v = 0;
    const std::string& screen = f[col[2]];
    if (!ParseInt(f[col[0]], &utime) || utime < 0) {
      reject("utime '" + f[col[0]] + "' is not a non-negative integer");
      continue;
    }
    if (!ParseInt(f[col[1]], &module) || module < 0 || module > 1000000) {
      reject("module '" + f[col[1]] + "' is not a module index");
      continue;
    }
    if (screen != "A" && screen != "B") {
      reject("screen '" + screen + "' is neither A nor B");
      continue;
    }
    if (!ParseInt(f[col[3]], &laser) || laser < 0 || laser > 32767) {
      reject("laser '" + f[col[3]] + "' is not a laser index");
      continue;
    }
    if (!ParseReal(f[col[4]], &u)) {
      reject("u_m '" + f[col[4]] + "' is not a finite number");
      continue;
    }
    if (!ParseReal(f[col[5]], &v)) {
      reject("v_m '" + f[col[5]] + "' is not a finite number");
      continue;
    }
    double sigma = 0;  // the estimator's configured default
    if (sigma_col >= 0 && !f[sigma_col].empty() &&
        (!ParseReal(f[sigma_col], &sigma) ||
         (sigma != 0 && !civnav::displacement::SigmaInRange(sigma)))) {
      reject("sigma_m '" + f[sigma_col] + "' is neither 0 nor a sigma in [" +
             std::to_string(civnav::displacement::kMinSigmaM) + ", " +
             std::to_string(civnav::displacement::kMaxSigmaM) + "] m");
      continue;
    }
    if (msg && (source_utime != utime || msg->module != module)) flush();
    if (!msg) {
      msg.emplace();
      msg->utime = utime;
      msg->source = "civnav-import:" + path;
      msg->module = static_cast<int32_t>(module);
      source_utime = utime;
    }
    civnav::laser_spot_t s{};
    s.screen = screen == "A" ? civnav::laser_spot_t::SCREEN_A : civnav::laser_spot_t::SCREEN_B;
    s.laser = static_cast<int16_t>(laser);
    bool duplicate = false;
    for (const auto& other : msg->spots)
      duplicate = duplicate || (other.screen == s.screen && other.laser == s.laser);
    if (duplicate) {
      reject("a second spot of laser " + std::to_string(laser) + " on screen " + screen +
             " at utime " + std::to_string(utime));
      continue;
    }
    if (msg->spots.size() >= kMaxSpotsPerMessage) {
      reject("more than " + std::to_string(kMaxSpotsPerMessage) + " spots at utime " +
             std::to_string(utime) + " for module " + std::to_string(module));
      continue;
    }
    s.u_m = u;
    s.v_m = v;
    s.sigma_m = sigma;
    msg->spots.push_back(s);
  }
  flush();
  std::cout << "civnav-import spots: rows " << rows << ", messages " << messages << ", skipped "
            << skipped << ", restamped " << restamped << " -> " << out_target << " (" << channel
            << ")\n";
  return 0;
}

}  // namespace

int ImportSpots(const std::vector<std::string>& args) {
  const Args a = ParseArgs(args, {"--out", "--channel"});
  if (a.positional.size() != 1) throw StartupError("spots takes one FILE.csv");
  if (!a.Has("--out")) throw StartupError("--out is required");
  const std::string& file = a.positional[0];
  if (!std::ifstream(file)) {
    throw StartupError("cannot open '" + file + "': " + std::strerror(errno));
  }
  { const Output probe(a.Get("--out", "")); }
  return RunSpots(file, a.Get("--out", ""), a.Get("--channel", "CIVNAV_SPOTS"));
}

}  // namespace civnav::import
