// The runtime rules every program follows (program.h): program options that override config keys,
// counts that add up, exit statuses, duplicate and jump rejection, event times of a written log,
// and the provenance file. Each runs Main() in-process on hand-made logs.
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <cmath>
#include <cstdlib>
#include <regex>

#include "civnav/runtime/program.h"
#include "runtime_test_util.h"

namespace civnav::runtime {
namespace {

using testing::Append;
using testing::Encode;
using testing::ReadFile;
using testing::RunMain;
using testing::Spots;
using testing::TempDir;
using testing::WriteFile;
namespace fs = std::filesystem;

// What a node saw, for the tests to check after Main() returned.
struct Seen {
  Counters counters;
  std::vector<int64_t> utimes;
  int64_t seed = -1;
  std::string mode;
};
Seen g_seen;

// Reads [node] seed and mode (through the program options --seed and --mode); for every message:
// rejects utime 5000 as `odd` (twice: the second is only counted), counts two `item`s per message,
// echoes it; sets a summary field; rejects once more in Finish (no message then: a count).
class RulesNode : public Node {
 public:
  RulesNode(const Config& c, const Options& o) {
    g_seen = Seen{};
    g_seen.seed = c.GetIntOr("node", "seed", 1, 0, 1000);
    const auto m = o.values.find("--mode");
    g_seen.mode = m == o.values.end() ? "" : m->second;
    if (g_seen.mode == "throw-in-start") throw_in_start_ = true;
    if (g_seen.mode == "throw-in-finish") throw_in_finish_ = true;
  }
  void Start(Context& ctx) override {
    if (throw_in_start_) throw std::runtime_error("start failed");
    ctx.Subscribe<laser_spots_t>(ctx.Channel("spots"), [&ctx](const laser_spots_t& m) {
      if (m.utime == 5000) {
        ctx.Reject("odd", "utime 5000");
        ctx.Reject("odd_again", "utime 5000, rejected before");
        return;
      }
      ctx.Count("item", "first item");
      ctx.Count("item", "second item");
      g_seen.utimes.push_back(m.utime);
      displacement_t d{};
      d.utime = m.utime;
      d.source = "rules";
      ctx.Publish(ctx.Channel("out"), d);
    });
  }
  void Finish(Context& ctx) override {
    ctx.Reject("late", "no message is being handled");
    ctx.SetSummaryField("filter_cpu_s", 0.4123);
    g_seen.counters = ctx.counters();
    if (throw_in_finish_) throw std::runtime_error("finish failed");
  }

 private:
  bool throw_in_start_ = false;
  bool throw_in_finish_ = false;
};

const ProgramSpec kSpec{"rules",
                        "test of the runtime rules",
                        {{"spots", "SPOTS", "in"}, {"out", "OUT", "out"}},
                        true,
                        {{"--seed", "N", "the seed", "node", "seed"},
                         {"--mode", "M", "a test mode, read by the node itself", "", ""}}};

int RunRules(const std::vector<std::string>& args) {
  return RunMain(
      kSpec, [](const Config& c, const Options& o) { return std::make_unique<RulesNode>(c, o); },
      args);
}

std::string InLog(const fs::path& dir) {
  return "file://" + (dir / "in.lcmlog").string() + "?speed=0";
}

void WriteLog(const fs::path& path, const std::vector<std::pair<laser_spots_t, int64_t>>& events) {
  lcm::LogFile log(path.string(), "w");
  ASSERT_TRUE(log.good());
  for (const auto& [m, t] : events) Append(&log, "SPOTS", Encode(m), t);
}

TEST(RuntimeRules, DuplicatesAndJumpsAreRejectedAndCountsAddUp) {
  const fs::path dir = TempDir("dup");
  const int64_t day = 86400000000;
  WriteLog(dir / "in.lcmlog", {{Spots(1000, "a"), 1},
                               {Spots(1000, "a"), 2},  // byte-identical: duplicate
                               {Spots(2000, "a"), 3},
                               {Spots(2000 + 2 * day, "a"), 4},  // two days ahead: jump
                               {Spots(3000, "a"), 5},            // the clock did not move: accepted
                               {Spots(2000 + 2 * day, "b"), 6},  // another source, own clock
                               {Spots(5000, "a"), 7},  // the node rejects it (its clock moved)
                               {Spots(6000, "a"), 8},
                               {Spots(5500, "a"), 9}});  // behind 6000: backwards
  WriteFile(dir / "c.ini", "[runtime]\nmax_jump_s = 86400\n");
  ASSERT_EQ(RunRules({"--config", (dir / "c.ini").string(), "--in", InLog(dir), "--out",
                      "file://" + (dir / "out.lcmlog").string() + "?mode=w"}),
            0);
  const Counters& c = g_seen.counters;
  EXPECT_EQ(g_seen.utimes, (std::vector<int64_t>{1000, 2000, 3000, 2000 + 2 * day, 6000}));
  EXPECT_EQ(c.in, 9u);
  EXPECT_EQ(c.accepted, 5u);
  EXPECT_EQ(c.rejected.at("duplicate"), 1u);
  EXPECT_EQ(c.rejected.at("jump"), 1u);
  EXPECT_EQ(c.rejected.at("odd"), 1u);
  EXPECT_EQ(c.rejected.at("backwards"), 1u);
  EXPECT_EQ(c.rejected.size(), 4u);
  EXPECT_EQ(c.in, c.accepted + c.rejected_total());
  // Per-item counts and rejections without a message of their own are apart.
  EXPECT_EQ(c.counted.at("item"), 10u);
  EXPECT_EQ(c.counted.at("odd_again"), 1u);
  EXPECT_EQ(c.counted.at("late"), 1u);
  EXPECT_EQ(c.out, 5u);
  EXPECT_EQ(c.Summary("rules"),
            "rules: in 9, out 5, rejected 4 (backwards 1, duplicate 1, jump 1, odd 1), accepted 5, "
            "unsent 0, counted (item 10, late 1, odd_again 1), filter_cpu_s=0.412");
  fs::remove_all(dir);
}

TEST(RuntimeRules, DuplicateMemoryIsBoundedAndJumpConfigurable) {
  const fs::path dir = TempDir("window");
  WriteLog(dir / "in.lcmlog", {{Spots(1000, "a"), 1},
                               {Spots(1000, "b"), 2},
                               {Spots(1000, "c"), 3},
                               {Spots(1000, "a"), 4},        // 3 back: beyond a window of 2
                               {Spots(1000, "c"), 5},        // 2 back: within it
                               {Spots(12000001, "a"), 6}});  // 11 s ahead, max_jump_s = 10
  WriteFile(dir / "c.ini", "[runtime]\nmax_jump_s = 10\nduplicate_window = 2\n");
  ASSERT_EQ(RunRules({"--config", (dir / "c.ini").string(), "--in", InLog(dir), "--out",
                      "file://" + (dir / "out.lcmlog").string() + "?mode=w"}),
            0);
  const Counters& c = g_seen.counters;
  EXPECT_EQ(c.rejected.at("duplicate"), 1u);
  EXPECT_EQ(c.rejected.at("jump"), 1u);
  EXPECT_EQ(c.accepted, 4u);
  fs::remove_all(dir);
}

TEST(RuntimeRules, MessagesDifferingInOneBitAreNotDuplicates) {
  // Same size, same utime, same source: only one bit of one coordinate differs, at the end of the
  // message (the lowest mantissa bits) or at its start (the utime's lowest bit).
  const fs::path dir = TempDir("onebit");
  std::vector<std::pair<laser_spots_t, int64_t>> events;
  for (int k = 0; k < 64; ++k) {
    laser_spots_t m = Spots(1000, "a");
    m.spots[0].u_m = 0.25 + std::ldexp(static_cast<double>(k), -54);
    m.spots[0].v_m = -0.125;
    events.push_back({m, k + 1});
  }
  events.push_back({events.back().first, 65});  // the one true duplicate
  laser_spots_t later = events.back().first;
  later.utime = 1001;
  events.push_back({later, 66});
  WriteLog(dir / "in.lcmlog", events);
  WriteFile(dir / "c.ini", "[runtime]\nmax_jump_s = 10\n");
  ASSERT_EQ(RunRules({"--config", (dir / "c.ini").string(), "--in", InLog(dir), "--out",
                      "file://" + (dir / "out.lcmlog").string() + "?mode=w"}),
            0);
  const Counters& c = g_seen.counters;
  EXPECT_EQ(c.accepted, 65u);
  EXPECT_EQ(c.rejected.at("duplicate"), 1u);
  EXPECT_EQ(c.rejected.size(), 1u);
  fs::remove_all(dir);
}

TEST(RuntimeRules, RuntimeKeysAreCheckedStrictly) {
  const fs::path dir = TempDir("keys");
  WriteLog(dir / "in.lcmlog", {{Spots(1000, "a"), 1}});
  for (const std::string bad : {"[runtime]\nmax_jump_s = -1\n", "[runtime]\nmax_jump = 5\n",
                                "[runtime]\nduplicate_window = 1e3\n"}) {
    WriteFile(dir / "c.ini", bad);
    ::testing::internal::CaptureStderr();
    EXPECT_EQ(RunRules({"--config", (dir / "c.ini").string(), "--in", InLog(dir), "--out",
                        "file://" + (dir / "o.lcmlog").string() + "?mode=w"}),
              2)
        << bad;
    const std::string err = ::testing::internal::GetCapturedStderr();
    EXPECT_NE(err.find("c.ini: [runtime] "), std::string::npos) << err;
    EXPECT_FALSE(fs::exists(dir / "o.lcmlog"));
  }
  fs::remove_all(dir);
}

TEST(RuntimeRules, ProgramOptionOverridesItsConfigKey) {
  const fs::path dir = TempDir("opt");
  WriteLog(dir / "in.lcmlog", {{Spots(1000, "a"), 1}});
  const std::string out = "file://" + (dir / "o.lcmlog").string() + "?mode=w";
  // In the file and on the command line: the option wins, and the key counts as used.
  WriteFile(dir / "c.ini", "[node]\nseed = 3\n");
  EXPECT_EQ(RunRules({"--config", (dir / "c.ini").string(), "--in", InLog(dir), "--out", out,
                      "--seed", "17", "--mode=plain"}),
            0);
  EXPECT_EQ(g_seen.seed, 17);
  EXPECT_EQ(g_seen.mode, "plain");
  // Only on the command line.
  WriteFile(dir / "c.ini", "");
  EXPECT_EQ(RunRules({"--config", (dir / "c.ini").string(), "--in", InLog(dir), "--out", out,
                      "--seed=18"}),
            0);
  EXPECT_EQ(g_seen.seed, 18);
  // Nowhere: the node's default.
  EXPECT_EQ(RunRules({"--config", (dir / "c.ini").string(), "--in", InLog(dir), "--out", out}), 0);
  EXPECT_EQ(g_seen.seed, 1);
  // A bad value is checked like the file's and named by its option.
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(RunRules({"--config", (dir / "c.ini").string(), "--in", InLog(dir), "--out", out,
                      "--seed", "2000"}),
            2);
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("--seed: [node] seed: 2000 is out of range [0, 1000]"), std::string::npos)
      << err;
  fs::remove_all(dir);
}

TEST(RuntimeRules, ProgramOptionsInHelpAndParsing) {
  const std::string help = HelpText(kSpec);
  EXPECT_NE(help.find("[--seed N]"), std::string::npos) << help;
  EXPECT_NE(help.find("--seed N          the seed (overrides [node] seed)"), std::string::npos)
      << help;
  EXPECT_NE(help.find("--mode M"), std::string::npos) << help;
  std::vector<std::string> args = {"rules", "--config", "x", "--seed", "1", "--seed", "2"};
  std::vector<char*> argv;
  for (auto& s : args) argv.push_back(s.data());
  Options o;
  bool exit_now = false;
  std::string error;
  EXPECT_FALSE(
      ParseOptions(static_cast<int>(argv.size()), argv.data(), kSpec, &o, &exit_now, &error));
  EXPECT_EQ(error, "option --seed given twice");
  argv.resize(4);
  Options fresh;
  EXPECT_FALSE(ParseOptions(4, argv.data(), kSpec, &fresh, &exit_now, &error));
  EXPECT_EQ(error, "option --seed needs a value");
}

TEST(RuntimeRules, ExitStatus) {
  const fs::path dir = TempDir("exit");
  WriteLog(dir / "in.lcmlog", {{Spots(1000, "a"), 1}, {Spots(2000, "a"), 2}});
  WriteFile(dir / "c.ini", "");
  WriteFile(dir / "plain_file", "x");
  const std::string cfg = (dir / "c.ini").string();
  const std::string out = "file://" + (dir / "o.lcmlog").string() + "?mode=w";
  struct Case {
    std::vector<std::string> args;
    int status;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"--config", cfg, "--in", InLog(dir), "--out", out}, 0, ""},
      {{"--config", cfg, "--bogus"}, 2, "unknown option '--bogus'"},
      {{"--config", cfg, "--in", "file://" + (dir / "missing.lcmlog").string() + "?speed=0",
        "--out", out},
       2,
       "cannot open input log '" + (dir / "missing.lcmlog").string() +
           "': No such file or directory"},
      {{"--config", cfg, "--in", InLog(dir), "--out", out, "--results",
        (dir / "plain_file" / "res").string()},
       2,
       "cannot create results folder"},
      {{"--config", cfg, "--in", InLog(dir), "--out",
        "file://" + (dir / "no" / "such" / "o.lcmlog").string() + "?mode=w"},
       2,
       "cannot open output log"},
      {{"--config", cfg, "--in", InLog(dir), "--out", "file://" + (dir / "o.lcmlog").string()},
       2,
       "needs ?mode=w or ?mode=a"},
      {{"--config", cfg, "--in", InLog(dir), "--out", "bogus://x"},
       2,
       "cannot open output LCM URL"},
      {{"--config", cfg, "--in", "file://" + (dir / "in.lcmlog").string() + "?speed=fast", "--out",
        out},
       2,
       "speed 'fast' is not a number >= 0"},
      {{"--config", cfg, "--in", "file://" + (dir / "in.lcmlog").string() + "?sped=0", "--out",
        out},
       2,
       "option 'sped' is not one of a log read by civnav (speed, mode=r)"},
      {{"--config", cfg, "--in", "file://" + dir.string() + "?speed=0", "--out", out},
       2,
       "is a directory"},
      {{"--config", cfg, "--in", InLog(dir), "--out", out, "--mode", "throw-in-start"},
       2,
       "start failed"},
      {{"--config", cfg, "--in", InLog(dir), "--out", out, "--mode", "throw-in-finish"},
       1,
       "finish failed"},
      // The output log cannot be written: the run's output is incomplete.
      {{"--config", cfg, "--in", InLog(dir), "--out", "file:///dev/full?mode=w"},
       1,
       "the output is incomplete"},
  };
  for (const auto& c : cases) {
    std::string joined;
    for (const auto& a : c.args) joined += a + " ";
    ::testing::internal::CaptureStderr();
    EXPECT_EQ(RunRules(c.args), c.status) << joined;
    const std::string err = ::testing::internal::GetCapturedStderr();
    if (!c.message.empty()) {
      EXPECT_NE(err.find(c.message), std::string::npos) << joined << err;
    }
  }
  fs::remove_all(dir);
}

TEST(RuntimeRules, ProvenanceFileRecordsTheRun) {
  const fs::path dir = TempDir("prov");
  WriteLog(dir / "in.lcmlog", {{Spots(1000, "a"), 1}, {Spots(2000, "a"), 2}});
  WriteFile(dir / "c.ini", "[node]\nseed = 3\n[channels]\nout = OUT7\n");
  const std::string out = "file://" + (dir / "o.lcmlog").string() + "?mode=w";
  ASSERT_EQ(RunRules({"--config", (dir / "c.ini").string(), "--in", InLog(dir), "--out", out,
                      "--seed", "9", "--results", (dir / "res").string()}),
            0);
  const std::string p = ReadFile(dir / "res" / "provenance.ini");
  EXPECT_NE(p.find("program = rules\n"), std::string::npos) << p;
  EXPECT_NE(p.find(std::string("version = ") + Version() + "\n"), std::string::npos) << p;
  EXPECT_NE(p.find("command = rules --config " + (dir / "c.ini").string() + " --in '" + InLog(dir) +
                   "' --out '" + out + "' --seed 9 --results " + (dir / "res").string() + "\n"),
            std::string::npos)
      << p;
  const std::regex iso(
      "start_utc = \\d{4}-\\d\\d-\\d\\dT\\d\\d:\\d\\d:\\d\\d\\.\\d{6}Z\nend_utc = "
      "\\d{4}-\\d\\d-\\d\\dT\\d\\d:\\d\\d:\\d\\d\\.\\d{6}Z\nexit_status = 0\n");
  EXPECT_TRUE(std::regex_search(p, iso)) << p;
  EXPECT_NE(p.find("summary = " + g_seen.counters.Summary("rules") + "\n"), std::string::npos) << p;
  // Every key resolved, the runtime's and the node's, defaults included, the override marked.
  EXPECT_NE(p.find("[runtime]\nmax_jump_s = 86400  ; default\nduplicate_window = 256  ; default\n"),
            std::string::npos)
      << p;
  EXPECT_NE(p.find("[channels]\nspots = SPOTS  ; default\nout = OUT7  ; line 4\n"),
            std::string::npos)
      << p;
  EXPECT_NE(p.find("[node]\nseed = 9  ; --seed (overrides line 2)\n"), std::string::npos) << p;
  // A start-up error after the folder was made is recorded there too.
  ::testing::internal::CaptureStderr();
  EXPECT_EQ(RunRules({"--config", (dir / "c.ini").string(), "--in", InLog(dir), "--out",
                      "file://" + (dir / "no" / "o.lcmlog").string() + "?mode=w", "--results",
                      (dir / "res2").string()}),
            2);
  ::testing::internal::GetCapturedStderr();
  const std::string p2 = ReadFile(dir / "res2" / "provenance.ini");
  EXPECT_NE(p2.find("exit_status = 2\nerror = cannot open output log '" +
                    (dir / "no" / "o.lcmlog").string() + "'"),
            std::string::npos)
      << p2;
  EXPECT_EQ(p2.find("summary ="), std::string::npos) << p2;
  // The file is an INI file itself.
  const Config read = Config::FromFile((dir / "res" / "provenance.ini").string());
  EXPECT_EQ(read.GetString("provenance", "program"), "rules");
  EXPECT_EQ(read.GetInt("node", "seed"), 9);
  fs::remove_all(dir);
}

// Subscribes twice to one channel: each subscription gets every message, none is a duplicate.
class TwiceNode : public Node {
 public:
  void Start(Context& ctx) override {
    for (int i = 0; i < 2; ++i)
      ctx.Subscribe<laser_spots_t>(
          ctx.Channel("spots"), [](const laser_spots_t& m) { g_seen.utimes.push_back(m.utime); });
  }
  void Finish(Context& ctx) override { g_seen.counters = ctx.counters(); }
};

TEST(RuntimeRules, TwoSubscriptionsToOneChannelEachGetEveryMessage) {
  const fs::path dir = TempDir("twice");
  WriteLog(dir / "in.lcmlog", {{Spots(1000, "a"), 1}, {Spots(2000, "a"), 2}});
  WriteFile(dir / "c.ini", "");
  g_seen = Seen{};
  ASSERT_EQ(
      RunMain(kSpec, [](const Config&, const Options&) { return std::make_unique<TwiceNode>(); },
              {"--config", (dir / "c.ini").string(), "--in", InLog(dir), "--out",
               "file://" + (dir / "o.lcmlog").string() + "?mode=w"}),
      0);
  EXPECT_EQ(g_seen.utimes, (std::vector<int64_t>{1000, 1000, 2000, 2000}));
  EXPECT_EQ(g_seen.counters.in, 4u);  // deliveries
  EXPECT_EQ(g_seen.counters.accepted, 4u);
  EXPECT_TRUE(g_seen.counters.rejected.empty());
  fs::remove_all(dir);
}

TEST(RuntimeRules, VersionIsTheProjectsWithGitDescribe) {
  const std::string v = Version();
  EXPECT_EQ(v.rfind("0.1.0", 0), 0u) << v;
  // Built from a git checkout (a worktree has a .git file): the commit is named.
  if (fs::exists(fs::path(CIVNAV_SOURCE_DIR) / ".git") &&
      std::system("git --version >/dev/null 2>&1") == 0) {
    EXPECT_TRUE(std::regex_match(v, std::regex("0\\.1\\.0 \\(git [-0-9a-zA-Z.]+\\)"))) << v;
  }
}

}  // namespace
}  // namespace civnav::runtime
