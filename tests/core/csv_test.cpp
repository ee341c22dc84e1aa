#include "civnav/core/csv.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace civnav {
namespace {

std::string TempPath(const std::string& name) { return ::testing::TempDir() + name; }

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteAll(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

TEST(CsvWriterTest, FormatsNumbersForExactRoundTrip) {
  EXPECT_EQ(CsvWriter::FormatReal(0.1), "0.1");
  EXPECT_EQ(CsvWriter::FormatReal(100), "100");
  EXPECT_EQ(CsvWriter::FormatReal(-2.5e-300), "-2.5e-300");
  EXPECT_EQ(CsvWriter::FormatReal(1.0 / 3.0), "0.3333333333333333");
  EXPECT_EQ(CsvWriter::FormatReal(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(CsvWriter::FormatReal(-std::numeric_limits<double>::infinity()), "-inf");
  EXPECT_EQ(std::stod(CsvWriter::FormatReal(0.1 + 0.2)), 0.1 + 0.2);
}

TEST(CsvWriterTest, QuotesOnlyWhenNeeded) {
  EXPECT_EQ(CsvWriter::Escape("converged"), "converged");
  EXPECT_EQ(CsvWriter::Escape("with space"), "with space");
  EXPECT_EQ(CsvWriter::Escape("a,b"), "\"a,b\"");
  EXPECT_EQ(CsvWriter::Escape("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(CsvWriter::Escape("two\nlines"), "\"two\nlines\"");
}

TEST(CsvWriterTest, WritesHeaderAndRows) {
  const std::string path = TempPath("civnav_csv_write.csv");
  {
    CsvWriter w(path, {"utime", "module", "status", "x_m"});
    w.Begin().Int(1700000000000001).Int(3).Str("converged").Real(0.25).End();
    w.Row({1, 2, 3, 4.5});
    w.flush();
    EXPECT_EQ(w.rows(), 2u);
    EXPECT_EQ(w.columns(), 4u);
    EXPECT_EQ(w.path(), path);
  }
  EXPECT_EQ(ReadAll(path),
            "utime,module,status,x_m\n1700000000000001,3,converged,0.25\n1,2,3,4.5\n");
  std::remove(path.c_str());
}

TEST(CsvWriterTest, ColumnCountMismatchThrows) {
  const std::string path = TempPath("civnav_csv_mismatch.csv");
  CsvWriter w(path, {"a", "b"});
  EXPECT_THROW(w.Row({1, 2, 3}), std::invalid_argument);
  auto r = w.Begin();
  r.Int(1);
  try {
    r.End();
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), path + ": row 1 has 1 columns, the header has 2");
  }
  w.Flush();
  EXPECT_EQ(w.rows(), 0u);
  EXPECT_EQ(ReadAll(path), "a,b\n");
  std::remove(path.c_str());
}

TEST(CsvWriterTest, UnopenablePathIsNamed) {
  try {
    CsvWriter w("no_such_dir/out.csv", {"a"});
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "cannot open no_such_dir/out.csv for writing");
  }
}

TEST(CsvRoundTripTest, WriterThenReader) {
  const std::string path = TempPath("civnav_csv_roundtrip.csv");
  const std::vector<double> reals = {0.1, -1e-310, 123456789.123456789, 1.0 / 3.0, 6.02214076e23};
  {
    CsvWriter w(path, {"utime", "label", "value"});
    int64_t t = -5;
    for (double v : reals) {
      w.Begin().Int(t++).Str("a,\"b\"\nc").Real(v).End();
    }
    w.Begin().Int(std::numeric_limits<int64_t>::max()).Str("").Real(0).End();
  }
  CsvReader r(path);
  EXPECT_EQ(r.header(), (std::vector<std::string>{"utime", "label", "value"}));
  EXPECT_EQ(r.Column("label"), 1);
  EXPECT_EQ(r.Column("nope"), -1);
  std::vector<std::string> f;
  int64_t t = -5;
  size_t expected_line = 2;
  for (double v : reals) {
    ASSERT_TRUE(r.Next(&f));
    EXPECT_EQ(r.line(), expected_line);
    expected_line += 2;  // the label holds a line break
    ASSERT_EQ(f.size(), 3u);
    EXPECT_EQ(std::stoll(f[0]), t++);
    EXPECT_EQ(f[1], "a,\"b\"\nc");
    EXPECT_EQ(std::strtod(f[2].c_str(), nullptr), v) << f[2];
  }
  ASSERT_TRUE(r.Next(&f));
  EXPECT_EQ(f, (std::vector<std::string>{"9223372036854775807", "", "0"}));
  EXPECT_FALSE(r.Next(&f));
  EXPECT_FALSE(r.Next(&f));
  std::remove(path.c_str());
}

TEST(CsvReaderTest, CrLfBlankLinesAndQuotedFields) {
  const std::string path = TempPath("civnav_csv_read.csv");
  WriteAll(path, "a,b,c\r\n\r\n1,\"x,y\",3\r\n\n,,\r\n\"q\"\"uote\",\"\",z\r\n");
  CsvReader r(path);
  EXPECT_EQ(r.line(), 1u);
  std::vector<std::string> f;
  ASSERT_TRUE(r.Next(&f));
  EXPECT_EQ(f, (std::vector<std::string>{"1", "x,y", "3"}));
  EXPECT_EQ(r.line(), 3u);
  ASSERT_TRUE(r.Next(&f));
  EXPECT_EQ(f, (std::vector<std::string>{"", "", ""}));
  EXPECT_EQ(r.line(), 5u);
  ASSERT_TRUE(r.Next(&f));
  EXPECT_EQ(f, (std::vector<std::string>{"q\"uote", "", "z"}));
  EXPECT_EQ(r.line(), 6u);
  EXPECT_FALSE(r.Next(&f));
  std::remove(path.c_str());
}

TEST(CsvReaderTest, ErrorsNameFileAndLine) {
  const std::string path = TempPath("civnav_csv_bad.csv");
  WriteAll(path, "a,b\n1,2\n3\n");
  {
    CsvReader r(path);
    std::vector<std::string> f;
    ASSERT_TRUE(r.Next(&f));
    try {
      r.Next(&f);
      FAIL() << "no throw";
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()), path + ":3: 1 fields, the header has 2");
    }
  }
  WriteAll(path, "a,b\n1,\"open\n");
  {
    CsvReader r(path);
    std::vector<std::string> f;
    try {
      r.Next(&f);
      FAIL() << "no throw";
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()), path + ":2: quoted field is not closed");
    }
  }
  WriteAll(path, "a,b\n\"x\"y,2\n");
  {
    CsvReader r(path);
    std::vector<std::string> f;
    EXPECT_THROW(r.Next(&f), std::runtime_error);
  }
  WriteAll(path, "\n\n");
  EXPECT_THROW(CsvReader r(path), std::runtime_error);
  std::remove(path.c_str());
  try {
    CsvReader r("no_such_dir/in.csv");
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "cannot open no_such_dir/in.csv for reading");
  }
}

}  // namespace
}  // namespace civnav
