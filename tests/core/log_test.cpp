#include "civnav/core/log.h"

#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace civnav {
namespace {

// Restores the global level after each test.
class LogTest : public ::testing::Test {
 protected:
  void SetUp() override { saved_ = GetLogLevel(); }
  void TearDown() override { SetLogLevel(saved_); }
  LogLevel saved_ = LogLevel::kInfo;
};

TEST_F(LogTest, ParsesLevelNames) {
  EXPECT_EQ(ParseLogLevel("error"), LogLevel::kError);
  EXPECT_EQ(ParseLogLevel("warn"), LogLevel::kWarn);
  EXPECT_EQ(ParseLogLevel("WARNING"), LogLevel::kWarn);
  EXPECT_EQ(ParseLogLevel("Info"), LogLevel::kInfo);
  EXPECT_EQ(ParseLogLevel("debug"), LogLevel::kDebug);
  EXPECT_STREQ(LogLevelName(LogLevel::kWarn), "warn");
}

TEST_F(LogTest, BadLevelNameListsTheValidOnes) {
  try {
    ParseLogLevel("verbose");
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "unknown log level \"verbose\" (valid: error, warn, info, debug)");
  }
}

TEST_F(LogTest, WritesPrefixedLinesAtOrAboveTheLevel) {
  SetLogLevel(LogLevel::kWarn);
  EXPECT_EQ(GetLogLevel(), LogLevel::kWarn);
  EXPECT_TRUE(LogEnabled(LogLevel::kError));
  EXPECT_FALSE(LogEnabled(LogLevel::kInfo));
  ::testing::internal::CaptureStderr();
  LogError("disk full");
  LogWarn("late message");
  LogInfo("hidden");
  LogDebug("hidden too");
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "[error] disk full\n[warn] late message\n");

  SetLogLevel(LogLevel::kDebug);
  ::testing::internal::CaptureStderr();
  Log(LogLevel::kDebug, "x = 1");
  LogInfo("y");
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "[debug] x = 1\n[info] y\n");
}

TEST_F(LogTest, LinesFromThreadsDoNotInterleave) {
  SetLogLevel(LogLevel::kInfo);
  ::testing::internal::CaptureStderr();
  std::vector<std::thread> threads;
  threads.reserve(4);
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([t] {
      for (int i = 0; i < 100; ++i) {
        LogInfo("thread " + std::to_string(t) + " line");
      }
    });
  }
  for (auto& th : threads) {
    th.join();
  }
  const std::string out = ::testing::internal::GetCapturedStderr();
  size_t lines = 0;
  size_t pos = 0;
  while (pos < out.size()) {
    const size_t nl = out.find('\n', pos);
    ASSERT_NE(nl, std::string::npos);
    const std::string line = out.substr(pos, nl - pos);
    EXPECT_EQ(line.rfind("[info] thread ", 0), 0u) << line;
    EXPECT_EQ(line.size(), std::string("[info] thread 0 line").size()) << line;
    ++lines;
    pos = nl + 1;
  }
  EXPECT_EQ(lines, 400u);
}

TEST_F(LogTest, OnceLoggerLogsFirstOfEachKindAndCountsAll) {
  SetLogLevel(LogLevel::kInfo);
  OnceLogger once;
  ::testing::internal::CaptureStderr();
  EXPECT_TRUE(once.Note("nan", "spots: NaN range"));
  EXPECT_FALSE(once.Note("nan", "spots: NaN range again"));
  EXPECT_TRUE(once.Note("backwards", "spots: utime went backwards"));
  EXPECT_FALSE(once.Note("nan", "spots: NaN range a third time"));
  EXPECT_EQ(::testing::internal::GetCapturedStderr(),
            "[warn] spots: NaN range\n[warn] spots: utime went backwards\n");
  EXPECT_EQ(once.count("nan"), 3u);
  EXPECT_EQ(once.count("backwards"), 1u);
  EXPECT_EQ(once.count("other"), 0u);
  EXPECT_EQ(once.total(), 4u);
  const std::map<std::string, uint64_t> expected{{"backwards", 1}, {"nan", 3}};
  EXPECT_EQ(once.counts(), expected);
}

TEST_F(LogTest, OnceLoggerRepeatsShowAtDebugLevel) {
  SetLogLevel(LogLevel::kDebug);
  OnceLogger once(LogLevel::kError);
  ::testing::internal::CaptureStderr();
  once.Note("k", "first");
  once.Note("k", "second");
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "[error] first\n[debug] second\n");
}

}  // namespace
}  // namespace civnav
