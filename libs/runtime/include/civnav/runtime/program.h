// The program runtime every civnav program shares: command line, strict configuration, LCM in and
// out, validation of every message, rejection counters, clean shutdown and the summary line.
//
//   PROGRAM --config FILE [--in URL] [--out URL] [--results DIR] [--log-level L]
//   PROGRAM --help | --version
//
// The configuration is loaded and validated completely (by the program's NodeFactory, then
// Config::CheckAllUsed for typos) before any LCM instance is created. With a file:// input
// (`file://run.lcmlog?speed=0`) the program processes the log as fast as it can and ends at its
// end; with a live URL (UDP multicast) it runs until SIGINT/SIGTERM. Both end the same way:
// Node::Finish flushes results, then one summary line goes to stdout:
//   displacement-estimator: in 1200, out 2400, rejected 3 (backwards 1, nan 1, undecodable 1)
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "civnav/core/config.h"
#include "civnav/core/log.h"
#include "civnav/runtime/validate.h"

namespace civnav::runtime {

/// The common command-line options.
struct Options {
  std::string config_path;
  std::string in_url;       ///< empty: LCM's default (LCM_DEFAULT_URL or UDP multicast)
  std::string out_url;      ///< empty: LCM's default
  std::string results_dir;  ///< empty: no result files; created when missing
  LogLevel log_level = LogLevel::kInfo;
};

/// A channel a program reads or writes; its name is configurable in the [channels] section.
struct ChannelSpec {
  std::string key;           ///< key in [channels], e.g. "spots"
  std::string default_name;  ///< e.g. "CIVNAV_SPOTS"
  std::string description;   ///< for --help, e.g. "in: laser_spots_t"
};

/// What a program is, for --help and the summary line.
struct ProgramSpec {
  std::string name;     ///< e.g. "displacement-estimator"
  std::string purpose;  ///< one paragraph for --help
  std::vector<ChannelSpec> channels;
  bool reads_input = true;  ///< false for sources (civnav-sim): no --in, ends after Start()
};

/// Counters of one run.
struct Counters {
  uint64_t in = 0;
  uint64_t out = 0;
  std::map<std::string, uint64_t> rejected;  ///< by kind
  uint64_t rejected_total() const;
  std::string Summary(const std::string& program) const;
};

class Context;

/// A program's logic between the runtime and its libraries.
class Node {
 public:
  virtual ~Node() = default;
  /// Subscribe here (and, for sources, publish everything).
  virtual void Start(Context& ctx) = 0;
  /// Called when no message arrived within the poll period (live input only).
  virtual void Idle(Context& /*ctx*/) {}
  /// End of input or a signal: flush pending work and write results.
  virtual void Finish(Context& /*ctx*/) {}
};

using NodeFactory = std::function<std::unique_ptr<Node>(const Config&, const Options&)>;

/// Runs a program; returns its exit status (0 success, 2 usage or configuration error,
/// 1 runtime failure). Never throws.
int Main(int argc, char** argv, const ProgramSpec& spec, const NodeFactory& factory);

/// Parses the command line. Returns false with *error set on a usage error; sets *exit_now
/// (and prints) for --help/--version.
bool ParseOptions(int argc, char** argv, const ProgramSpec& spec, Options* options, bool* exit_now,
                  std::string* error);
std::string HelpText(const ProgramSpec& spec);
const char* Version();

namespace detail {
class SubscriptionBase {
 public:
  virtual ~SubscriptionBase() = default;
  virtual void Handle(const lcm::ReceiveBuffer* rbuf, const std::string& channel) = 0;
};
}  // namespace detail

/// What a Node sees while it runs.
class Context {
 public:
  Context(const ProgramSpec& spec, const Options& options,
          std::map<std::string, std::string> channels, lcm::LCM* in, lcm::LCM* out);
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  /// Delivers every valid T arriving on `channel`; invalid ones are counted and skipped.
  template <class T>
  void Subscribe(const std::string& channel, std::function<void(const T&)> handler);

  /// Validates and publishes; an invalid message (NaN, bad length) is counted, logged and not sent.
  template <class T>
  bool Publish(const std::string& channel, const T& msg);

  /// Counts a rejection of `kind`, logging the first of each kind (and every one at debug level).
  void Reject(const std::string& kind, const std::string& detail);

  /// The resolved name of a channel declared in the ProgramSpec.
  const std::string& Channel(const std::string& key) const;
  const Options& options() const { return options_; }
  const Counters& counters() const { return counters_; }

  /// Checks a message's utime against the last one from the same channel and source.
  bool CheckTime(const std::string& channel, const std::string& source, int64_t utime);

 private:
  template <class T>
  class Subscription;

  const ProgramSpec& spec_;
  Options options_;
  std::map<std::string, std::string> channels_;
  lcm::LCM* in_;
  lcm::LCM* out_;
  Counters counters_;
  std::map<std::string, bool> logged_kinds_;
  std::map<std::pair<std::string, std::string>, int64_t> last_utime_;
  std::vector<std::unique_ptr<detail::SubscriptionBase>> subscriptions_;
};

template <class T>
class Context::Subscription : public detail::SubscriptionBase {
 public:
  Subscription(Context* ctx, std::function<void(const T&)> handler)
      : ctx_(ctx), handler_(std::move(handler)) {}
  void Handle(const lcm::ReceiveBuffer* rbuf, const std::string& channel) override {
    ++ctx_->counters_.in;
    int used = -1;
    try {
      used = msg_.decode(rbuf->data, 0, static_cast<int>(rbuf->data_size));
    } catch (const std::exception& e) {
      used = -1;
    }
    if (used < 0 || static_cast<uint32_t>(used) != rbuf->data_size) {
      ctx_->Reject("undecodable", channel + ": " + std::to_string(rbuf->data_size) +
                                      "-byte message does not decode as " + T::getTypeName());
      return;
    }
    const std::string why = Validate(msg_);
    if (!why.empty()) {
      ctx_->Reject(RejectionKind(why), channel + ": " + why);
      return;
    }
    if (!ctx_->CheckTime(channel, msg_.source, msg_.utime)) return;
    try {
      handler_(msg_);
    } catch (const std::exception& e) {
      ctx_->Reject("failed", channel + ": " + e.what());
    }
  }

 private:
  Context* ctx_;
  std::function<void(const T&)> handler_;
  T msg_;  // reused: its vectors keep their capacity between messages
};

template <class T>
void Context::Subscribe(const std::string& channel, std::function<void(const T&)> handler) {
  auto sub = std::make_unique<Subscription<T>>(this, std::move(handler));
  in_->subscribe(channel, &detail::SubscriptionBase::Handle,
                 static_cast<detail::SubscriptionBase*>(sub.get()));
  subscriptions_.push_back(std::move(sub));
}

template <class T>
bool Context::Publish(const std::string& channel, const T& msg) {
  const std::string why = Validate(msg);
  if (!why.empty()) {
    Reject("unpublishable", channel + ": " + why);
    return false;
  }
  if (out_->publish(channel, &msg) != 0) {
    Reject("publish_failed", channel + ": lcm publish failed");
    return false;
  }
  ++counters_.out;
  return true;
}

}  // namespace civnav::runtime
