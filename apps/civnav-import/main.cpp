// civnav-import: converts other tools' files into civnav messages (no config needed).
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
#include <lcm/lcm-cpp.hpp>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <optional>

#include "civnav/core/csv.h"
#include "civnav/displacement/solver.h"
#include "civnav/runtime/program.h"

namespace {

// Writes messages to a log file (a plain path or a file://PATH?mode=w|a URL), each event stamped
// with its message's utime, or publishes them to any other LCM URL.
class Output {
 public:
  explicit Output(const std::string& target) {
    std::string path = target;
    std::string mode = "w";
    const bool file_url = civnav::runtime::ParseFileOutputUrl(target, &path, &mode);
    if (!file_url && target.find("://") != std::string::npos) {
      lcm_ = std::make_unique<lcm::LCM>(target);
      if (!lcm_->good()) throw std::runtime_error("cannot open LCM URL '" + target + "'");
    } else {
      log_ = std::make_unique<lcm::LogFile>(path, mode);
      if (!log_->good()) throw std::runtime_error("cannot write log file '" + path + "'");
    }
  }
  template <class T>
  void Write(const std::string& channel, const T& msg) {
    if (lcm_) {
      lcm_->publish(channel, &msg);
      return;
    }
    buffer_.resize(static_cast<size_t>(msg.getEncodedSize()));
    msg.encode(buffer_.data(), 0, static_cast<int>(buffer_.size()));
    lcm::LogEvent ev{};
    ev.timestamp = msg.utime;
    ev.channel = channel;
    ev.datalen = static_cast<int32_t>(buffer_.size());
    ev.data = buffer_.data();
    if (log_->writeEvent(&ev) != 0) throw std::runtime_error("log write failed");
  }

 private:
  std::unique_ptr<lcm::LCM> lcm_;
  std::unique_ptr<lcm::LogFile> log_;
  std::vector<uint8_t> buffer_;
};

// Two screens, each lit by at most 8 lasers of the other station.
constexpr size_t kMaxSpotsPerMessage = 16;

bool ParseInt(const std::string& s, long long* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  *v = std::strtoll(s.c_str(), &end, 10);
  return errno == 0 && end == s.c_str() + s.size();
}

bool ParseReal(const std::string& s, double* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  *v = std::strtod(s.c_str(), &end);
  return errno == 0 && end == s.c_str() + s.size() && std::isfinite(*v);
}

int ImportSpots(const std::string& path, const std::string& out_target,
                const std::string& channel) {
  civnav::CsvReader csv(path);
  const char* const names[6] = {"utime", "module", "screen", "laser", "u_m", "v_m"};
  int col[6];
  for (int i = 0; i < 6; ++i) {
    col[i] = csv.Column(names[i]);
    if (col[i] < 0) {
      std::cerr << "civnav-import: " << path << ": header lacks column '" << names[i]
                << "' (expected utime,module,screen,laser,u_m,v_m)\n";
      return 2;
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

int main(int argc, char** argv) {
  const std::string usage =
      "Usage: civnav-import spots FILE.csv --out URL|PATH [--channel NAME]\n"
      "  spots   CSV with header utime,module,screen,laser,u_m,v_m[,sigma_m] -> laser_spots_t\n"
      "          (default channel CIVNAV_SPOTS)\n"
      "  --out   an LCM URL (file://x.lcmlog?mode=w, udpm://...) or a plain path (an LCM log)\n";
  if (argc >= 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
    std::cout << usage;
    return 0;
  }
  if (argc >= 2 && std::string(argv[1]) == "--version") {
    std::cout << "civnav-import " << civnav::runtime::Version() << "\n";
    return 0;
  }
  if (argc < 3) {
    std::cerr << usage;
    return 2;
  }
  const std::string format = argv[1];
  const std::string file = argv[2];
  std::string out, channel = "CIVNAV_SPOTS";
  for (int i = 3; i < argc; ++i) {
    const std::string a = argv[i];
    if ((a == "--out" || a == "--channel") && i + 1 < argc) {
      (a == "--out" ? out : channel) = argv[++i];
    } else {
      std::cerr << "civnav-import: bad option '" << a << "'\n" << usage;
      return 2;
    }
  }
  if (format != "spots") {
    std::cerr << "civnav-import: unknown format '" << format << "' (known: spots)\n";
    return 2;
  }
  if (out.empty()) {
    std::cerr << "civnav-import: --out is required\n" << usage;
    return 2;
  }
  // Start-up errors (exit status 2, as for every civnav program): an unreadable input, an output
  // that cannot be opened. A failure while importing is 1.
  if (!std::ifstream(file)) {
    std::cerr << "civnav-import: cannot open '" << file << "': " << std::strerror(errno) << "\n";
    return 2;
  }
  try {
    const Output probe(out);
  } catch (const std::exception& e) {
    std::cerr << "civnav-import: cannot open output '" << out << "': " << e.what() << "\n";
    return 2;
  }
  try {
    return ImportSpots(file, out, channel);
  } catch (const std::exception& e) {
    std::cerr << "civnav-import: " << e.what() << "\n";
    return 1;
  }
}
