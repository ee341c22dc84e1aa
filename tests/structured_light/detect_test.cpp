#include "civnav/structured_light/detect.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "test_util.h"

namespace civnav::structured_light {
namespace {

using testing::Line;
using testing::Render;
using testing::Rms;

constexpr int kW = 640, kH = 480;

double TrueCentre(int u) { return 240 + 60 * std::sin(u / 90.0) + 0.013 * u; }

DetectorSettings Settings(double sigma) {
  DetectorSettings s;
  s.threshold = 40;
  s.expected_width_px = 2.3548 * sigma;  // FWHM
  return s;
}

std::vector<double> Errors(const Detection& d, const std::function<double(int)>& truth,
                           int* found = nullptr) {
  std::vector<double> e;
  for (int u = 0; u < static_cast<int>(d.columns.size()); ++u)
    if (d.columns[u].found) e.push_back(d.columns[u].row - truth(u));
  if (found) *found = static_cast<int>(e.size());
  return e;
}

TEST(DetectSettings, InvalidValuesAreNamed) {
  DetectorSettings s;
  std::string e;
  EXPECT_TRUE(s.IsValid(&e)) << e;
  s.expected_width_px = 0;
  EXPECT_FALSE(s.IsValid(&e));
  EXPECT_NE(e.find("expected_width_px"), std::string::npos) << e;
  s = DetectorSettings{};
  s.saturation_level = 30;
  EXPECT_FALSE(s.IsValid(&e));
  EXPECT_NE(e.find("saturation_level"), std::string::npos) << e;
  s = DetectorSettings{};
  s.break_cost = -0.1;
  EXPECT_FALSE(s.IsValid(&e));
  EXPECT_NE(e.find("break_cost"), std::string::npos) << e;
  ReferenceSettings r;
  r.kernel_rows = 4;
  EXPECT_FALSE(r.IsValid(&e));
  EXPECT_NE(e.find("kernel_rows"), std::string::npos) << e;
  const IntensityImage im = Render(
      8, 8, 0, [](int) { return std::vector<Line>{}; }, 0, 1);
  s = DetectorSettings{};
  s.threshold = -1;
  EXPECT_THROW(DetectStripe(im, s), std::invalid_argument);
  const RowGate gate(3);
  EXPECT_THROW(DetectStripe(im, DetectorSettings{}, &gate), std::invalid_argument);
}

TEST(LaserColourParse, ChannelsAndDifferences) {
  std::string e;
  const auto rg = LaserColour::Parse("red-green", &e);
  ASSERT_TRUE(rg) << e;
  EXPECT_EQ(rg->r, 1);
  EXPECT_EQ(rg->g, -1);
  EXPECT_EQ(rg->b, 0);
  EXPECT_TRUE(LaserColour::Parse("blue", &e));
  EXPECT_TRUE(LaserColour::Parse("grey", &e));
  EXPECT_FALSE(LaserColour::Parse("red-red", &e));
  EXPECT_FALSE(LaserColour::Parse("purple", &e));
  EXPECT_NE(e.find("\"purple\""), std::string::npos) << e;
}

TEST(Detect, KnownGaussianCentresAreFoundSubPixel) {
  for (double sigma : {1.0, 2.0, 3.0}) {
    const IntensityImage im = Render(
        kW, kH, 20,
        [&](int u) {
          return std::vector<Line>{{TrueCentre(u), sigma, 180}};
        },
        5.0, 42);
    for (auto centre : {DetectorSettings::Centre::kCentroid, DetectorSettings::Centre::kParabola,
                        DetectorSettings::Centre::kGaussian}) {
      DetectorSettings s = Settings(sigma);
      s.centre = centre;
      const Detection d = DetectStripe(im, s);
      int found = 0;
      const std::vector<double> e = Errors(d, TrueCentre, &found);
      EXPECT_EQ(found, kW) << "sigma " << sigma;
      EXPECT_EQ(d.found, kW);
      // Noise sigma 5 of a 180 peak: the centroid's RMS error is a few hundredths of a pixel.
      EXPECT_LT(Rms(e), sigma <= 1 ? 0.12 : 0.1)
          << "sigma " << sigma << " centre " << static_cast<int>(centre);
      for (const StripeCentre& c : d.columns) {
        EXPECT_FALSE(c.saturated);
        // The highest sample of a narrow stripe lies up to half a pixel off its centre.
        EXPECT_GT(c.peak_contrast, 180 * std::exp(-0.125 / (sigma * sigma)) - 20);
        EXPECT_LT(c.peak_contrast, 180 + 20);
        EXPECT_NEAR(c.width_px, 2.3548 * sigma, 0.35 * sigma + 0.6);
      }
    }
  }
}

TEST(Detect, NoiseFreeGaussianFitIsExact) {
  const IntensityImage im = Render(
      kW, 64, 0,
      [](int u) {
        return std::vector<Line>{{20 + u / 64.0, 1.5, 250}};
      },
      0, 1);
  DetectorSettings s = Settings(1.5);
  s.centre = DetectorSettings::Centre::kGaussian;
  s.threshold = 10;
  const Detection d = DetectStripe(im, s);
  // Rounding to 8 bits is the only error left.
  EXPECT_LT(Rms(Errors(d, [](int u) { return 20 + u / 64.0; })), 0.02);
}

// Reflections as civnav-sim will draw them: in 20% of the columns, 30-120% of the true peak,
// 1-3x its width, 10-100 px away.
struct Reflections {
  std::vector<bool> has;
  std::vector<Line> line;
};
Reflections DrawReflections(double sigma, double amplitude, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> p(0, 1), amp(0.3, 1.2), wid(1, 3), dist(10, 100);
  Reflections r;
  r.has.resize(kW);
  r.line.resize(kW);
  for (int u = 0; u < kW; ++u) {
    r.has[u] = p(rng) < 0.2;
    const double side = p(rng) < 0.5 ? -1 : 1;
    r.line[u] = {TrueCentre(u) + side * dist(rng), sigma * wid(rng), amplitude * amp(rng)};
  }
  return r;
}

TEST(Detect, TheRightRegionDespiteBrighterWiderReflections) {
  for (double sigma : {1.0, 2.0, 3.0}) {
    const Reflections refl = DrawReflections(sigma, 180, 9);
    const IntensityImage im = Render(
        kW, kH, 20,
        [&](int u) {
          std::vector<Line> l{{TrueCentre(u), sigma, 180}};
          if (refl.has[u]) l.push_back(refl.line[u]);
          return l;
        },
        5.0, 17);
    auto right_fraction = [&](const DetectorSettings& s) {
      const Detection d = DetectStripe(im, s);
      int with = 0, right = 0;
      for (int u = 0; u < kW; ++u) {
        if (!refl.has[u]) continue;
        ++with;
        if (d.columns[u].found && std::abs(d.columns[u].row - TrueCentre(u)) < 2) ++right;
      }
      return static_cast<double>(right) / with;
    };
    EXPECT_GE(right_fraction(Settings(sigma)), 0.99) << "sigma " << sigma;
    DetectorSettings path = Settings(sigma);
    path.continuity = DetectorSettings::Continuity::kPath;
    EXPECT_GE(right_fraction(path), 0.99) << "sigma " << sigma << ", continuity = path";
    // By brightness alone (no width or continuity terms) many reflection columns go wrong.
    DetectorSettings brightest = Settings(sigma);
    brightest.width_weight = 0;
    brightest.continuity_weight = 0;
    EXPECT_LT(right_fraction(brightest), 0.85) << "sigma " << sigma;
  }
}

TEST(Detect, SaturatedPlateauGivesItsCentreFlagged) {
  const IntensityImage im = Render(
      kW, kH, 20,
      [](int u) {
        return std::vector<Line>{{TrueCentre(u), 2.0, 600}};
      },
      0, 3);
  const Detection d = DetectStripe(im, Settings(2.0));
  ASSERT_EQ(d.found, kW);
  for (int u = 0; u < kW; ++u) {
    EXPECT_TRUE(d.columns[u].saturated);
    EXPECT_NEAR(d.columns[u].row, TrueCentre(u), 0.5);
  }
}

TEST(Detect, EmptyFramesAndTheRangeGateAreCounted) {
  const IntensityImage dark = Render(
      kW, kH, 20, [](int) { return std::vector<Line>{}; }, 3.0, 5);
  Detection d = DetectStripe(dark, Settings(2));
  EXPECT_EQ(d.found, 0);
  EXPECT_EQ(d.empty, kW);
  const IntensityImage im = Render(
      kW, kH, 20,
      [](int) {
        return std::vector<Line>{{100, 2, 180}, {300, 2, 120}};
      },
      0, 5);
  RowGate gate(kW, {200.0, 479.0});
  for (int u = 0; u < 100; ++u) gate[u] = {0, 50};  // nothing there
  d = DetectStripe(im, Settings(2), &gate);
  EXPECT_EQ(d.gated, 100);
  EXPECT_EQ(d.found, kW - 100);
  for (int u = 100; u < kW; ++u) EXPECT_NEAR(d.columns[u].row, 300, 0.05);
}

TEST(Detect, ColourDifferenceKeepsARedStripeOnAWarmBackground) {
  // Warm background (R 150, G 110, B 60) brighter in red than the threshold; a red stripe.
  std::vector<uint8_t> rgb(static_cast<size_t>(kW) * kH * 3), bgr(rgb.size());
  const IntensityImage stripe = Render(
      kW, kH, 0,
      [](int u) {
        return std::vector<Line>{{TrueCentre(u), 2.0, 100}};
      },
      0, 1);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const size_t i = static_cast<size_t>(v) * kW + u;
      const uint8_t R = static_cast<uint8_t>(std::min(255, 150 + stripe.data[i]));
      const uint8_t G = 110, B = 60;
      rgb[3 * i] = R, rgb[3 * i + 1] = G, rgb[3 * i + 2] = B;
      bgr[3 * i] = B, bgr[3 * i + 1] = G, bgr[3 * i + 2] = R;
    }
  ImageView view{kW, kH, 3 * kW, ImageView::Format::kRgb8, rgb.data()};
  DetectorSettings s = Settings(2);
  s.threshold = 60;
  s.colour = *LaserColour::Parse("red", nullptr);
  // In red alone the background is above the threshold everywhere: one region per column.
  const IntensityImage red = ToIntensity(view, s.colour);
  EXPECT_GT(*std::min_element(red.data.begin(), red.data.end()), s.threshold);
  EXPECT_EQ(red.at(5, 5), 150);
  Detection d;
  s.colour = *LaserColour::Parse("red-green", nullptr);
  for (const ImageView& in :
       {view, ImageView{kW, kH, 3 * kW, ImageView::Format::kBgr8, bgr.data()}}) {
    const IntensityImage rg = ToIntensity(in, s.colour);
    EXPECT_EQ(rg.at(5, 5), 40);  // R - G of the background
    d = DetectStripe(rg, s);
    EXPECT_LT(Rms(Errors(d, TrueCentre)), 0.05);
    EXPECT_EQ(d.found, kW);
  }
  std::string e;
  EXPECT_FALSE((ImageView{kW, kH, kW, ImageView::Format::kRgb8, rgb.data()}.IsValid(&e)));
  EXPECT_NE(e.find("stride"), std::string::npos) << e;
}

// The reusable detector gives DetectStripe's results exactly: on a grey image read in place with
// a row stride wider than the image, on the same image as BGR8 (grey in every channel, luminance
// weights), frame after frame with one detector (its memory reused), for both continuity rules.
TEST(StripeDetector, EqualsDetectStripeInPlaceColourAndFrameAfterFrame) {
  auto equal = [](const Detection& a, const Detection& b) {
    ASSERT_EQ(a.columns.size(), b.columns.size());
    EXPECT_EQ(a.found, b.found);
    EXPECT_EQ(a.empty, b.empty);
    EXPECT_EQ(a.gated, b.gated);
    EXPECT_EQ(a.unsupported, b.unsupported);
    for (size_t u = 0; u < a.columns.size(); ++u) {
      EXPECT_EQ(a.columns[u].found, b.columns[u].found) << u;
      EXPECT_EQ(a.columns[u].row, b.columns[u].row) << u;
      EXPECT_EQ(a.columns[u].width_px, b.columns[u].width_px) << u;
      EXPECT_EQ(a.columns[u].peak_contrast, b.columns[u].peak_contrast) << u;
    }
  };
  for (const auto continuity :
       {DetectorSettings::Continuity::kNeighbours, DetectorSettings::Continuity::kPath}) {
    DetectorSettings s = Settings(1.5);
    s.continuity = continuity;
    StripeDetector detector(s);
    Detection got;
    for (int frame = 0; frame < 3; ++frame) {
      const IntensityImage im = Render(
          kW, kH, 20,
          [&](int u) {
            std::vector<Line> l{{TrueCentre(u) + 30 * frame, 1.5, 200}};
            if ((u / 16 + frame) % 5 == 0) l.push_back({TrueCentre(u) + 30 * frame + 40, 3, 150});
            return l;
          },
          5.1, 70 + frame);
      const Detection want = DetectStripe(im, s);
      const int stride = kW + 13;
      std::vector<uint8_t> wide(static_cast<size_t>(stride) * kH, 255),
          bgr(static_cast<size_t>(kW) * kH * 3);
      for (int v = 0; v < kH; ++v)
        for (int u = 0; u < kW; ++u) {
          wide[static_cast<size_t>(v) * stride + u] = im.at(u, v);
          for (int c = 0; c < 3; ++c) bgr[(static_cast<size_t>(v) * kW + u) * 3 + c] = im.at(u, v);
        }
      detector.Detect(ImageView{kW, kH, stride, ImageView::Format::kGray8, wide.data()}, nullptr,
                      &got);
      equal(got, want);
      detector.Detect(ImageView{kW, kH, 3 * kW, ImageView::Format::kBgr8, bgr.data()}, nullptr,
                      &got);
      equal(got, want);
      EXPECT_GT(want.found, kW * 9 / 10);
    }
  }
}

TEST(Detect, ReferenceAndFastPathsAgreeInRawPixels) {
  const Camera cam(testing::DistortedCamera());
  for (double sigma : {1.0, 2.0, 3.0}) {
    const IntensityImage im = Render(
        kW, kH, 20,
        [&](int u) {
          return std::vector<Line>{{TrueCentre(u), sigma, 180}};
        },
        5.0, 23);
    const Detection fast = DetectStripe(im, Settings(sigma));
    ReferenceSettings rs;
    rs.kernel_rows = 2 * static_cast<int>(std::round(sigma)) + 1;
    rs.threshold = 40;
    const std::vector<ReferenceCentre> ref = DetectReference(im, cam, rs);
    std::vector<double> diff;
    int other = 0;
    for (const ReferenceCentre& c : ref) {
      const int k = static_cast<int>(std::floor(c.raw.x()));
      if (k < 0 || k + 1 >= kW || !fast.columns[k].found || !fast.columns[k + 1].found) continue;
      const double a = c.raw.x() - k;
      const double v = (1 - a) * fast.columns[k].row + a * fast.columns[k + 1].row;
      if (std::abs(c.raw.y() - v) < 2)
        diff.push_back(c.raw.y() - v);
      else
        ++other;
    }
    EXPECT_GT(diff.size(), 500u) << "sigma " << sigma;
    EXPECT_EQ(other, 0);
    EXPECT_LT(Rms(diff), 0.15) << "sigma " << sigma;
  }
}

// The failure modes of the Khera images (docs/stripe.md, "Real images"), rendered: an occluder
// hides the stripe over columns 200-299 and shows there a dim bright-ish texture whose one lobe
// per column jumps from column to column; over columns 400-439 a textured object above the
// stripe (a red hose reel) is brighter than the stripe, its lobes wandering over rows 20-60.
// continuity = neighbours publishes a point in every such column; continuity = path leaves the
// occluded columns empty (counted as unsupported) and keeps the stripe under the object.
TEST(DetectPath, OccludedColumnsAndABrightTexturedObjectLoseToTheStripe) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> row(30, 450), obj(20, 60), amp(60, 110);
  std::vector<double> junk(kW), junk_amp(kW), object(kW), object_amp(kW);
  for (int u = 0; u < kW; ++u) {
    junk[u] = row(rng);
    junk_amp[u] = amp(rng);
    object[u] = obj(rng);
    object_amp[u] = 1.5 * amp(rng) + 60;
  }
  const auto occluded = [](int u) { return u >= 200 && u < 300; };
  const auto under_object = [](int u) { return u >= 400 && u < 440; };
  const IntensityImage im = Render(
      kW, kH, 20,
      [&](int u) {
        std::vector<Line> l;
        if (occluded(u)) {
          l.push_back({junk[u], 1.2, junk_amp[u]});
        } else {
          l.push_back({TrueCentre(u), 1.2, 150});
          if (under_object(u)) l.push_back({object[u], 1.3, object_amp[u]});
        }
        return l;
      },
      5.0, 11);
  DetectorSettings s = Settings(1.2);
  const Detection local = DetectStripe(im, s);
  s.continuity = DetectorSettings::Continuity::kPath;
  const Detection path = DetectStripe(im, s);
  int local_occluded = 0, path_occluded = 0, local_object_right = 0, path_object_right = 0;
  std::vector<double> e;
  for (int u = 0; u < kW; ++u) {
    if (occluded(u)) {
      local_occluded += local.columns[u].found;
      path_occluded += path.columns[u].found;
      continue;
    }
    ASSERT_TRUE(path.columns[u].found) << "column " << u;
    e.push_back(path.columns[u].row - TrueCentre(u));
    if (under_object(u)) {
      local_object_right += std::abs(local.columns[u].row - TrueCentre(u)) < 2;
      path_object_right += std::abs(path.columns[u].row - TrueCentre(u)) < 2;
    }
  }
  EXPECT_EQ(local_occluded, 100);  // the neighbours' median publishes the texture
  EXPECT_LE(path_occluded, 5);
  EXPECT_EQ(path.unsupported, 100 - path_occluded);
  EXPECT_EQ(path.found + path.unsupported + path.empty + path.gated, kW);
  EXPECT_LT(local_object_right, 40);  // the object wins some columns by brightness
  EXPECT_EQ(path_object_right, 40);
  EXPECT_LT(Rms(e), 0.1);
}

// A genuine depth discontinuity (the stripe steps 40 rows at a box edge) costs the path one jump,
// not the stripe on either side; an isolated bright spot in an empty stretch is left out.
TEST(DetectPath, KeepsBothSidesOfAStepAndDropsAnIsolatedSpot) {
  const IntensityImage im = Render(
      kW, kH, 20,
      [](int u) {
        if (u >= 500 && u < 560)
          return u == 530 ? std::vector<Line>{{100, 1.2, 150}} : std::vector<Line>{};
        return std::vector<Line>{{u < 250 ? 200.0 : 240.0, 1.2, 150}};
      },
      5.0, 12);
  DetectorSettings s = Settings(1.2);
  s.continuity = DetectorSettings::Continuity::kPath;
  const Detection d = DetectStripe(im, s);
  for (int u = 0; u < kW; ++u) {
    if (u >= 500 && u < 560) {
      EXPECT_FALSE(d.columns[u].found) << "column " << u;
      continue;
    }
    ASSERT_TRUE(d.columns[u].found) << "column " << u;
    EXPECT_NEAR(d.columns[u].row, u < 250 ? 200.0 : 240.0, 0.3) << "column " << u;
  }
  EXPECT_EQ(d.unsupported, 1);
  EXPECT_EQ(d.empty, 59);
}

}  // namespace
}  // namespace civnav::structured_light
