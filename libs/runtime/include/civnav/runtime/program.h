// The program runtime every civnav program shares: command line, strict configuration, LCM in and
// out, validation of every message, rejection counters, clean shutdown, the summary line and the
// provenance file.
//
//   PROGRAM --config FILE [--in URL] [--out URL] [--results DIR] [--log-level L] [PROGRAM OPTIONS]
//   PROGRAM --help | --version
//
// Program options. A program declares options of its own in its ProgramSpec (OptionSpec: name,
// value name, help), shown in --help beside the runtime's. An option tied to a config key (e.g.
// civnav-sim's `--seed N` and `[scenario] seed`) overrides that key through Config::Override: the
// node reads the key as usual and gets the option's value, parsed as strictly as the file's, the
// key counts as used, and the provenance file shows the value and its origin. An option with no
// config key is read by the node from Options::values. So a program that wants `--camera FILE`
// ties it to, say, `[camera] file`, and `--laser-plane A,B,C,D` to `[laser] plane`, read with
// Config::GetDoubles(..., 4) (commas are separators); a random program ties `--seed N` to its
// seed.
//
// Configuration. The file is loaded and validated completely (by the runtime's own keys, the
// program's NodeFactory, then Config::CheckAllUsed for typos) before any LCM instance is created.
// The runtime reads two optional keys of its own for every program:
//   [runtime] max_jump_s        how far a utime may lie ahead of the last one of its channel and
//                               source before it is rejected as `jump` (default 86400 s, see below)
//   [runtime] duplicate_window  how many recent messages per channel are remembered to reject
//                               byte-identical repeats as `duplicate` (default 256; 0: no check)
//
// Input. A file:// input (`file://run.lcmlog?speed=0`) is read by the runtime through
// lcm::LogFile (LCM's file provider would stamp each message with a simulated wall clock instead of
// the log's event time): `speed=0` processes the log as fast as it can, `speed=S` (default 1, as in
// LCM) paces it at S times its own event times; the program ends at the log's end. With a live URL
// (UDP multicast) it runs until SIGINT/SIGTERM.
// Every message received on a subscribed channel is either accepted (handed to the node, which did
// not reject it) or rejected once, by the runtime or the node, under one kind:
//   undecodable  does not decode as the channel's type, or not to its exact length
//   nan, size, value  fails Validate() (validate.h)
//   duplicate    byte-identical to one of the last `duplicate_window` messages on its channel
//                (remembered as a 64-bit FNV-1a hash and the length: with 256 remembered, a
//                false match has a chance of about 256 / 2^64 = 1.4e-17 per message)
//   backwards    utime before the last accepted one of the same channel and source
//   jump         utime more than max_jump_s after it; the channel's clock does not move, so one
//                bad stamp cannot turn every later message into `backwards`
//   failed       the node's handler threw
//   (the node's own kinds, through Context::Reject from inside a handler)
// So `in` = `accepted` + `rejected` (`in` counts deliveries: a channel with two subscriptions
// counts each message twice, and each subscription has its own duplicate memory). Items inside
// messages and diagnostics (a spot gated out of a solve, several per message) are not rejections of
// a message: Context::Count counts them, shown apart. Outbound failures (`unpublishable`: an
// invalid message the node tried to publish; `publish_failed`: LCM or the log file refused it) are
// shown apart too.
//
// Output. A `file://PATH?mode=w` (or `mode=a`) output is written by the runtime through
// lcm::LogFile, each event stamped with the event time of the input message that produced it (the
// input log's event time when reading a file:// log, the receive time when live); a source
// (civnav-sim) stamps each event with its message's utime, the scenario clock. Such a log replays
// at its own pace in lcm-logplayer. Any other output URL is published through lcm::LCM; a source
// publishing live is paced on the scenario clock (each message at its utime after the first, 1x,
// as a sensor would send it; SIGINT stops it), so that live receivers are not flooded.
//
// End. End of input or a signal: Node::Finish flushes results, then one summary line goes to
// stdout:
//   displacement-estimator: in 1203, out 2400, rejected 3 (backwards 1, nan 1, undecodable 1),
//   accepted 1200, unsent 0, counted (gated_spot 4), filter_cpu_s=0.41
// (one line; `counted (...)` and the node's key=value fields only when there are any).
//
// Exit status: 0 success; 2 for every usage, configuration or start-up error (bad command line,
// configuration, an uncreatable --results folder, an unopenable URL, a file:// input log that does
// not exist, an exception from Node::Start before any message went in or out); 1 for a failure
// after start (an exception from the node outside a handler, a live LCM provider that fails, or
// any `publish_failed`: the output is incomplete).
//
// Provenance. With --results DIR the runtime writes DIR/provenance.ini: program, version, command
// line, working directory, start and end time (ISO 8601 UTC), exit status, the error if any, the
// summary line, and the configuration as resolved (every key read, defaults included, each with
// its origin; a configuration file named by a key and loaded through Config::LoadReferenced too).
// It is written when the folder is created (end_utc = running) and again at the end.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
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

/// An option a program declares beside the runtime's.
struct OptionSpec {
  std::string name;        ///< "--seed"
  std::string value_name;  ///< "N", for --help
  std::string help;        ///< one line for --help
  std::string section;     ///< the config key the option overrides ("scenario"); empty: none
  std::string key;         ///< ("seed")
};

/// The command-line options.
struct Options {
  std::string config_path;
  std::string in_url;       ///< empty: LCM's default (LCM_DEFAULT_URL or UDP multicast)
  std::string out_url;      ///< empty: LCM's default
  std::string results_dir;  ///< empty: no result files; created when missing
  LogLevel log_level = LogLevel::kInfo;
  std::map<std::string, std::string> values;  ///< program options given, by name ("--seed": "7")
  std::vector<std::string> command_line;      ///< argv as given, for the provenance file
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
  bool reads_input = true;          ///< false for sources (civnav-sim): no --in, ends after Start()
  std::vector<OptionSpec> options;  ///< the program's own options
};

/// The runtime's [runtime] settings.
struct RuntimeSettings {
  // A day: a program fed continuously (live, or a log of one recording) sees gaps of seconds to
  // hours (a sensor outage, a logger restarted overnight, hourly monitoring frames), while the
  // stamps that are really wrong are far beyond it: milliseconds read as microseconds (x1000),
  // a GPS week rollover (19.6 years), a flipped bit 37 or above (>= 38 h). Raise it for logs that
  // span longer pauses.
  double max_jump_s = 86400;
  // Repeats come from a multicast relay or a log merged into itself, within a few messages; 256
  // per channel costs 4 kB and covers bursts of every module of a chain.
  int duplicate_window = 256;
};

/// Reads [runtime] (every key optional, each checked strictly).
RuntimeSettings LoadRuntimeSettings(const Config& config);

/// Counters of one run.
struct Counters {
  uint64_t in = 0;                           ///< messages received on subscribed channels
  uint64_t accepted = 0;                     ///< handed to the node and not rejected by it
  uint64_t out = 0;                          ///< messages published
  std::map<std::string, uint64_t> rejected;  ///< inbound messages, by kind: in = accepted + these
  std::map<std::string, uint64_t> unsent;    ///< outbound failures, by kind
  std::map<std::string, uint64_t> counted;   ///< per-item and diagnostic counts (Context::Count)
  std::vector<std::pair<std::string, std::string>> fields;  ///< the node's key=value, in order
  uint64_t rejected_total() const;
  uint64_t unsent_total() const;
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

/// Runs a program; returns its exit status (0 success, 2 usage, configuration or start-up error,
/// 1 failure after start). Never throws.
int Main(int argc, char** argv, const ProgramSpec& spec, const NodeFactory& factory);

/// Parses the command line. Returns false with *error set on a usage error; sets *exit_now
/// (and prints) for --help/--version.
bool ParseOptions(int argc, char** argv, const ProgramSpec& spec, Options* options, bool* exit_now,
                  std::string* error);
std::string HelpText(const ProgramSpec& spec);
/// For a `file://PATH?mode=w|a` output URL: true, with its path and mode; false for any other URL.
/// Throws std::runtime_error for a file:// URL without mode=w|a or with another option. Tools that
/// write logs themselves (civnav-import) use it to write events at their messages' utimes.
bool ParseFileOutputUrl(const std::string& url, std::string* path, std::string* mode);
/// The project version, with `git describe --always --dirty` of the build when it was a git
/// checkout: "0.1.0 (git 4c9684d)".
const char* Version();

/// The text of a provenance file (see the header comment): `end_utc` empty while running,
/// `summary` empty when the run ended before it started, `error` the failure if any.
std::string ProvenanceText(const ProgramSpec& spec, const Options& options, const Config* config,
                           const std::string& start_utc, const std::string& end_utc,
                           int exit_status, const std::string& summary, const std::string& error);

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
  /// `in` null: the input is handed over through Dispatch (a file:// log). `out_log`, when not
  /// null, receives every published message (a file:// output); else `out`.
  Context(const ProgramSpec& spec, const Options& options,
          std::map<std::string, std::string> channels, lcm::LCM* in, lcm::LCM* out,
          lcm::LogFile* out_log = nullptr, RuntimeSettings settings = {});
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  /// Delivers every valid T arriving on `channel`; invalid ones are counted and skipped.
  template <class T>
  void Subscribe(const std::string& channel, std::function<void(const T&)> handler);

  /// Validates and publishes; an invalid message (NaN, bad length) is counted, logged and not sent.
  template <class T>
  bool Publish(const std::string& channel, const T& msg);

  /// From inside a handler: rejects the message being handled as `kind` (it counts in `rejected`,
  /// not in `accepted`). A message is rejected once: a further Reject of the same message, or a
  /// Reject outside any handler (there is no inbound message then), counts as Count(kind).
  /// Logs the first of each kind (and every one at debug level).
  void Reject(const std::string& kind, const std::string& detail);

  /// Counts an item or a diagnostic of `kind` (a spot gated out of a solve; several per message),
  /// shown in the summary apart from the rejections. Logged like Reject, at info level.
  void Count(const std::string& kind, const std::string& detail);

  /// Sets a `key=value` field appended to the summary line (key: lower case letters, digits and
  /// `_`; value: no whitespace or comma). Setting a key again replaces its value.
  void SetSummaryField(const std::string& key, const std::string& value);
  /// The same with a number, written with 3 significant digits ("0.41", "1.23e+03").
  void SetSummaryField(const std::string& key, double value);

  /// The resolved name of a channel declared in the ProgramSpec.
  const std::string& Channel(const std::string& key) const;
  const Options& options() const { return options_; }
  const Counters& counters() const { return counters_; }

  /// Checks a message's utime against the last accepted one of the same channel and source
  /// (`backwards`, `jump`); rejects and returns false, or moves that clock and returns true.
  bool CheckTime(const std::string& channel, const std::string& source, int64_t utime);

  /// Counts a `publish_failed` (the output refused a message or its final flush).
  void OutputFailed(const std::string& detail);

  /// Hands one event of a file:// input log (read by the runtime, not by LCM's file provider, so
  /// that `event_utime` is the log's own event time) to the subscriptions of its channel.
  void Dispatch(const std::string& channel, void* data, uint32_t size, int64_t event_utime);

 private:
  template <class T>
  class Subscription;
  // The inbound message being handled: opened by a subscription, closed when its handling ends.
  class MessageScope {
   public:
    MessageScope(Context* ctx, int64_t event_utime);
    ~MessageScope();
    MessageScope(const MessageScope&) = delete;
    MessageScope& operator=(const MessageScope&) = delete;

   private:
    Context* ctx_;
  };

  // Checks a message against the last ones `subscriber` received on its channel (`duplicate`).
  bool CheckDuplicate(const void* subscriber, const std::string& channel, const void* data,
                      size_t size);
  void Tally(std::map<std::string, uint64_t>* counts, const std::string& kind,
             const std::string& what, const std::string& detail, LogLevel first_level);
  // The event time of a message published now (see the header comment).
  int64_t EventTime(int64_t msg_utime) const;
  bool PublishBytes(const std::string& channel, int64_t msg_utime);
  // A source publishing live waits for each message's utime on a clock started at its first
  // message; false once a signal asked to stop.
  bool PaceLiveSource(int64_t msg_utime);

  const ProgramSpec& spec_;
  Options options_;
  std::map<std::string, std::string> channels_;
  lcm::LCM* in_;
  lcm::LCM* out_;
  lcm::LogFile* out_log_;
  RuntimeSettings settings_;
  Counters counters_;
  bool in_message_ = false;
  bool message_rejected_ = false;
  int64_t event_utime_ = 0;  // of the message being handled, else of the last one
  bool have_event_ = false;
  bool source_paced_ = false;                           // a live source's clock has started
  int64_t source_first_utime_ = 0;                      // the utime of its first message
  std::chrono::steady_clock::time_point source_start_;  // when it was sent
  std::vector<uint8_t> buffer_;                         // encoded message being published
  std::map<std::pair<std::string, std::string>, int64_t> last_utime_;
  struct Seen {
    uint64_t hash;
    size_t size;
  };
  std::map<std::pair<const void*, std::string>, std::deque<Seen>> seen_;
  std::vector<std::unique_ptr<detail::SubscriptionBase>> subscriptions_;
  std::map<std::string, std::vector<detail::SubscriptionBase*>> by_channel_;
};

template <class T>
class Context::Subscription : public detail::SubscriptionBase {
 public:
  Subscription(Context* ctx, std::function<void(const T&)> handler)
      : ctx_(ctx), handler_(std::move(handler)) {}
  void Handle(const lcm::ReceiveBuffer* rbuf, const std::string& channel) override {
    const MessageScope scope(ctx_, rbuf->recv_utime);
    if (!ctx_->CheckDuplicate(this, channel, rbuf->data, rbuf->data_size)) return;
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
  if (in_ != nullptr)
    in_->subscribe(channel, &detail::SubscriptionBase::Handle,
                   static_cast<detail::SubscriptionBase*>(sub.get()));
  by_channel_[channel].push_back(sub.get());
  subscriptions_.push_back(std::move(sub));
}

template <class T>
bool Context::Publish(const std::string& channel, const T& msg) {
  const std::string why = Validate(msg);
  if (!why.empty()) {
    Tally(&counters_.unsent, "unpublishable", "not published", channel + ": " + why,
          LogLevel::kWarn);
    return false;
  }
  const int size = msg.getEncodedSize();
  buffer_.resize(static_cast<size_t>(size));
  if (msg.encode(buffer_.data(), 0, size) != size) {
    Tally(&counters_.unsent, "unpublishable", "not published",
          channel + ": " + T::getTypeName() + " does not encode", LogLevel::kWarn);
    return false;
  }
  return PublishBytes(channel, msg.utime);
}

}  // namespace civnav::runtime
