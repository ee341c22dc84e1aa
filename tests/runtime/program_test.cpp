// The program runtime end to end through LCM's file provider: a log with good, corrupt, truncated,
// NaN-carrying and time-reversed messages is processed to its end, the bad ones counted by kind.
#include "civnav/runtime/program.h"

#include "runtime_test_util.h"

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <filesystem>
#include <fstream>
#include <limits>

namespace civnav::runtime {
namespace {

using testing::Append;
using testing::Encode;
using testing::Spots;
using testing::TempDir;
using testing::WriteFile;
namespace fs = std::filesystem;

// Echoes every spot message as a displacement_t carrying its utime.
Counters g_counters;
std::vector<int64_t> g_seen;
class EchoNode : public Node {
 public:
  void Start(Context& ctx) override {
    ctx.Subscribe<laser_spots_t>(ctx.Channel("spots"), [&ctx](const laser_spots_t& m) {
      g_seen.push_back(m.utime);
      displacement_t d{};
      d.utime = m.utime;
      d.source = "echo";
      ctx.Publish(ctx.Channel("out"), d);
      if (m.utime == 4000) {  // a NaN result must never be published
        d.pose[0] = std::numeric_limits<double>::quiet_NaN();
        EXPECT_FALSE(ctx.Publish(ctx.Channel("out"), d));
      }
    });
  }
  void Finish(Context& ctx) override { g_counters = ctx.counters(); }
};

const ProgramSpec kSpec{
    "echo", "test echo", {{"spots", "SPOTS", "in"}, {"out", "OUT", "out"}}, true, {}};

int RunMain(const std::vector<std::string>& args) {
  return testing::RunMain(
      kSpec, [](const Config&, const Options&) { return std::make_unique<EchoNode>(); }, args);
}

TEST(Program, ProcessesBadLogToTheEndCountingRejections) {
  const fs::path dir = TempDir("bad");
  const std::string in = (dir / "in.lcmlog").string();
  {
    lcm::LogFile log(in, "w");
    ASSERT_TRUE(log.good());
    Append(&log, "SPOTS", Encode(Spots(1000, "a")), 1);
    auto corrupt = Encode(Spots(2000, "a"));
    corrupt[0] ^= 0xff;  // wrong fingerprint
    Append(&log, "SPOTS", corrupt, 2);
    auto truncated = Encode(Spots(2500, "a"));
    truncated.resize(truncated.size() - 3);
    Append(&log, "SPOTS", truncated, 3);
    auto nan = Spots(2600, "a");
    nan.spots[0].u_m = std::numeric_limits<double>::quiet_NaN();
    Append(&log, "SPOTS", Encode(nan), 4);
    Append(&log, "SPOTS", Encode(Spots(3000, "a")), 5);
    Append(&log, "SPOTS", Encode(Spots(2999, "a")), 6);  // goes backwards for source a
    Append(&log, "SPOTS", Encode(Spots(100, "b")), 7);   // other source: its own clock
    Append(&log, "SPOTS", Encode(Spots(4000, "a")), 8);
    Append(&log, "OTHER", Encode(Spots(1, "a")), 9);  // not subscribed
  }
  WriteFile(dir / "c.ini", "[channels]\nout = OUT2\n");
  g_seen.clear();
  const int rc = RunMain({"--config", (dir / "c.ini").string(), "--in", "file://" + in + "?speed=0",
                          "--out", "file://" + (dir / "out.lcmlog").string() + "?mode=w",
                          "--results", (dir / "res" / "sub").string()});
  EXPECT_EQ(rc, 0);
  EXPECT_EQ(g_seen, (std::vector<int64_t>{1000, 3000, 100, 4000}));
  EXPECT_EQ(g_counters.in, 8u);
  EXPECT_EQ(g_counters.out, 4u);
  EXPECT_EQ(g_counters.rejected.at("undecodable"), 2u);
  EXPECT_EQ(g_counters.rejected.at("nan"), 1u);
  EXPECT_EQ(g_counters.rejected.at("backwards"), 1u);
  EXPECT_EQ(g_counters.accepted, 4u);
  EXPECT_EQ(g_counters.in, g_counters.accepted + g_counters.rejected_total());
  // The NaN echo is an outbound failure, apart from the inbound rejections.
  EXPECT_EQ(g_counters.unsent.at("unpublishable"), 1u);
  EXPECT_EQ(g_counters.rejected.count("unpublishable"), 0u);
  EXPECT_TRUE(fs::is_directory(dir / "res" / "sub"));

  // The output log holds exactly the four echoes, on the configured channel, no NaN.
  lcm::LogFile out((dir / "out.lcmlog").string(), "r");
  ASSERT_TRUE(out.good());
  int n = 0;
  // Each echo carries the event time of the input event that produced it.
  const std::vector<int64_t> event_times = {1, 5, 7, 8};
  while (const lcm::LogEvent* ev = out.readNextEvent()) {
    EXPECT_EQ(ev->channel, "OUT2");
    if (n < 4) {
      EXPECT_EQ(ev->timestamp, event_times[n]);
    }
    displacement_t d;
    ASSERT_GT(d.decode(ev->data, 0, ev->datalen), 0);
    EXPECT_EQ(Validate(d), "");
    ++n;
  }
  EXPECT_EQ(n, 4);
  fs::remove_all(dir);
}

TEST(Program, ConfigurationErrorsStopBeforeLcm) {
  const fs::path dir = TempDir("cfg");
  WriteFile(dir / "typo.ini", "[channels]\nspotz = X\n");
  // The output URL would be created if LCM started: it must not be.
  const std::string out = (dir / "never.lcmlog").string();
  EXPECT_EQ(
      RunMain({"--config", (dir / "typo.ini").string(), "--out", "file://" + out + "?mode=w"}), 2);
  EXPECT_EQ(
      RunMain({"--config", (dir / "missing.ini").string(), "--out", "file://" + out + "?mode=w"}),
      2);
  EXPECT_FALSE(fs::exists(out));
  fs::remove_all(dir);
}

TEST(Program, ParseOptionsRejectsBadCommandLines) {
  auto parse = [](std::vector<std::string> args, std::string* error) {
    args.insert(args.begin(), "p");
    std::vector<char*> argv;
    for (auto& s : args) argv.push_back(s.data());
    Options o;
    bool exit_now = false;
    return ParseOptions(static_cast<int>(argv.size()), argv.data(), kSpec, &o, &exit_now, error);
  };
  std::string error;
  EXPECT_FALSE(parse({}, &error));
  EXPECT_NE(error.find("--config"), std::string::npos);
  EXPECT_FALSE(parse({"--config"}, &error));
  EXPECT_NE(error.find("needs a value"), std::string::npos);
  EXPECT_FALSE(parse({"--config", "x", "--bogus"}, &error));
  EXPECT_NE(error.find("--bogus"), std::string::npos);
  EXPECT_FALSE(parse({"--config", "x", "--log-level", "loud"}, &error));
  EXPECT_TRUE(parse({"--config=x", "--in", "file://a?speed=0", "--log-level", "debug"}, &error));
}

TEST(Program, SummaryLineListsRejectionsByKind) {
  Counters c;
  c.in = 10;
  c.out = 7;
  c.rejected["nan"] = 2;
  c.rejected["backwards"] = 1;
  c.accepted = 7;
  EXPECT_EQ(c.Summary("p"),
            "p: in 10, out 7, rejected 3 (backwards 1, nan 2), accepted 7, unsent 0");
  c.unsent["publish_failed"] = 2;
  c.counted["gated_spot"] = 5;
  c.fields.emplace_back("filter_cpu_s", "0.41");
  EXPECT_EQ(c.Summary("p"),
            "p: in 10, out 7, rejected 3 (backwards 1, nan 2), accepted 7, unsent 2 "
            "(publish_failed 2), counted (gated_spot 5), filter_cpu_s=0.41");
  EXPECT_EQ(Counters{}.Summary("q"), "q: in 0, out 0, rejected 0, accepted 0, unsent 0");
}

}  // namespace
}  // namespace civnav::runtime
