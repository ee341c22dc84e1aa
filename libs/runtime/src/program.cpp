#include "civnav/runtime/program.h"

#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <sstream>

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

}  // namespace

const char* Version() { return CIVNAV_VERSION; }

uint64_t Counters::rejected_total() const {
  uint64_t n = 0;
  for (const auto& [kind, count] : rejected) n += count;
  return n;
}

std::string Counters::Summary(const std::string& program) const {
  std::ostringstream s;
  s << program << ": in " << in << ", out " << out << ", rejected " << rejected_total();
  if (!rejected.empty()) {
    s << " (";
    bool first = true;
    for (const auto& [kind, count] : rejected) {
      s << (first ? "" : ", ") << kind << " " << count;
      first = false;
    }
    s << ")";
  }
  return s.str();
}

std::string HelpText(const ProgramSpec& spec) {
  std::ostringstream s;
  s << "Usage: " << spec.name << " --config FILE" << (spec.reads_input ? " [--in URL]" : "")
    << " [--out URL] [--results DIR] [--log-level L]\n"
    << "       " << spec.name << " --help | --version\n\n"
    << spec.purpose << "\n\n"
    << "Options:\n"
    << "  --config FILE     configuration (INI); every key is checked, unknown keys are errors\n";
  if (spec.reads_input)
    s << "  --in URL          LCM URL to read, e.g. 'file://run.lcmlog?speed=0' (default: LCM's\n"
         "                    default URL, LCM_DEFAULT_URL or UDP multicast)\n";
  s << "  --out URL         LCM URL to write, e.g. 'file://out.lcmlog?mode=w' (default: LCM's)\n"
    << "  --results DIR     write result files (CSV, PNG) into DIR, created when missing\n"
    << "  --log-level L     error, warn, info (default) or debug\n"
    << "  --help, --version\n";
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
    if (name == "--log-level") {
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

Context::Context(const ProgramSpec& spec, const Options& options,
                 std::map<std::string, std::string> channels, lcm::LCM* in, lcm::LCM* out)
    : spec_(spec), options_(options), channels_(std::move(channels)), in_(in), out_(out) {}

void Context::Reject(const std::string& kind, const std::string& detail) {
  const uint64_t n = ++counters_.rejected[kind];
  if (n == 1) {
    LogWarn(spec_.name + ": rejected (" + kind + "): " + detail +
            " (further rejections of this kind are counted, shown at debug level)");
  } else {
    LogDebug(spec_.name + ": rejected (" + kind + "): " + detail);
  }
}

const std::string& Context::Channel(const std::string& key) const {
  const auto it = channels_.find(key);
  if (it == channels_.end())
    throw std::logic_error(spec_.name + ": channel key '" + key + "' is not declared");
  return it->second;
}

bool Context::CheckTime(const std::string& channel, const std::string& source, int64_t utime) {
  auto [it, inserted] = last_utime_.try_emplace({channel, source}, utime);
  if (!inserted) {
    if (utime < it->second) {
      Reject("backwards", channel + " from '" + source + "': utime " + std::to_string(utime) +
                              " is before the previous " + std::to_string(it->second));
      return false;
    }
    it->second = utime;
  }
  return true;
}

int Main(int argc, char** argv, const ProgramSpec& spec, const NodeFactory& factory) {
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
  try {
    const Config config = Config::FromFile(options.config_path);
    for (const auto& c : spec.channels) {
      const std::string name = config.GetStringOr("channels", c.key, c.default_name);
      // LCM reads a subscribed channel as a regular expression: plain names only, so that a
      // program never subscribes to more than it says (its own output, say).
      if (name.find_first_not_of(
              "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-") !=
          std::string::npos)
        config.Fail("channels", c.key,
                    "'" + name + "' is not a plain channel name (letters, digits, _ and - only)");
      channels[c.key] = name;
    }
    node = factory(config, options);
    config.CheckAllUsed();
  } catch (const ConfigError& e) {
    std::cerr << spec.name << ": configuration error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << spec.name << ": " << e.what() << "\n";
    return 2;
  }

  if (!options.results_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(options.results_dir, ec);
    if (ec) {
      std::cerr << spec.name << ": cannot create results folder '" << options.results_dir
                << "': " << ec.message() << "\n";
      return 1;
    }
  }

  std::unique_ptr<lcm::LCM> in;
  std::unique_ptr<lcm::LCM> out = std::make_unique<lcm::LCM>(options.out_url);
  if (!out->good()) {
    std::cerr << spec.name << ": cannot open output LCM URL '" << options.out_url << "'\n";
    return 1;
  }
  lcm::LCM* in_ptr = out.get();
  if (spec.reads_input &&
      !(options.in_url == options.out_url && options.in_url.rfind("file://", 0) != 0)) {
    in = std::make_unique<lcm::LCM>(options.in_url);
    if (!in->good()) {
      std::cerr << spec.name << ": cannot open input LCM URL '" << options.in_url << "'\n";
      return 1;
    }
    in_ptr = in.get();
  }

  g_stop.store(false);
  InstallSignalHandlers();
  Context ctx(spec, options, channels, in_ptr, out.get());
  int status = 0;
  try {
    node->Start(ctx);
    if (spec.reads_input) {
      while (!g_stop.load()) {
        const int r = in_ptr->handleTimeout(kPollMillis);
        if (r < 0) break;  // end of a file:// log (or a dead provider)
        if (r == 0) node->Idle(ctx);
      }
    }
    node->Finish(ctx);
  } catch (const std::exception& e) {
    std::cerr << spec.name << ": " << e.what() << "\n";
    status = 1;
  }
  std::cout << ctx.counters().Summary(spec.name) << std::endl;
  return status;
}

}  // namespace civnav::runtime
