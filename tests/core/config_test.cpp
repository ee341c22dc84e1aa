#include "civnav/core/config.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace civnav {
namespace {

// The message of the ConfigError thrown by `f`, or a marker when none is thrown.
std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "<no ConfigError>";
}

Config Parse(const std::string& text) { return Config::FromString(text, "t.ini"); }

std::string ReadErrorOf(const std::string& text, const std::function<void(const Config&)>& f) {
  const Config c = Parse(text);
  return ErrorOf([&] { f(c); });
}

std::string ParseErrorOf(const std::string& text) {
  return ErrorOf([&] { Parse(text); });
}

std::string WriteTemp(const std::string& name, const std::string& text) {
  std::string path = ::testing::TempDir() + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

// ---------------------------------------------------------------------------------------------
TEST(ConfigErrorTest, FormatsEachPartPresent) {
  EXPECT_STREQ(ConfigError("f.ini", "s", "k", "bad").what(), "f.ini: [s] k: bad");
  EXPECT_STREQ(ConfigError("f.ini", "s", "", "bad").what(), "f.ini: [s]: bad");
  EXPECT_STREQ(ConfigError("f.ini", "", "k", "bad").what(), "f.ini: k: bad");
  EXPECT_STREQ(ConfigError("f.ini", "", "", "bad").what(), "f.ini: bad");
  const ConfigError e("f.ini", "s", "k", "bad");
  EXPECT_EQ(e.file(), "f.ini");
  EXPECT_EQ(e.section(), "s");
  EXPECT_EQ(e.key(), "k");
  EXPECT_EQ(e.detail(), "bad");
}

TEST(BoundsTest, ShowsIntervals) {
  EXPECT_EQ(Bounds::Positive().ToString(), "(0, inf)");
  EXPECT_EQ(Bounds::NonNegative().ToString(), "[0, inf)");
  EXPECT_EQ(Bounds::Between(-1.5, 2).ToString(), "[-1.5, 2]");
  EXPECT_EQ(Bounds::Open(0, 1).ToString(), "(0, 1)");
  EXPECT_EQ(Bounds{}.ToString(), "(-inf, inf)");
  EXPECT_TRUE(Bounds::Positive().Contains(1e-300));
  EXPECT_FALSE(Bounds::Positive().Contains(0));
  EXPECT_TRUE(Bounds::NonNegative().Contains(0));
  EXPECT_TRUE(Bounds::Between(0, 1).Contains(1));
  EXPECT_FALSE(Bounds::Open(0, 1).Contains(1));
}

// ---------------------------------------------------------------------------------------------
TEST(ConfigTest, ReadsEveryType) {
  const Config c = Parse(
      "[solver]\n"
      "max_iterations = 50\n"
      "rcond = 1e-12\n"
      "verbose = Yes\n"
      "method = levenberg_marquardt\n"
      "name =   first run  \n"
      "negative = -3\n"
      "plus = +7\n"
      "[laser_a0]\n"
      "origin_m = 0.1, -0.2 0.3\n"
      "angles = 1,2,3,4\n");
  EXPECT_EQ(c.name(), "t.ini");
  EXPECT_EQ(c.GetInt("solver", "max_iterations", 1, 1000), 50);
  EXPECT_DOUBLE_EQ(c.GetDouble("solver", "rcond", Bounds::Open(0, 1)), 1e-12);
  EXPECT_TRUE(c.GetBool("solver", "verbose"));
  EXPECT_EQ(c.GetChoice("solver", "method", {"gauss_newton", "levenberg_marquardt"}),
            "levenberg_marquardt");
  EXPECT_EQ(c.GetString("solver", "name"), "first run");
  EXPECT_EQ(c.GetInt("solver", "negative"), -3);
  EXPECT_EQ(c.GetInt("solver", "plus"), 7);
  EXPECT_EQ(c.GetDoubles("laser_a0", "origin_m", 3), (std::vector<double>{0.1, -0.2, 0.3}));
  EXPECT_EQ(c.GetDoubles("laser_a0", "angles", 0), (std::vector<double>{1, 2, 3, 4}));
  EXPECT_NO_THROW(c.CheckAllUsed());
}

TEST(ConfigTest, NumberSpellings) {
  const Config c = Parse("[n]\na = .5\nb = 5.\nc = -1.25E+3\nd = 4.9e-324\ne = +2\nf = -0\n");
  EXPECT_DOUBLE_EQ(c.GetDouble("n", "a"), 0.5);
  EXPECT_DOUBLE_EQ(c.GetDouble("n", "b"), 5.0);
  EXPECT_DOUBLE_EQ(c.GetDouble("n", "c"), -1250.0);
  EXPECT_GT(c.GetDouble("n", "d"), 0.0);  // the smallest subnormal is representable
  EXPECT_DOUBLE_EQ(c.GetDouble("n", "e"), 2.0);
  EXPECT_EQ(c.GetInt("n", "f"), 0);
}

TEST(ConfigTest, BoolSpellings) {
  const Config c = Parse("[b]\na = true\nb = FALSE\nc = yes\nd = No\ne = 1\nf = 0\n");
  EXPECT_TRUE(c.GetBool("b", "a"));
  EXPECT_FALSE(c.GetBool("b", "b"));
  EXPECT_TRUE(c.GetBool("b", "c"));
  EXPECT_FALSE(c.GetBool("b", "d"));
  EXPECT_TRUE(c.GetBool("b", "e"));
  EXPECT_FALSE(c.GetBool("b", "f"));
}

TEST(ConfigTest, FallbacksWhenAbsent) {
  const Config c = Parse("[solver]\nrcond = 0.5\n");
  EXPECT_DOUBLE_EQ(c.GetDoubleOr("solver", "damping", 2.5), 2.5);
  EXPECT_DOUBLE_EQ(c.GetDoubleOr("solver", "rcond", 2.5), 0.5);
  EXPECT_EQ(c.GetIntOr("solver", "max_iterations", 20), 20);
  EXPECT_TRUE(c.GetBoolOr("solver", "verbose", true));
  EXPECT_EQ(c.GetStringOr("channels", "spots", "CIVNAV_SPOTS"), "CIVNAV_SPOTS");
  EXPECT_EQ(c.GetChoiceOr("solver", "method", "gauss_newton", {"gauss_newton", "lm"}),
            "gauss_newton");
  EXPECT_EQ(c.GetDoublesOr("solver", "x0", {1, 2}, 2), (std::vector<double>{1, 2}));
  EXPECT_NO_THROW(c.CheckAllUsed());
}

TEST(ConfigTest, FallbackVariantsStillParseStrictly) {
  const std::string text = "[solver]\nmax_iterations = 5x\nrcond = 2\nname =\n";
  EXPECT_EQ(ReadErrorOf(text, [](const Config& c) { c.GetIntOr("solver", "max_iterations", 3); }),
            "t.ini: [solver] max_iterations: \"5x\" is not an integer");
  EXPECT_EQ(
      ReadErrorOf(
          text, [](const Config& c) { c.GetDoubleOr("solver", "rcond", 0.5, Bounds::Open(0, 1)); }),
      "t.ini: [solver] rcond: 2 is out of range (0, 1)");
  EXPECT_EQ(ReadErrorOf(text, [](const Config& c) { c.GetStringOr("solver", "name", "x"); }),
            "t.ini: [solver] name: empty value");
}

TEST(ConfigTest, SectionAndKeyNamesAreCaseInsensitiveLikeMrpt) {
  const Config c = Parse("[Solver]\nRcond = 0.25\n");
  EXPECT_DOUBLE_EQ(c.GetDouble("solver", "rcond"), 0.25);
  EXPECT_TRUE(c.Has("SOLVER", "RCOND"));
  EXPECT_TRUE(c.HasSection("solver"));
  EXPECT_EQ(c.Sections(), (std::vector<std::string>{"Solver"}));
  EXPECT_EQ(c.Keys("solver"), (std::vector<std::string>{"Rcond"}));
  EXPECT_NO_THROW(c.CheckAllUsed());
}

TEST(ConfigTest, SectionsKeysAndLinesInFileOrder) {
  const Config c = Parse(
      "; a comment\n"
      "[b]\n"
      "z = 1\n"
      "a = 2\n"
      "\n"
      "[a]\n"
      "# another comment\n"
      "k = 3\n");
  EXPECT_EQ(c.Sections(), (std::vector<std::string>{"b", "a"}));
  EXPECT_EQ(c.Keys("b"), (std::vector<std::string>{"z", "a"}));
  EXPECT_EQ(c.Keys("missing"), std::vector<std::string>{});
  EXPECT_EQ(c.Line("b", "z"), 3);
  EXPECT_EQ(c.Line("b", "a"), 4);
  EXPECT_EQ(c.Line("a", "k"), 8);
  EXPECT_EQ(c.Line("a", "nope"), 0);
  EXPECT_FALSE(c.HasSection("c"));
  EXPECT_FALSE(c.Has("a", "z"));
}

TEST(ConfigTest, TrailingCommentsAfterWhitespace) {
  const Config c = Parse(
      "[s]\n"
      "a = 0.5 ; why\n"
      "b = 7\t# tab then hash\n"
      "c = a#b;c\n"
      "d = 1 // mrpt comment\n"
      "e = http://example.org/x\n"
      "f = 1 2 3   ; three\n");
  EXPECT_DOUBLE_EQ(c.GetDouble("s", "a"), 0.5);
  EXPECT_EQ(c.GetInt("s", "b"), 7);
  EXPECT_EQ(c.GetString("s", "c"), "a#b;c");
  EXPECT_EQ(c.GetInt("s", "d"), 1);
  EXPECT_EQ(c.GetString("s", "e"), "http://example.org/x");
  EXPECT_EQ(c.GetDoubles("s", "f", 3), (std::vector<double>{1, 2, 3}));
}

TEST(ConfigTest, ValueThatIsOnlyACommentIsEmpty) {
  EXPECT_EQ(
      ReadErrorOf("[s]\nname = ; nothing\n", [](const Config& c) { c.GetString("s", "name"); }),
      "t.ini: [s] name: empty value");
}

TEST(ConfigTest, MrptPreprocessorAndContinuationLines) {
  const Config c = Parse(
      "@define D 2.5\n"
      "[s]\n"
      "a = ${D}\n"
      "v = 1, \\\n"
      "    2, 3\n"
      "b = 4\n");
  EXPECT_DOUBLE_EQ(c.GetDouble("s", "a"), 2.5);
  EXPECT_EQ(c.GetDoubles("s", "v", 3), (std::vector<double>{1, 2, 3}));
  EXPECT_EQ(c.Line("s", "v"), 4);
  EXPECT_EQ(c.Line("s", "b"), 6);
  EXPECT_NO_THROW(c.GetInt("s", "b"));
  EXPECT_NO_THROW(c.CheckAllUsed());
}

TEST(ConfigTest, MrptPreprocessorErrorIsOneLine) {
  EXPECT_EQ(ParseErrorOf("[s]\na = ${UNDEFINED}\n"),
            "t.ini: Line 2: Unknown variable `${UNDEFINED}`");
}

TEST(ConfigTest, CrLfAndByteOrderMark) {
  const Config c = Parse("\xEF\xBB\xBF[s]\r\na = 1\r\nb = x y\r\n");
  EXPECT_EQ(c.GetInt("s", "a"), 1);
  EXPECT_EQ(c.GetString("s", "b"), "x y");
  EXPECT_EQ(c.Sections(), (std::vector<std::string>{"s"}));
}

TEST(ConfigTest, TopLevelKeysBelongToTheEmptySection) {
  const Config c = Parse("version = 2\n[s]\na = 1\n");
  EXPECT_EQ(c.GetInt("", "version"), 2);
  EXPECT_EQ(c.Sections(), (std::vector<std::string>{"s"}));
  EXPECT_EQ(ReadErrorOf("version = 2\n[s]\na = 1\n",
                        [](const Config& c) {
                          c.GetInt("s", "a");
                          c.CheckAllUsed();
                        }),
            "t.ini: version: unknown key (typo?)");
}

// ---------------------------------------------------------------------------------------------
TEST(ConfigFileTest, MissingFile) {
  EXPECT_EQ(ErrorOf([] { Config::FromFile("no_such_dir/x.ini"); }),
            "no_such_dir/x.ini: cannot open file: No such file or directory");
}

TEST(ConfigFileTest, ReadsAFileAndNamesItInErrors) {
  const std::string path = WriteTemp("civnav_core_config_test.ini", "[solver]\nrcond = 0.5\n");
  const Config c = Config::FromFile(path);
  EXPECT_EQ(c.name(), path);
  EXPECT_DOUBLE_EQ(c.GetDouble("solver", "rcond"), 0.5);
  EXPECT_EQ(ErrorOf([&] { c.GetDouble("solver", "damping"); }),
            path + ": [solver] damping: missing required key");
  std::remove(path.c_str());
}

TEST(ConfigFileTest, DirectoryIsNotAFile) {
  const std::string dir = ::testing::TempDir();
  const std::string msg = ErrorOf([&] { Config::FromFile(dir); });
  EXPECT_EQ(msg.rfind(dir + ": cannot", 0), 0u) << msg;
}

// ---------------------------------------------------------------------------------------------
TEST(ConfigErrorsTest, MissingRequiredKey) {
  EXPECT_EQ(ReadErrorOf("[geometry]\nother = 1\n",
                        [](const Config& c) { c.GetDouble("geometry", "nominal_distance_m"); }),
            "t.ini: [geometry] nominal_distance_m: missing required key");
  EXPECT_EQ(ReadErrorOf("", [](const Config& c) { c.GetString("channels", "spots"); }),
            "t.ini: [channels] spots: missing required key");
}

TEST(ConfigErrorsTest, MalformedNumbers) {
  const std::string text =
      "[solver]\n"
      "max_iterations = 5x\n"
      "rcond = abc\n"
      "a = 5x\n"
      "b = 5.0\n"
      "c = 0x10\n"
      "d = 1e999\n"
      "e = 99999999999999999999\n"
      "f = \n"
      "g = 1 2\n"
      "h = +-1\n"
      "i = 1,5\n"
      "j = 1e-400\n"
      "k = +-1\n";
  auto err = [&](const std::function<void(const Config&)>& f) { return ReadErrorOf(text, f); };
  EXPECT_EQ(err([](const Config& c) { c.GetInt("solver", "max_iterations"); }),
            "t.ini: [solver] max_iterations: \"5x\" is not an integer");
  EXPECT_EQ(err([](const Config& c) { c.GetDouble("solver", "rcond"); }),
            "t.ini: [solver] rcond: \"abc\" is not a number");
  EXPECT_EQ(err([](const Config& c) { c.GetDouble("solver", "a"); }),
            "t.ini: [solver] a: \"5x\" is not a number");
  EXPECT_EQ(err([](const Config& c) { c.GetInt("solver", "b"); }),
            "t.ini: [solver] b: \"5.0\" is not an integer");
  EXPECT_EQ(err([](const Config& c) { c.GetDouble("solver", "c"); }),
            "t.ini: [solver] c: \"0x10\" is not a number");
  EXPECT_EQ(err([](const Config& c) { c.GetInt("solver", "c"); }),
            "t.ini: [solver] c: \"0x10\" is not an integer");
  EXPECT_EQ(err([](const Config& c) { c.GetDouble("solver", "d"); }),
            "t.ini: [solver] d: \"1e999\" is out of the range of a double");
  EXPECT_EQ(err([](const Config& c) { c.GetInt("solver", "e"); }),
            "t.ini: [solver] e: \"99999999999999999999\" is out of the range of a 64-bit integer");
  EXPECT_EQ(err([](const Config& c) { c.GetDouble("solver", "f"); }),
            "t.ini: [solver] f: empty value (expected a number)");
  EXPECT_EQ(err([](const Config& c) { c.GetInt("solver", "f"); }),
            "t.ini: [solver] f: empty value (expected an integer)");
  EXPECT_EQ(err([](const Config& c) { c.GetDouble("solver", "g"); }),
            "t.ini: [solver] g: \"1 2\" is not a number");
  EXPECT_EQ(err([](const Config& c) { c.GetDouble("solver", "h"); }),
            "t.ini: [solver] h: \"+-1\" is not a number");
  EXPECT_EQ(err([](const Config& c) { c.GetDouble("solver", "i"); }),
            "t.ini: [solver] i: \"1,5\" is not a number");
  EXPECT_EQ(err([](const Config& c) { c.GetDouble("solver", "j"); }),
            "t.ini: [solver] j: \"1e-400\" is out of the range of a double");
  EXPECT_EQ(err([](const Config& c) { c.GetInt("solver", "k"); }),
            "t.ini: [solver] k: \"+-1\" is not an integer");
}

TEST(ConfigErrorsTest, NanAndInfAreRejectedEverywhere) {
  const std::string text = "[s]\na = nan\nb = inf\nc = -Infinity\nd = 1, NaN, 3\n";
  auto err = [&](const std::function<void(const Config&)>& f) { return ReadErrorOf(text, f); };
  EXPECT_EQ(err([](const Config& c) { c.GetDouble("s", "a"); }),
            "t.ini: [s] a: \"nan\" is not a finite number");
  EXPECT_EQ(err([](const Config& c) { c.GetDoubleOr("s", "b", 1.0); }),
            "t.ini: [s] b: \"inf\" is not a finite number");
  EXPECT_EQ(err([](const Config& c) { c.GetDouble("s", "c"); }),
            "t.ini: [s] c: \"-Infinity\" is not a finite number");
  EXPECT_EQ(err([](const Config& c) { c.GetDoubles("s", "d", 3); }),
            "t.ini: [s] d: element 2: \"NaN\" is not a finite number");
  EXPECT_EQ(err([](const Config& c) { c.GetInt("s", "a"); }),
            "t.ini: [s] a: \"nan\" is not an integer");
}

TEST(ConfigErrorsTest, OutOfRange) {
  const std::string text = "[solver]\nrcond = 2\nzero = 0\nneg = -1\nn = 12\nm = 0\n";
  auto err = [&](const std::function<void(const Config&)>& f) { return ReadErrorOf(text, f); };
  EXPECT_EQ(err([](const Config& c) { c.GetDouble("solver", "rcond", Bounds::Open(0, 1)); }),
            "t.ini: [solver] rcond: 2 is out of range (0, 1)");
  EXPECT_EQ(err([](const Config& c) { c.GetDouble("solver", "zero", Bounds::Positive()); }),
            "t.ini: [solver] zero: 0 is out of range (0, inf)");
  EXPECT_EQ(err([](const Config& c) { c.GetDouble("solver", "neg", Bounds::NonNegative()); }),
            "t.ini: [solver] neg: -1 is out of range [0, inf)");
  EXPECT_EQ(err([](const Config& c) { c.GetDouble("solver", "rcond", Bounds::Between(0, 1.5)); }),
            "t.ini: [solver] rcond: 2 is out of range [0, 1.5]");
  EXPECT_EQ(err([](const Config& c) { c.GetInt("solver", "n", 0, 10); }),
            "t.ini: [solver] n: 12 is out of range [0, 10]");
  EXPECT_EQ(err([](const Config& c) { c.GetInt("solver", "m", 1); }),
            "t.ini: [solver] m: 0 is out of range [1, inf)");
  EXPECT_EQ(
      err([](const Config& c) { c.GetInt("solver", "n", std::numeric_limits<int64_t>::min(), 5); }),
      "t.ini: [solver] n: 12 is out of range (-inf, 5]");
  // The bounds themselves are inside a closed interval.
  const Config c = Parse(text);
  EXPECT_EQ(c.GetInt("solver", "n", 12, 12), 12);
  EXPECT_DOUBLE_EQ(c.GetDouble("solver", "zero", Bounds::NonNegative()), 0.0);
}

TEST(ConfigErrorsTest, RepeatedKeyNamesBothLines) {
  const std::string text =
      "; solver settings\n"
      "[solver]\n"
      "max_iterations = 50\n"
      "rcond = 1e-9\n"
      "\n"
      "[geometry]\n"
      "nominal_distance_m = 1.0\n"
      "[solver]\n"
      "rcond = 1e-12\n";
  EXPECT_EQ(ParseErrorOf(text), "t.ini: [solver] rcond: repeated key (lines 4 and 9)");
  // Case differences do not make a different key (MRPT would keep only the last).
  EXPECT_EQ(ParseErrorOf("[s]\nkey = 1\nKEY = 2\n"),
            "t.ini: [s] KEY: repeated key (lines 2 and 3)");
  // A repeated section on its own is fine: MRPT merges them.
  const Config c = Parse("[s]\na = 1\n[t]\nb = 2\n[s]\nc = 3\n");
  EXPECT_EQ(c.Keys("s"), (std::vector<std::string>{"a", "c"}));
  EXPECT_EQ(c.GetInt("s", "c"), 3);
}

TEST(ConfigErrorsTest, RepeatedKeyInAFile) {
  const std::string path = WriteTemp("civnav_core_repeated.ini", "[s]\na = 1\na = 2\n");
  EXPECT_EQ(ErrorOf([&] { Config::FromFile(path); }),
            path + ": [s] a: repeated key (lines 2 and 3)");
  std::remove(path.c_str());
}

TEST(ConfigErrorsTest, UnknownKeyFirstInFileOrder) {
  const std::string text =
      "[solver]\n"
      "zeta = 1\n"
      "max_iteration = 50\n"
      "rcond = 0.1\n"
      "alpha = 3\n";
  EXPECT_EQ(ReadErrorOf(text,
                        [](const Config& c) {
                          c.GetIntOr("solver", "max_iterations", 20);
                          c.GetDouble("solver", "rcond");
                          c.GetDouble("solver", "zeta");
                          c.CheckAllUsed();
                        }),
            "t.ini: [solver] max_iteration: unknown key (typo?)");
}

TEST(ConfigErrorsTest, SlashCommentIsAKeyInMrpt) {
  EXPECT_EQ(ReadErrorOf("[s]\n// old = 3\na = 1\n",
                        [](const Config& c) {
                          c.GetInt("s", "a");
                          c.CheckAllUsed();
                        }),
            "t.ini: [s] // old: unknown key (\"//\" does not start a comment line; use \";\" or "
            "\"#\")");
}

TEST(ConfigErrorsTest, UnknownSection) {
  const std::string text = "[solver]\nrcond = 0.1\n[solvr]\nmax_iterations = 3\n[empty]\n";
  EXPECT_EQ(ReadErrorOf(text,
                        [](const Config& c) {
                          c.GetDouble("solver", "rcond");
                          c.CheckAllUsed();
                        }),
            "t.ini: [solvr]: unknown section");
  // An empty section nobody asked for is unknown too.
  EXPECT_EQ(ReadErrorOf(text,
                        [](const Config& c) {
                          c.GetDouble("solver", "rcond");
                          c.GetInt("solvr", "max_iterations");
                          c.CheckAllUsed();
                        }),
            "t.ini: [empty]: unknown section");
}

TEST(ConfigErrorsTest, OptionalSectionsMayBeAbsentOrPartlyRead) {
  const Config c = Parse("[solver]\nrcond = 0.1\n[plot]\nwidth = 3\nheight = 4\n[extra]\nz = 1\n");
  c.GetDouble("solver", "rcond");
  c.DeclareOptionalSection("plot");
  c.DeclareOptionalSection("Extra");
  c.DeclareOptionalSection("channels");  // absent: fine
  EXPECT_EQ(c.GetIntOr("plot", "width", 1), 3);
  EXPECT_NO_THROW(c.CheckAllUsed());
}

TEST(ConfigErrorsTest, AskingForAnAbsentKeyMakesTheSectionKnown) {
  const std::string text = "[solver]\nrcnd = 0.1\n";
  EXPECT_EQ(ReadErrorOf(text,
                        [](const Config& c) {
                          EXPECT_DOUBLE_EQ(c.GetDoubleOr("solver", "rcond", 0.5), 0.5);
                          c.CheckAllUsed();
                        }),
            "t.ini: [solver] rcnd: unknown key (typo?)");
}

TEST(ConfigErrorsTest, WrongVectorLength) {
  const std::string text =
      "[laser_a0]\n"
      "origin_m = 0.1 0.2\n"
      "one = 1 2\n"
      "empty =\n"
      "double_comma = 1,,2\n"
      "leading = , 1, 2\n"
      "trailing = 1, 2,\n"
      "bad = 1, x, 3\n"
      "neg = 1 -2 3\n";
  auto err = [&](const std::function<void(const Config&)>& f) { return ReadErrorOf(text, f); };
  EXPECT_EQ(err([](const Config& c) { c.GetDoubles("laser_a0", "origin_m", 3); }),
            "t.ini: [laser_a0] origin_m: expected 3 numbers, got 2");
  EXPECT_EQ(err([](const Config& c) { c.GetDoubles("laser_a0", "one", 1); }),
            "t.ini: [laser_a0] one: expected 1 number, got 2");
  EXPECT_EQ(err([](const Config& c) { c.GetDoubles("laser_a0", "empty", 0); }),
            "t.ini: [laser_a0] empty: expected one or more numbers, got 0");
  EXPECT_EQ(err([](const Config& c) { c.GetDoubles("laser_a0", "double_comma", 0); }),
            "t.ini: [laser_a0] double_comma: empty element (two commas in a row)");
  EXPECT_EQ(err([](const Config& c) { c.GetDoubles("laser_a0", "leading", 0); }),
            "t.ini: [laser_a0] leading: empty element (leading comma)");
  EXPECT_EQ(err([](const Config& c) { c.GetDoubles("laser_a0", "trailing", 0); }),
            "t.ini: [laser_a0] trailing: empty element (trailing comma)");
  EXPECT_EQ(err([](const Config& c) { c.GetDoubles("laser_a0", "bad", 3); }),
            "t.ini: [laser_a0] bad: element 2: \"x\" is not a number");
  EXPECT_EQ(err([](const Config& c) { c.GetDoubles("laser_a0", "neg", 3, Bounds::NonNegative()); }),
            "t.ini: [laser_a0] neg: element 2: -2 is out of range [0, inf)");
  EXPECT_EQ(err([](const Config& c) {
              c.GetDoublesOr("laser_a0", "origin_m", {0, 0, 0}, 3);
            }),
            "t.ini: [laser_a0] origin_m: expected 3 numbers, got 2");
}

TEST(ConfigErrorsTest, BadBoolChoiceAndString) {
  const std::string text = "[s]\nverbose = maybe\nmethod = fast\nname =\nflag =\n";
  auto err = [&](const std::function<void(const Config&)>& f) { return ReadErrorOf(text, f); };
  EXPECT_EQ(err([](const Config& c) { c.GetBool("s", "verbose"); }),
            "t.ini: [s] verbose: \"maybe\" is not a boolean (expected true/false/yes/no/1/0)");
  EXPECT_EQ(err([](const Config& c) { c.GetBoolOr("s", "flag", true); }),
            "t.ini: [s] flag: empty value (expected true/false/yes/no/1/0)");
  EXPECT_EQ(err([](const Config& c) {
              c.GetChoice("s", "method", {"gauss_newton", "levenberg_marquardt"});
            }),
            "t.ini: [s] method: \"fast\" is not one of: gauss_newton, levenberg_marquardt");
  EXPECT_EQ(err([](const Config& c) {
              c.GetChoiceOr("s", "method", "a", {"a", "b"});
            }),
            "t.ini: [s] method: \"fast\" is not one of: a, b");
  EXPECT_EQ(err([](const Config& c) { c.GetString("s", "name"); }), "t.ini: [s] name: empty value");
}

TEST(ConfigErrorsTest, ChoiceIsCaseSensitive) {
  EXPECT_EQ(ReadErrorOf("[s]\nm = GN\n", [](const Config& c) { c.GetChoice("s", "m", {"gn"}); }),
            "t.ini: [s] m: \"GN\" is not one of: gn");
}

TEST(ConfigErrorsTest, MalformedLines) {
  EXPECT_EQ(ParseErrorOf("[solver]\na = 1\nnoeq\n"),
            "t.ini: line 3: expected \"key = value\" or \"[section]\", got \"noeq\" in [solver]");
  EXPECT_EQ(ParseErrorOf("[solver\na = 1\n"), "t.ini: line 1: unterminated section header [solver");
  EXPECT_EQ(ParseErrorOf("[]\n"), "t.ini: line 1: empty section name");
  EXPECT_EQ(ParseErrorOf("[s] x\n"), "t.ini: line 1: unexpected text after section header: \"x\"");
  EXPECT_EQ(ParseErrorOf("[s]\n= 3\n"), "t.ini: line 2: missing key name before \"=\"");
  // A comment after a section header is fine.
  EXPECT_NO_THROW(Parse("[s] ; the s section\na = 1\n"));
}

TEST(ConfigErrorsTest, FailForCrossKeyChecks) {
  const Config c = Parse("[geometry]\nnominal_distance_m = 1\n");
  EXPECT_EQ(
      ErrorOf([&] { c.Fail("geometry", "nominal_distance_m", "must exceed the baseline 2 m"); }),
      "t.ini: [geometry] nominal_distance_m: must exceed the baseline 2 m");
}

TEST(ConfigErrorsTest, ErrorAccessors) {
  const Config c = Parse("[s]\na = x\n");
  try {
    c.GetDouble("s", "a");
    FAIL() << "no throw";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file(), "t.ini");
    EXPECT_EQ(e.section(), "s");
    EXPECT_EQ(e.key(), "a");
    EXPECT_EQ(e.detail(), "\"x\" is not a number");
  }
}

TEST(ConfigTest, MoveKeepsBookkeeping) {
  Config a = Parse("[s]\na = 1\nb = 2\n");
  a.GetInt("s", "a");
  Config b = std::move(a);
  EXPECT_EQ(ErrorOf([&] { b.CheckAllUsed(); }), "t.ini: [s] b: unknown key (typo?)");
}

TEST(ConfigResolvedTest, RecordsEveryKeyWithItsValueAndOrigin) {
  const Config c = Parse("[s]\na = 2.5  # comment\nflag = yes\n");
  EXPECT_DOUBLE_EQ(c.GetDouble("s", "a"), 2.5);
  EXPECT_EQ(c.GetIntOr("s", "n", 7), 7);
  EXPECT_TRUE(c.GetBool("s", "flag"));
  EXPECT_EQ(c.GetDoublesOr("t", "v", {1, 0.5}, 2), (std::vector<double>{1, 0.5}));
  EXPECT_EQ(c.GetChoiceOr("s", "mode", "fast", {"fast", "slow"}), "fast");
  EXPECT_EQ(c.GetDoubleOr("s", "a", 9), 2.5);  // a second read changes nothing
  const auto r = c.Resolved();
  ASSERT_EQ(r.size(), 5u);
  auto same = [](const Config::ResolvedKey& k, const std::string& sec, const std::string& key,
                 const std::string& value, const std::string& origin) {
    return k.section == sec && k.key == key && k.value == value && k.origin == origin &&
           k.replaced.empty();
  };
  EXPECT_TRUE(same(r[0], "s", "a", "2.5", "line 2"));
  EXPECT_TRUE(same(r[1], "s", "n", "7", "default"));
  EXPECT_TRUE(same(r[2], "s", "flag", "yes", "line 3"));
  EXPECT_TRUE(same(r[3], "t", "v", "1 0.5", "default"));
  EXPECT_TRUE(same(r[4], "s", "mode", "fast", "default"));
}

TEST(ConfigOverrideTest, ReplacesTheFileValueAndCountsAsUsed) {
  Config c = Parse("[scenario]\nseed = 1\n");
  c.Override("scenario", "seed", "42", "--seed");
  EXPECT_EQ(c.GetIntOr("scenario", "seed", 1, 0), 42);
  EXPECT_NO_THROW(c.CheckAllUsed());
  const auto r = c.Resolved();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].value, "42");
  EXPECT_EQ(r[0].origin, "--seed");
  EXPECT_EQ(r[0].replaced, "line 2");
}

TEST(ConfigOverrideTest, AddsAKeyTheFileLacksAndIsParsedStrictly) {
  Config c = Parse("[other]\nx = 1\n");
  c.Override("scenario", "seed", "4x", "--seed");
  EXPECT_TRUE(c.Has("scenario", "seed"));
  EXPECT_EQ(c.Line("scenario", "seed"), 0);
  // The error names the option, not the file.
  EXPECT_EQ(ErrorOf([&] { c.GetIntOr("scenario", "seed", 1); }),
            "--seed: [scenario] seed: \"4x\" is not an integer");
  EXPECT_EQ(ErrorOf([&] { c.Fail("scenario", "seed", "too large"); }),
            "--seed: [scenario] seed: too large");
}

TEST(ConfigOverrideTest, AnOverrideNobodyReadsIsAnError) {
  Config c = Parse("[s]\nx = 1\n");
  c.Override("scenario", "seed", "3", "--seed");
  EXPECT_EQ(c.GetIntOr("s", "x", 0), 1);
  EXPECT_EQ(ErrorOf([&] { c.CheckAllUsed(); }),
            "--seed: [scenario] seed: set on the command line but never read by the program");
}

TEST(ConfigReferenceTest, LoadsAFileNamedByAKeyRelativeToThisOne) {
  const std::string dir = ::testing::TempDir() + "civnav_ref/";
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "other.ini") << "[geometry]\nmodules = 3\n";
  std::ofstream(dir + "main.ini") << "[scenario]\nestimator_config = other.ini\n";
  const Config c = Config::FromFile(dir + "main.ini");
  const Config& other = c.LoadReferenced("scenario", "estimator_config");
  EXPECT_EQ(other.name(), dir + "other.ini");
  EXPECT_EQ(other.GetInt("geometry", "modules"), 3);
  const auto refs = c.Referenced();
  ASSERT_EQ(refs.size(), 1u);
  EXPECT_EQ(refs[0].config, &other);
  EXPECT_EQ(refs[0].key, "estimator_config");
  ASSERT_EQ(refs[0].config->Resolved().size(), 1u);
  EXPECT_EQ(refs[0].config->Resolved()[0].origin, "line 2");
  EXPECT_NO_THROW(c.CheckAllUsed());  // the key naming the file was read
  std::ofstream(dir + "main.ini") << "[scenario]\nestimator_config = missing.ini\n";
  const Config m = Config::FromFile(dir + "main.ini");
  EXPECT_EQ(ErrorOf([&] { m.LoadReferenced("scenario", "estimator_config"); }),
            dir + "missing.ini: cannot open file: No such file or directory");
}

}  // namespace
}  // namespace civnav
