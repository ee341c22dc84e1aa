#include "civnav/runtime/program.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <thread>

#include "civnav/core/time.h"

namespace civnav::runtime {
namespace {

std::atomic<bool> g_stop{false};

extern "C" void OnSignal(int /*sig*/) { g_stop.store(true); }

void InstallSignalHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

constexpr int kPollMillis = 100;

// "kind n, kind n" of a count map.
std::string Kinds(const std::map<std::string, uint64_t>& counts) {
  std::string s;
  for (const auto& [kind, count] : counts) {
    s += (s.empty() ? "" : ", ") + kind + " " + std::to_string(count);
  }
  return s;
}

uint64_t Total(const std::map<std::string, uint64_t>& counts) {
  uint64_t n = 0;
  for (const auto& [kind, count] : counts) n += count;
  return n;
}

// A number in %g format with `digits` significant digits.
std::string Number(double x, int digits = 6) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.*g", digits, x);
  return buf;
}

// The fingerprint of a message for the duplicate check. Four independent multiply-xor lanes over
// 8-byte words (a byte-wise FNV-1a takes about 1 ms per 0.9 MB camera image, 3% of a core at
// 30 Hz), the tail byte by byte, then each lane through splitmix64's finaliser and the size mixed
// in. Each step is a bijection of the lane, so no difference in the input is lost on the way.
uint64_t Mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

uint64_t Hash(const void* data, size_t size) {
  constexpr uint64_t kMul = 0x9e3779b97f4a7c15ull;  // odd: multiplying is a bijection
  uint64_t lane[4] = {0x243f6a8885a308d3ull, 0x13198a2e03707344ull, 0xa4093822299f31d0ull,
                      0x082efa98ec4e6c89ull};
  const auto* p = static_cast<const uint8_t*>(data);
  size_t i = 0;
  for (; i + 32 <= size; i += 32) {
    for (int k = 0; k < 4; ++k) {
      uint64_t w;
      std::memcpy(&w, p + i + 8 * k, 8);
      lane[k] = (lane[k] ^ w) * kMul;
      lane[k] ^= lane[k] >> 32;
    }
  }
  for (; i < size; ++i) lane[i & 3] = (lane[i & 3] ^ p[i]) * kMul;
  uint64_t h = Mix64(size);
  for (uint64_t l : lane) h = Mix64(h ^ Mix64(l));
  return h;
}

// A word safe in a shell command line, single-quoted when it needs to be.
std::string ShellQuote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                        "0123456789_-./=:,+@%") == std::string::npos)
    return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// An LCM URL split at its '?' into the part before and its options (a=b&c=d).
struct Url {
  std::string base;
  std::map<std::string, std::string> options;
};
Url SplitUrl(const std::string& url) {
  Url u;
  const auto q = url.find('?');
  u.base = url.substr(0, q);
  if (q == std::string::npos) return u;
  std::stringstream s(url.substr(q + 1));
  std::string item;
  while (std::getline(s, item, '&')) {
    const auto eq = item.find('=');
    u.options[item.substr(0, eq)] = eq == std::string::npos ? "" : item.substr(eq + 1);
  }
  return u;
}

bool IsFileUrl(const std::string& url) { return url.rfind("file://", 0) == 0; }

// The start-up failure of a program: a message to stderr and exit status 2.
struct StartupError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace

RuntimeSettings LoadRuntimeSettings(const Config& config) {
  RuntimeSettings r;
  r.max_jump_s = config.GetDoubleOr("runtime", "max_jump_s", r.max_jump_s, Bounds::Positive());
  r.duplicate_window = static_cast<int>(
      config.GetIntOr("runtime", "duplicate_window", r.duplicate_window, 0, 65536));
  return r;
}

uint64_t Counters::rejected_total() const { return Total(rejected); }
uint64_t Counters::unsent_total() const { return Total(unsent); }

std::string Counters::Summary(const std::string& program) const {
  std::ostringstream s;
  // "in, out, rejected" first, as before accepted and unsent were shown.
  s << program << ": in " << in << ", out " << out << ", rejected " << rejected_total();
  if (!rejected.empty()) s << " (" << Kinds(rejected) << ")";
  s << ", accepted " << accepted << ", unsent " << unsent_total();
  if (!unsent.empty()) s << " (" << Kinds(unsent) << ")";
  if (!counted.empty()) s << ", counted (" << Kinds(counted) << ")";
  for (const auto& [key, value] : fields) s << ", " << key << "=" << value;
  return s.str();
}

std::string HelpText(const ProgramSpec& spec) {
  std::ostringstream s;
  s << "Usage: " << spec.name << " --config FILE" << (spec.reads_input ? " [--in URL]" : "")
    << " [--out URL] [--results DIR] [--log-level L]";
  for (const auto& o : spec.options) s << " [" << o.name << " " << o.value_name << "]";
  s << "\n"
    << "       " << spec.name << " --help | --version\n\n"
    << spec.purpose << "\n\n"
    << "Options:\n"
    << "  --config FILE     configuration (INI); every key is checked, unknown keys are errors\n";
  if (spec.reads_input)
    s << "  --in URL          LCM URL to read, e.g. 'file://run.lcmlog?speed=0' (default: LCM's\n"
         "                    default URL, LCM_DEFAULT_URL or UDP multicast)\n";
  s << "  --out URL         LCM URL to write, e.g. 'file://out.lcmlog?mode=w' (default: LCM's);\n"
    << "                    a file:// log gets the event times of the input (or the scenario)\n"
    << "  --results DIR     write result files (CSV, PNG, provenance.ini) into DIR, created when\n"
    << "                    missing\n"
    << "  --log-level L     error, warn, info (default) or debug\n"
    << "  --help, --version\n";
  if (!spec.options.empty()) {
    s << "\nProgram options:\n";
    for (const auto& o : spec.options) {
      std::string head = "  " + o.name + " " + o.value_name;
      head.resize(std::max<size_t>(head.size() + 1, 20), ' ');
      s << head << o.help;
      if (!o.section.empty()) s << " (overrides [" << o.section << "] " << o.key << ")";
      s << "\n";
    }
  }
  s << "\nRuntime keys (optional, in the [runtime] section):\n"
    << "  max_jump_s = 86400      a utime further ahead of its channel and source is a `jump`\n"
    << "  duplicate_window = 256  recent messages per channel checked for byte-identical repeats\n";
  if (!spec.channels.empty()) {
    s << "\nChannels (names configurable in the [channels] section):\n";
    for (const auto& c : spec.channels) {
      s << "  " << c.key << " = " << c.default_name << "    (" << c.description << ")\n";
    }
  }
  return s.str();
}

bool ParseOptions(int argc, char** argv, const ProgramSpec& spec, Options* options, bool* exit_now,
                  std::string* error) {
  *exit_now = false;
  options->command_line.assign(argv, argv + argc);
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      std::cout << HelpText(spec);
      *exit_now = true;
      return true;
    }
    if (arg == "--version") {
      std::cout << spec.name << " " << Version() << "\n";
      *exit_now = true;
      return true;
    }
    std::string name = arg;
    std::string value;
    bool has_value = false;
    const auto eq = arg.find('=');
    if (arg.rfind("--", 0) == 0 && eq != std::string::npos) {
      name = arg.substr(0, eq);
      value = arg.substr(eq + 1);
      has_value = true;
    }
    std::string* target = nullptr;
    if (name == "--config")
      target = &options->config_path;
    else if (name == "--in" && spec.reads_input)
      target = &options->in_url;
    else if (name == "--out")
      target = &options->out_url;
    else if (name == "--results")
      target = &options->results_dir;
    else if (name == "--log-level")
      target = &value;
    bool program_option = false;
    for (const auto& o : spec.options) {
      if (o.name == name) {
        if (options->values.count(name) != 0) {
          *error = "option " + name + " given twice";
          return false;
        }
        target = &options->values[name];
        program_option = true;
      }
    }
    if (target == nullptr) {
      *error = "unknown option '" + arg + "' (see --help)";
      return false;
    }
    if (!has_value) {
      if (i + 1 >= argc) {
        *error = "option " + name + " needs a value";
        return false;
      }
      value = argv[++i];
    }
    if (value.empty()) {
      *error = "option " + name + " needs a non-empty value";
      return false;
    }
    if (name == "--log-level" && !program_option) {
      try {
        options->log_level = ParseLogLevel(value);
      } catch (const std::exception& e) {
        *error = std::string("--log-level: ") + e.what();
        return false;
      }
    } else {
      *target = value;
    }
  }
  if (options->config_path.empty()) {
    *error = "--config FILE is required (see --help)";
    return false;
  }
  return true;
}

namespace {

// The resolved keys of `config`, section by section in the order first resolved.
void WriteResolved(const Config& config, const std::string& prefix, std::ostringstream* s) {
  const auto resolved = config.Resolved();
  std::vector<std::string> sections;
  for (const auto& r : resolved) {
    if (std::find(sections.begin(), sections.end(), r.section) == sections.end())
      sections.push_back(r.section);
  }
  for (const auto& sec : sections) {
    *s << "\n[" << prefix << (sec.empty() ? "(top level)" : sec) << "]\n";
    for (const auto& r : resolved) {
      if (r.section != sec) continue;
      *s << r.key << " = " << r.value << "  ; " << r.origin;
      if (!r.replaced.empty()) *s << " (overrides " << r.replaced << ")";
      *s << "\n";
    }
  }
}

}  // namespace

std::string ProvenanceText(const ProgramSpec& spec, const Options& options, const Config* config,
                           const std::string& start_utc, const std::string& end_utc,
                           int exit_status, const std::string& summary, const std::string& error) {
  std::ostringstream s;
  std::string command;
  for (const auto& a : options.command_line)
    command += (command.empty() ? "" : " ") + ShellQuote(a);
  std::error_code ec;
  const auto cwd = std::filesystem::current_path(ec);
  s << "; What produced the files in this folder, written by the civnav runtime.\n"
    << "[provenance]\n"
    << "program = " << spec.name << "\n"
    << "version = " << Version() << "\n"
    << "command = " << command << "\n"
    << "working_directory = " << (ec ? std::string("?") : cwd.string()) << "\n"
    << "config = " << options.config_path << "\n"
    << "start_utc = " << start_utc << "\n"
    << "end_utc = " << (end_utc.empty() ? "running" : end_utc) << "\n";
  if (!end_utc.empty()) s << "exit_status = " << exit_status << "\n";
  if (!error.empty()) s << "error = " << error << "\n";
  if (!summary.empty()) s << "summary = " << summary << "\n";
  if (config == nullptr) return s.str();
  s << "\n; The configuration as resolved: every key read, with the value in effect and its "
       "origin\n"
    << "; (a line of " << config->name() << ", the program's default, or a program option).\n";
  WriteResolved(*config, "", &s);
  for (const auto& r : config->Referenced()) {
    s << "\n; " << r.config->name() << ", named by [" << r.section << "] " << r.key
      << ", as resolved (its sections prefixed with its name).\n";
    WriteResolved(*r.config, r.config->name() + ": ", &s);
  }
  return s.str();
}

// ---------------------------------------------------------------------------------------------
Context::Context(const ProgramSpec& spec, const Options& options,
                 std::map<std::string, std::string> channels, lcm::LCM* in, lcm::LCM* out,
                 lcm::LogFile* out_log, RuntimeSettings settings)
    : spec_(spec),
      options_(options),
      channels_(std::move(channels)),
      in_(in),
      out_(out),
      out_log_(out_log),
      settings_(settings) {}

Context::MessageScope::MessageScope(Context* ctx, int64_t event_utime) : ctx_(ctx) {
  ++ctx_->counters_.in;
  ctx_->in_message_ = true;
  ctx_->message_rejected_ = false;
  ctx_->event_utime_ = event_utime;
  ctx_->have_event_ = true;
}

Context::MessageScope::~MessageScope() {
  if (!ctx_->message_rejected_) ++ctx_->counters_.accepted;
  ctx_->in_message_ = false;
}

void Context::Tally(std::map<std::string, uint64_t>* counts, const std::string& kind,
                    const std::string& what, const std::string& detail, LogLevel first_level) {
  const uint64_t n = ++(*counts)[kind];
  if (n == 1) {
    Log(first_level, spec_.name + ": " + what + " (" + kind + "): " + detail +
                         " (further ones of this kind are counted, shown at debug level)");
  } else {
    LogDebug(spec_.name + ": " + what + " (" + kind + "): " + detail);
  }
}

void Context::Reject(const std::string& kind, const std::string& detail) {
  if (!in_message_ || message_rejected_) {
    Count(kind, detail);
    return;
  }
  message_rejected_ = true;
  Tally(&counters_.rejected, kind, "rejected", detail, LogLevel::kWarn);
}

void Context::Count(const std::string& kind, const std::string& detail) {
  Tally(&counters_.counted, kind, "counted", detail, LogLevel::kInfo);
}

void Context::SetSummaryField(const std::string& key, const std::string& value) {
  if (key.empty() ||
      key.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_") != std::string::npos)
    throw std::invalid_argument("summary field key '" + key + "' is not lower_case_with_digits");
  if (value.empty() || value.find_first_of(" \t\r\n,") != std::string::npos)
    throw std::invalid_argument("summary field " + key + ": value '" + value +
                                "' is empty or holds whitespace or a comma");
  for (auto& [k, v] : counters_.fields) {
    if (k == key) {
      v = value;
      return;
    }
  }
  counters_.fields.emplace_back(key, value);
}

void Context::SetSummaryField(const std::string& key, double value) {
  SetSummaryField(key, Number(value, 3));
}

const std::string& Context::Channel(const std::string& key) const {
  const auto it = channels_.find(key);
  if (it == channels_.end())
    throw std::logic_error(spec_.name + ": channel key '" + key + "' is not declared");
  return it->second;
}

bool Context::CheckDuplicate(const void* subscriber, const std::string& channel, const void* data,
                             size_t size) {
  if (settings_.duplicate_window <= 0) return true;
  const Seen seen{Hash(data, size), size};
  auto& recent = seen_[{subscriber, channel}];
  for (const auto& r : recent) {
    if (r.hash == seen.hash && r.size == seen.size) {
      Reject("duplicate", channel + ": a " + std::to_string(size) +
                              "-byte message identical to one of the last " +
                              std::to_string(recent.size()) + " on this channel");
      return false;
    }
  }
  recent.push_back(seen);
  if (recent.size() > static_cast<size_t>(settings_.duplicate_window)) recent.pop_front();
  return true;
}

bool Context::CheckTime(const std::string& channel, const std::string& source, int64_t utime) {
  auto [it, inserted] = last_utime_.try_emplace({channel, source}, utime);
  if (inserted) return true;
  if (utime < it->second) {
    Reject("backwards", channel + " from '" + source + "': utime " + std::to_string(utime) +
                            " is before the previous " + std::to_string(it->second));
    return false;
  }
  // In double: a difference of two int64 may overflow.
  const double ahead_s = (static_cast<double>(utime) - static_cast<double>(it->second)) * 1e-6;
  if (ahead_s > settings_.max_jump_s) {
    Reject("jump", channel + " from '" + source + "': utime " + std::to_string(utime) + " is " +
                       Number(ahead_s) + " s after the previous " + std::to_string(it->second) +
                       ", beyond [runtime] max_jump_s = " + Number(settings_.max_jump_s));
    return false;
  }
  it->second = utime;
  return true;
}

void Context::Dispatch(const std::string& channel, void* data, uint32_t size, int64_t event_utime) {
  const auto it = by_channel_.find(channel);
  if (it == by_channel_.end()) return;
  lcm::ReceiveBuffer rbuf{};
  rbuf.data = data;
  rbuf.data_size = size;
  rbuf.recv_utime = event_utime;
  for (auto* sub : it->second) sub->Handle(&rbuf, channel);
}

void Context::OutputFailed(const std::string& detail) {
  Tally(&counters_.unsent, "publish_failed", "not published", detail, LogLevel::kError);
}

int64_t Context::EventTime(int64_t msg_utime) const {
  if (!spec_.reads_input) return msg_utime;  // a source: the scenario clock
  return have_event_ ? event_utime_ : msg_utime;
}

bool Context::PaceLiveSource(int64_t msg_utime) {
  if (spec_.reads_input || out_log_ != nullptr) return true;
  using Clock = std::chrono::steady_clock;
  if (!source_paced_) {
    source_paced_ = true;
    source_first_utime_ = msg_utime;
    source_start_ = Clock::now();
  }
  if (msg_utime > source_first_utime_) {
    const Clock::time_point due =
        source_start_ + std::chrono::microseconds(msg_utime - source_first_utime_);
    while (!g_stop.load() && Clock::now() < due)
      std::this_thread::sleep_for(
          std::min<Clock::duration>(due - Clock::now(), std::chrono::milliseconds(kPollMillis)));
  }
  return !g_stop.load();
}

bool Context::PublishBytes(const std::string& channel, int64_t msg_utime) {
  if (!PaceLiveSource(msg_utime)) return false;  // stopped by a signal
  int rc = 0;
  if (out_log_ != nullptr) {
    lcm::LogEvent ev{};
    ev.timestamp = EventTime(msg_utime);
    ev.channel = channel;
    ev.datalen = static_cast<int32_t>(buffer_.size());
    ev.data = buffer_.data();
    rc = out_log_->writeEvent(&ev);
  } else {
    rc = out_->publish(channel, buffer_.data(), static_cast<unsigned int>(buffer_.size()));
  }
  if (rc != 0) {
    OutputFailed(channel +
                 (out_log_ != nullptr ? ": writing the log failed" : ": lcm publish failed"));
    return false;
  }
  ++counters_.out;
  return true;
}

// ---------------------------------------------------------------------------------------------
namespace {

StartupError UnknownUrlOption(const std::string& url, const std::string& option,
                              const std::string& how, const std::string& known) {
  return StartupError("URL '" + url + "': option '" + option + "' is not one of a log " + how +
                      " by civnav (" + known + ")");
}

}  // namespace

bool ParseFileOutputUrl(const std::string& url, std::string* path, std::string* mode) {
  if (!IsFileUrl(url)) return false;
  const Url u = SplitUrl(url);
  mode->clear();
  for (const auto& [key, value] : u.options) {
    if (key != "mode") throw UnknownUrlOption(url, key, "written", "mode=w or mode=a only");
    *mode = value;
  }
  if (*mode != "w" && *mode != "a")
    throw StartupError("output URL '" + url + "': a file:// output needs ?mode=w or ?mode=a");
  *path = u.base.substr(7);
  return true;
}

namespace {

StartupError BadUrlSpeed(const std::string& url, const std::string& speed) {
  return StartupError("input URL '" + url + "': speed '" + speed + "' is not a number >= 0");
}

// The output: a log the runtime writes itself, or an LCM instance.
struct Output {
  std::unique_ptr<lcm::LogFile> log;
  std::unique_ptr<lcm::LCM> lcm;
};

Output OpenOutput(const std::string& url) {
  Output o;
  std::string path, mode;
  if (ParseFileOutputUrl(url, &path, &mode)) {
    o.log = std::make_unique<lcm::LogFile>(path, mode);
    if (!o.log->good())
      throw StartupError("cannot open output log '" + path + "': " + std::strerror(errno));
    return o;
  }
  o.lcm = std::make_unique<lcm::LCM>(url);
  if (!o.lcm->good()) throw StartupError("cannot open output LCM URL '" + url + "'");
  return o;
}

// A file:// input log, read by the runtime.
struct InputLog {
  std::unique_ptr<lcm::LogFile> log;
  std::string path;
  double speed = 1.0;  // LCM's default; 0: as fast as possible
};

InputLog OpenInputLog(const std::string& url) {
  InputLog in;
  const Url u = SplitUrl(url);
  in.path = u.base.substr(7);
  for (const auto& [key, value] : u.options) {
    if (key == "speed") {
      char* end = nullptr;
      in.speed = std::strtod(value.c_str(), &end);
      if (value.empty() || *end != '\0' || !(in.speed >= 0) || !std::isfinite(in.speed))
        throw BadUrlSpeed(url, value);
    } else if (key == "mode") {
      if (value != "r")
        throw StartupError("input URL '" + url + "': a file:// input is read (mode=r)");
    } else {
      throw UnknownUrlOption(url, key, "read", "speed, mode=r");
    }
  }
  // lcm::LogFile reports nothing but good(): probe the file for the reason.
  std::ifstream probe(in.path, std::ios::binary);
  if (!probe)
    throw StartupError("cannot open input log '" + in.path + "': " + std::strerror(errno));
  if (std::filesystem::is_directory(in.path))
    throw StartupError("cannot open input log '" + in.path + "': is a directory");
  in.log = std::make_unique<lcm::LogFile>(in.path, "r");
  if (!in.log->good()) throw StartupError("cannot open input log '" + in.path + "'");
  return in;
}

std::unique_ptr<lcm::LCM> OpenLiveInput(const std::string& url) {
  auto in = std::make_unique<lcm::LCM>(url);
  if (!in->good()) throw StartupError("cannot open input LCM URL '" + url + "'");
  return in;
}

// Plays a log into the context, paced by its event times at `speed` (0: at once), until its end
// or a signal.
void PlayLog(const InputLog& in, Context* ctx) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = Clock::now();
  int64_t first = 0;
  bool have_first = false;
  while (!g_stop.load()) {
    const lcm::LogEvent* ev = in.log->readNextEvent();
    if (ev == nullptr) {
      if (!std::feof(in.log->getFilePtr()))
        LogWarn("input log '" + in.path + "' ends in a damaged event; read up to it");
      return;
    }
    if (!have_first) {
      first = ev->timestamp;
      have_first = true;
    }
    if (in.speed > 0 && ev->timestamp > first) {
      const auto due = start + std::chrono::microseconds(static_cast<int64_t>(
                                   static_cast<double>(ev->timestamp - first) / in.speed));
      // In short sleeps, so that a signal is seen within 100 ms.
      while (!g_stop.load() && Clock::now() < due)
        std::this_thread::sleep_for(
            std::min<Clock::duration>(due - Clock::now(), std::chrono::milliseconds(kPollMillis)));
    }
    if (g_stop.load()) return;
    ctx->Dispatch(ev->channel, ev->data, static_cast<uint32_t>(ev->datalen), ev->timestamp);
  }
}

void WriteProvenance(const std::string& dir, const std::string& text) {
  const auto path = std::filesystem::path(dir) / "provenance.ini";
  std::ofstream f(path);
  f << text;
  f.flush();
  if (!f) throw std::runtime_error("cannot write " + path.string());
}

}  // namespace

int Main(int argc, char** argv, const ProgramSpec& spec, const NodeFactory& factory) {
  const std::string start_utc = UtimeToIso8601(NowUtime());
  // Signals first: a SIGINT or SIGTERM during start-up is honoured once the loop begins (it ends
  // at once, with the summary), instead of being lost (a background job of a non-interactive
  // shell starts with SIGINT ignored) or killing the program before it says anything.
  g_stop.store(false);
  InstallSignalHandlers();
  Options options;
  try {
    bool exit_now = false;
    std::string error;
    if (!ParseOptions(argc, argv, spec, &options, &exit_now, &error)) {
      std::cerr << spec.name << ": " << error << "\n";
      return 2;
    }
    if (exit_now) return 0;
    SetLogLevel(options.log_level);
  } catch (const std::exception& e) {
    std::cerr << spec.name << ": " << e.what() << "\n";
    return 2;
  }

  // Configuration first, completely, before any LCM instance exists.
  std::unique_ptr<Node> node;
  std::map<std::string, std::string> channels;
  std::optional<Config> config;
  RuntimeSettings settings;
  try {
    config.emplace(Config::FromFile(options.config_path));
    for (const auto& o : spec.options) {
      const auto v = options.values.find(o.name);
      if (!o.section.empty() && v != options.values.end())
        config->Override(o.section, o.key, v->second, o.name);
    }
    settings = LoadRuntimeSettings(*config);
    for (const auto& c : spec.channels) {
      const std::string name = config->GetStringOr("channels", c.key, c.default_name);
      // LCM reads a subscribed channel as a regular expression: plain names only, so that a
      // program never subscribes to more than it says (its own output, say).
      if (name.find_first_not_of(
              "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-") !=
          std::string::npos)
        config->Fail("channels", c.key,
                     "'" + name + "' is not a plain channel name (letters, digits, _ and - only)");
      channels[c.key] = name;
    }
    node = factory(*config, options);
    config->CheckAllUsed();
  } catch (const ConfigError& e) {
    std::cerr << spec.name << ": configuration error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << spec.name << ": " << e.what() << "\n";
    return 2;
  }

  // Start-up: the results folder, then LCM in and out.
  Output out;
  std::unique_ptr<lcm::LCM> in;
  lcm::LCM* in_ptr = nullptr;  // a live input
  InputLog in_log;             // or a file:// one
  bool provenance = false;     // provenance.ini written
  try {
    if (!options.results_dir.empty()) {
      std::error_code ec;
      std::filesystem::create_directories(options.results_dir, ec);
      if (ec || !std::filesystem::is_directory(options.results_dir))
        throw StartupError("cannot create results folder '" + options.results_dir +
                           "': " + (ec ? ec.message() : "not a directory"));
      WriteProvenance(options.results_dir,
                      ProvenanceText(spec, options, &*config, start_utc, "", 0, "", ""));
      provenance = true;
    }
    out = OpenOutput(options.out_url);
    if (spec.reads_input) {
      if (IsFileUrl(options.in_url)) {
        in_log = OpenInputLog(options.in_url);
      } else if (out.lcm && options.in_url == options.out_url) {
        in_ptr = out.lcm.get();  // one LCM instance serves both directions
      } else {
        in = OpenLiveInput(options.in_url);
        in_ptr = in.get();
      }
    }
  } catch (const std::exception& e) {
    std::cerr << spec.name << ": " << e.what() << "\n";
    if (provenance) {
      try {
        WriteProvenance(options.results_dir,
                        ProvenanceText(spec, options, &*config, start_utc,
                                       UtimeToIso8601(NowUtime()), 2, "", e.what()));
      } catch (const std::exception&) {  // the start-up error is the one to report
      }
    }
    return 2;
  }

  Context ctx(spec, options, channels, in_ptr, out.lcm.get(), out.log.get(), settings);
  int status = 0;
  std::string error;
  bool started = false;
  try {
    node->Start(ctx);
    started = true;
    if (in_log.log) {
      PlayLog(in_log, &ctx);
    } else if (in_ptr != nullptr) {
      while (!g_stop.load()) {
        const int r = in_ptr->handleTimeout(kPollMillis);
        if (r < 0) {
          if (g_stop.load()) break;  // the signal interrupted the wait
          throw std::runtime_error("receiving from '" + options.in_url + "' failed");
        }
        if (r == 0) node->Idle(ctx);
      }
    }
    node->Finish(ctx);
  } catch (const std::exception& e) {
    std::cerr << spec.name << ": " << e.what() << "\n";
    error = e.what();
    // Before anything went in or out, a failing Start is a start-up error.
    const bool nothing_yet = ctx.counters().in == 0 && ctx.counters().out == 0;
    status = !started && nothing_yet ? 2 : 1;
  }
  if (out.log && std::fflush(out.log->getFilePtr()) != 0)
    ctx.OutputFailed("flushing the output log failed: " + std::string(std::strerror(errno)));
  if (status == 0 && ctx.counters().unsent.count("publish_failed") != 0) {
    error = "the output is incomplete (publish_failed)";
    std::cerr << spec.name << ": " << error << "\n";
    status = 1;
  }
  if (out.log) out.log.reset();  // closes the log before the summary: it is complete now
  const std::string summary = ctx.counters().Summary(spec.name);
  std::cout << summary << std::endl;
  if (!options.results_dir.empty()) {
    try {
      WriteProvenance(options.results_dir,
                      ProvenanceText(spec, options, &*config, start_utc, UtimeToIso8601(NowUtime()),
                                     status, summary, error));
    } catch (const std::exception& e) {
      std::cerr << spec.name << ": " << e.what() << "\n";
      if (status == 0) status = 1;
    }
  }
  return status;
}

}  // namespace civnav::runtime
