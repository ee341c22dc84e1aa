#include "civnav/plot/plot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace fs = std::filesystem;
using namespace civnav::plot;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

class PlotTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::random_device rd;
    dir_ = fs::temp_directory_path() /
           ("civnav_plot_" + std::string(info->name()) + "_" + std::to_string(rd()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

cv::Mat Load(const std::string& path) {
  EXPECT_TRUE(fs::exists(path)) << path;
  cv::Mat m = cv::imread(path, cv::IMREAD_COLOR);
  EXPECT_FALSE(m.empty()) << path;
  return m;
}

std::string Bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

// Pixels within `tol` (sum of absolute channel differences) of an RGB colour, in the given
// fraction of the image (defaults roughly to the inside of a single panel's plot area).
int CountNear(const cv::Mat& m, Rgb c, int tol = 60, double fx0 = 0.12, double fy0 = 0.1,
              double fx1 = 0.96, double fy1 = 0.82) {
  int n = 0;
  for (int y = int(fy0 * m.rows); y < int(fy1 * m.rows); ++y) {
    for (int x = int(fx0 * m.cols); x < int(fx1 * m.cols); ++x) {
      const cv::Vec3b& p = m.at<cv::Vec3b>(y, x);
      if (std::abs(p[0] - c.b) + std::abs(p[1] - c.g) + std::abs(p[2] - c.r) < tol) {
        ++n;
      }
    }
  }
  return n;
}

Series Sine(int n, double phase = 0) {
  Series s;
  s.label = "sine";
  for (int i = 0; i < n; ++i) {
    const double t = 10.0 * i / (n - 1);
    s.x.push_back(t);
    s.y.push_back(std::sin(t + phase));
  }
  return s;
}

}  // namespace

TEST(NiceTicks, UnitIntervalInFifths) {
  const std::vector<double> t = NiceTicks(0, 1, 5);
  const std::vector<double> want = {0, 0.2, 0.4, 0.6, 0.8, 1.0};
  ASSERT_EQ(t.size(), want.size());
  for (size_t i = 0; i < t.size(); ++i) {
    EXPECT_DOUBLE_EQ(t[i], want[i]) << i;
  }
}

TEST(NiceTicks, OneTwoFiveSteps) {
  EXPECT_EQ(NiceTicks(0, 100, 4), (std::vector<double>{0, 20, 40, 60, 80, 100}));
  EXPECT_EQ(NiceTicks(-3.7, 12.2, 5), (std::vector<double>{0, 5, 10}));
  EXPECT_EQ(NiceTicks(1, 0, 5), NiceTicks(0, 1, 5));  // reversed bounds
  const auto small = NiceTicks(1e-6, 5e-6, 4);
  ASSERT_EQ(small.size(), 5u);
  EXPECT_NEAR(small.front(), 1e-6, 1e-18);
  EXPECT_NEAR(small.back(), 5e-6, 1e-18);
  // Every step is 1, 2 or 5 times a power of ten.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1e4, 1e4);
  for (int i = 0; i < 200; ++i) {
    double a = u(rng), b = a + std::pow(10.0, u(rng) / 2000.0);
    const auto t = NiceTicks(a, b, 6);
    ASSERT_GE(t.size(), 2u) << a << " " << b;
    const double step = t[1] - t[0];
    const double m = step / std::pow(10.0, std::floor(std::log10(step) + 1e-6));
    EXPECT_TRUE(std::fabs(m - 1) < 1e-6 || std::fabs(m - 2) < 1e-6 || std::fabs(m - 5) < 1e-6)
        << step;
    EXPECT_GE(t.front(), a - 1e-9 * std::fabs(a));
    EXPECT_LE(t.back(), b + 1e-9 * std::fabs(b));
    EXPECT_LE(t.size(), 15u);
  }
}

TEST(NiceTicks, DegenerateInput) {
  EXPECT_EQ(NiceTicks(3, 3, 5), (std::vector<double>{3}));
  EXPECT_TRUE(NiceTicks(kNaN, 1, 5).empty());
  EXPECT_TRUE(NiceTicks(0, kInf, 5).empty());
  EXPECT_FALSE(NiceTicks(0, 1, 0).empty());
}

TEST(FormatTick, Compact) {
  EXPECT_EQ(FormatTick(0.30000000004, 0.1), "0.3");
  EXPECT_EQ(FormatTick(0.1 + 0.2, 0.1), "0.3");
  EXPECT_EQ(FormatTick(1e-6, 1e-6), "1e-06");
  EXPECT_EQ(FormatTick(1.2e-6, 2e-7), "1.2e-06");
  EXPECT_EQ(FormatTick(0, 0.1), "0");
  EXPECT_EQ(FormatTick(-1e-17, 0.1), "0");
  EXPECT_EQ(FormatTick(-0.2, 0.2), "-0.2");
  EXPECT_EQ(FormatTick(2.5, 0.5), "2.5");
  EXPECT_EQ(FormatTick(3.0, 0.5), "3");
  EXPECT_EQ(FormatTick(1200, 200), "1200");
  EXPECT_EQ(FormatTick(250000, 50000), "250000");
  EXPECT_EQ(FormatTick(2e6, 5e5), "2e+06");
  EXPECT_EQ(FormatTick(1.5e6, 5e5), "1.5e+06");
  EXPECT_EQ(FormatTick(0.001, 0.001), "0.001");
  EXPECT_EQ(FormatTick(1e9, 1e9), "1e+09");
  EXPECT_EQ(FormatTick(1.00002, 2e-5), "1.00002");
  EXPECT_EQ(FormatTick(1700000010.0, 10), "1700000010");
  for (double v : NiceTicks(0, 1, 10)) {
    EXPECT_LE(FormatTick(v, 0.1).size(), 3u) << FormatTick(v, 0.1);
  }
}

TEST(Palette, FixedAndWrapping) {
  EXPECT_EQ(PaletteSize(), 8);
  const Rgb c = PaletteColor(0);
  EXPECT_EQ(c.r, 0);
  EXPECT_EQ(c.g, 114);
  EXPECT_EQ(c.b, 178);
  const Rgb w = PaletteColor(PaletteSize());
  EXPECT_EQ(w.r, c.r);
  const Rgb neg = PaletteColor(-1);
  const Rgb last = PaletteColor(PaletteSize() - 1);
  EXPECT_EQ(neg.r, last.r);
  EXPECT_EQ(neg.g, last.g);
}

TEST_F(PlotTest, SinglePanelSizeAndSeriesColour) {
  Axes ax;
  ax.title = "Sine";
  ax.xlabel = "time [s]";
  ax.ylabel = "amplitude [m]";
  ax.series.push_back(Sine(500));
  Series s2 = Sine(500, 1.5);
  s2.label = "shifted";
  ax.series.push_back(s2);
  const std::string p = Path("single.png");
  ASSERT_NO_THROW(SavePng(ax, p));
  const cv::Mat m = Load(p);
  EXPECT_EQ(m.cols, 900);
  EXPECT_EQ(m.rows, 360);
  EXPECT_GT(CountNear(m, PaletteColor(0)), 400);  // first series: palette 0
  EXPECT_GT(CountNear(m, PaletteColor(1)), 400);  // second auto colour: palette 1
  EXPECT_LT(CountNear(m, PaletteColor(2)), 20);   // nothing in the third colour
  // White background at the corner.
  EXPECT_EQ(m.at<cv::Vec3b>(1, 1), cv::Vec3b(255, 255, 255));
}

TEST_F(PlotTest, ExplicitColourAndStyles) {
  Axes ax;
  for (Style st : {Style::kLine, Style::kPoints, Style::kLinePoints}) {
    Series s = Sine(60, int(st));
    s.style = st;
    s.color = 3 + int(st);
    s.label = "style " + std::to_string(int(st));
    ax.series.push_back(s);
  }
  const std::string p = Path("styles.png");
  ASSERT_NO_THROW(SavePng(ax, p));
  const cv::Mat m = Load(p);
  for (int c = 3; c < 6; ++c) {
    EXPECT_GT(CountNear(m, PaletteColor(c)), 100) << c;
  }
}

TEST_F(PlotTest, GridOfPanels) {
  Figure f;
  f.columns = 2;
  f.panel_width = 400;
  f.panel_height = 300;
  for (int i = 0; i < 3; ++i) {
    Axes ax;
    ax.title = "panel " + std::to_string(i);
    ax.series.push_back(Sine(100, i));
    f.panels.push_back(ax);
  }
  const std::string p = Path("grid.png");
  ASSERT_NO_THROW(SavePng(f, p));
  cv::Mat m = Load(p);
  EXPECT_EQ(m.cols, 800);
  EXPECT_EQ(m.rows, 600);
  // Each of the three panels has its (palette 0) series; the fourth cell is empty.
  EXPECT_GT(CountNear(m, PaletteColor(0), 60, 0.06, 0.05, 0.48, 0.45), 100);
  EXPECT_GT(CountNear(m, PaletteColor(0), 60, 0.56, 0.05, 0.98, 0.45), 100);
  EXPECT_GT(CountNear(m, PaletteColor(0), 60, 0.06, 0.55, 0.48, 0.95), 100);
  EXPECT_EQ(CountNear(m, PaletteColor(0), 60, 0.52, 0.52, 1.0, 1.0), 0);

  f.title = "Figure title";
  ASSERT_NO_THROW(SavePng(f, p));
  m = Load(p);
  EXPECT_EQ(m.cols, 800);
  EXPECT_GT(m.rows, 600);
}

TEST_F(PlotTest, NaNAndInfPointsAreGaps) {
  Axes ax;
  Series s = Sine(400);
  for (size_t i = 100; i < 150; ++i) {
    s.y[i] = kNaN;
  }
  s.y[300] = kInf;
  s.x[310] = -kInf;
  s.band_lo = s.y;
  s.band_hi = s.y;
  for (size_t i = 0; i < s.y.size(); ++i) {
    s.band_lo[i] -= 0.2;
    s.band_hi[i] += 0.2;
  }
  s.band_hi[5] = kNaN;
  ax.series.push_back(s);
  const std::string p = Path("nan.png");
  ASSERT_NO_THROW(SavePng(ax, p));
  EXPECT_GT(CountNear(Load(p), PaletteColor(0)), 300);
}

TEST_F(PlotTest, AllNaNSeriesAndEmptyPanelsSayNoData) {
  Figure f;
  Axes a;
  a.title = "all NaN";
  Series s;
  s.x = {kNaN, 1};
  s.y = {1, kNaN};
  a.series.push_back(s);
  f.panels.push_back(a);
  f.panels.push_back(Axes{});  // no series at all
  const std::string p = Path("empty.png");
  ASSERT_NO_THROW(SavePng(f, p));
  const cv::Mat m = Load(p);
  EXPECT_EQ(m.cols, 900);
  EXPECT_EQ(m.rows, 720);
  // An entirely empty figure still gives an image.
  ASSERT_NO_THROW(SavePng(Figure{}, p));
  EXPECT_EQ(Load(p).rows, 360);
}

TEST_F(PlotTest, SizeMismatchThrows) {
  Axes ax;
  Series s;
  s.label = "bad";
  s.x = {1, 2, 3};
  s.y = {1, 2};
  ax.series.push_back(s);
  try {
    SavePng(ax, Path("bad.png"));
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad"), std::string::npos) << msg;
    EXPECT_NE(msg.find('3'), std::string::npos) << msg;
  }
  EXPECT_FALSE(fs::exists(Path("bad.png")));

  ax.series[0].y = {1, 2, 3};
  ax.series[0].band_lo = {0, 0};
  ax.series[0].band_hi = {2, 2};
  EXPECT_THROW(SavePng(ax, Path("bad.png")), std::runtime_error);

  Axes lim;
  lim.series.push_back(Sine(10));
  lim.xlim = std::make_pair(1.0, 1.0);
  EXPECT_THROW(SavePng(lim, Path("bad.png")), std::runtime_error);
  lim.xlim.reset();
  lim.ylim = std::make_pair(1.0, -1.0);
  EXPECT_THROW(SavePng(lim, Path("bad.png")), std::runtime_error);

  Figure f;
  f.panel_width = 10;
  EXPECT_THROW(SavePng(f, Path("bad.png")), std::runtime_error);
  f.panel_width = 900;
  f.columns = 0;
  EXPECT_THROW(SavePng(f, Path("bad.png")), std::runtime_error);
}

TEST_F(PlotTest, UnwritablePathThrowsNamingIt) {
  Axes ax;
  ax.series.push_back(Sine(10));
  const std::string p = Path("no_such_dir/sub/plot.png");
  try {
    SavePng(ax, p);
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

TEST_F(PlotTest, Deterministic) {
  Figure f;
  f.columns = 2;
  f.title = "determinism";
  Axes a;
  a.title = "with band";
  Series s = Sine(2000);
  s.label = "estimate";
  s.band_lo = s.y;
  s.band_hi = s.y;
  for (size_t i = 0; i < s.y.size(); ++i) {
    s.band_lo[i] -= 0.3;
    s.band_hi[i] += 0.3;
  }
  a.series.push_back(s);
  f.panels.push_back(a);
  Axes b = a;
  b.equal_aspect = true;
  f.panels.push_back(b);
  SavePng(f, Path("a.png"));
  SavePng(f, Path("b.png"));
  const std::string x = Bytes(Path("a.png")), y = Bytes(Path("b.png"));
  EXPECT_FALSE(x.empty());
  EXPECT_EQ(x, y);
}

TEST_F(PlotTest, BandIsSemiTransparent) {
  Axes ax;
  Series s = Sine(300);
  s.band_lo = s.y;
  s.band_hi = s.y;
  for (size_t i = 0; i < s.y.size(); ++i) {
    s.band_lo[i] -= 0.4;
    s.band_hi[i] += 0.4;
  }
  ax.series.push_back(s);
  const std::string p = Path("band.png");
  SavePng(ax, p);
  const cv::Mat m = Load(p);
  // A light tint of the series colour, not the colour itself, fills the band.
  const Rgb c = PaletteColor(0);
  auto tint = [](unsigned char v) { return static_cast<unsigned char>(0.22 * v + 0.78 * 255); };
  const Rgb light{tint(c.r), tint(c.g), tint(c.b)};
  EXPECT_GT(CountNear(m, light, 12), 5000);
  EXPECT_GT(CountNear(m, c), 400);
}

TEST_F(PlotTest, EqualAspectCircleIsRound) {
  Axes ax;
  ax.equal_aspect = true;
  ax.legend = LegendPos::kNone;
  Series s;
  for (int i = 0; i <= 360; ++i) {
    s.x.push_back(5 + 2 * std::cos(i * M_PI / 180));
    s.y.push_back(-1 + 2 * std::sin(i * M_PI / 180));
  }
  ax.series.push_back(s);
  const std::string p = Path("circle.png");
  SavePng(ax, p);
  const cv::Mat m = Load(p);
  int x0 = m.cols, x1 = -1, y0 = m.rows, y1 = -1;
  const Rgb c = PaletteColor(0);
  for (int y = 0; y < m.rows; ++y) {
    for (int x = 0; x < m.cols; ++x) {
      const cv::Vec3b& q = m.at<cv::Vec3b>(y, x);
      if (std::abs(q[0] - c.b) + std::abs(q[1] - c.g) + std::abs(q[2] - c.r) < 60) {
        x0 = std::min(x0, x);
        x1 = std::max(x1, x);
        y0 = std::min(y0, y);
        y1 = std::max(y1, y);
      }
    }
  }
  ASSERT_GT(x1, x0);
  EXPECT_NEAR(x1 - x0, y1 - y0, 3);
  EXPECT_GT(y1 - y0, 200);
}

TEST_F(PlotTest, TenThousandPointSeriesWithBandRenders) {
  Axes ax;
  ax.title = "10k points";
  Series s;
  s.label = "noise";
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0, 1);
  for (int i = 0; i < 10000; ++i) {
    s.x.push_back(i * 0.01);
    s.y.push_back(std::sin(i * 0.001) + 0.1 * n(rng));
  }
  s.band_lo = s.y;
  s.band_hi = s.y;
  for (auto& v : s.band_lo) {
    v -= 0.2;
  }
  for (auto& v : s.band_hi) {
    v += 0.2;
  }
  ax.series.push_back(s);
  const std::string p = Path("fast.png");
  SavePng(ax, p);  // its speed is measured by no unit test: this checks a long series renders
  const cv::Mat img = cv::imread(p);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 900);
}

TEST_F(PlotTest, NonAsciiLabelsAndOutOfRangeDataDoNotCrash) {
  Axes ax;
  ax.title =
      "\xC2\xB1"
      "2\xCF\x83 bound \xE2\x82\xAC";
  ax.ylabel = "\xCE\x94x [\xC2\xB5m]";
  Series s;
  s.label = "huge";
  s.x = {0, 1, 2, 3};
  s.y = {1e300, -1e300, 0.5, 1e-300};
  ax.series.push_back(s);
  ax.xlim = std::make_pair(0.5, 2.5);
  ax.ylim = std::make_pair(0.0, 1.0);
  ASSERT_NO_THROW(SavePng(ax, Path("odd.png")));
  EXPECT_GT(CountNear(Load(Path("odd.png")), PaletteColor(0)), 100);
}

namespace {

TEST_F(PlotTest, ImageOverlayKeepsThePixelsAndDrawsEachPointAsOnePixel) {
  std::vector<unsigned char> grey(40 * 30);
  for (size_t i = 0; i < grey.size(); ++i) grey[i] = static_cast<unsigned char>(i % 200);
  ImageOverlay o;
  o.width = 40;
  o.height = 30;
  o.channels = 1;
  o.stride = 40;
  o.data = grey.data();
  o.points = {{10.2, 5.4}, {39.0, 29.0}, {-3, 4}, {kNaN, 2}, {100, 100}};  // 3 off the image
  o.color = 1;
  SaveImagePng(o, Path("overlay.png"));
  const cv::Mat m = Load(Path("overlay.png"));
  ASSERT_EQ(m.cols, 40);
  ASSERT_EQ(m.rows, 30);
  const Rgb c = PaletteColor(1);
  int changed = 0;
  for (int v = 0; v < 30; ++v)
    for (int u = 0; u < 40; ++u) {
      const cv::Vec3b p = m.at<cv::Vec3b>(v, u);
      const bool point = (u == 10 && v == 5) || (u == 39 && v == 29);
      if (point) {
        EXPECT_EQ(p, cv::Vec3b(c.b, c.g, c.r)) << u << "," << v;
      } else {
        const unsigned char g = grey[v * 40 + u];
        changed += p != cv::Vec3b(g, g, g);
      }
    }
  EXPECT_EQ(changed, 0);
  SaveImagePng(o, Path("again.png"));
  EXPECT_EQ(Bytes(Path("overlay.png")), Bytes(Path("again.png")));  // deterministic
  o.stride = 10;                                                    // less than a row
  EXPECT_THROW(SaveImagePng(o, Path("bad.png")), std::runtime_error);
  o.stride = 40;
  o.channels = 2;
  EXPECT_THROW(SaveImagePng(o, Path("bad.png")), std::runtime_error);
}

}  // namespace
