// Planar scoring (civnav/eval/planar.h) on hand-made points, paths and covariances, and the
// readers of beacons.csv, path.tum and tags.csv on files written here.
#include "civnav/eval/planar.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "civnav/eval/path_plot.h"
#include "civnav/eval/result_files.h"

namespace civnav::eval {
namespace {

// Six points, not collinear, and their image under truth = s R(theta) p + t.
std::vector<Point2> Points() { return {{0, 0}, {10, 0}, {10, 5}, {0, 8}, {4, -3}, {7, 9}}; }

std::vector<Point2> Moved(const std::vector<Point2>& p, double theta, double scale, double tx,
                          double ty) {
  std::vector<Point2> out;
  for (const Point2& q : p) {
    out.push_back({scale * (std::cos(theta) * q.x - std::sin(theta) * q.y) + tx,
                   scale * (std::sin(theta) * q.x + std::cos(theta) * q.y) + ty});
  }
  return out;
}

TEST(PlanarFit, RigidFitRecoversAKnownTransform) {
  const auto est = Points();
  const auto truth = Moved(est, 0.7, 1.0, 3.0, -2.0);
  const Fit2D f = FitRigid2D(est, truth);
  EXPECT_NEAR(f.theta, 0.7, 1e-12);
  EXPECT_EQ(f.scale, 1.0);
  EXPECT_NEAR(f.tx, 3.0, 1e-12);
  EXPECT_NEAR(f.ty, -2.0, 1e-12);
  for (size_t i = 0; i < est.size(); ++i) {
    const Point2 p = f.Apply(est[i]);
    EXPECT_NEAR(p.x, truth[i].x, 1e-12);
    EXPECT_NEAR(p.y, truth[i].y, 1e-12);
  }
  // A rotation beyond pi/2 (the sign of the cross term decides).
  EXPECT_NEAR(FitRigid2D(est, Moved(est, -2.5, 1.0, 0, 0)).theta, -2.5, 1e-12);
}

TEST(PlanarFit, SimilarityFitFindsTheScaleThatTheRigidFitCannot) {
  const auto est = Points();
  const auto truth = Moved(est, -0.3, 1.04, -1.0, 5.0);  // a 4 % range-scale error
  const Fit2D s = FitSimilarity2D(est, truth);
  EXPECT_NEAR(s.scale, 1.04, 1e-12);
  EXPECT_NEAR(s.theta, -0.3, 1e-12);
  EXPECT_NEAR(s.tx, -1.0, 1e-12);
  EXPECT_NEAR(s.ty, 5.0, 1e-12);
  // The rigid fit keeps the rotation but leaves residuals that grow with the distance from the
  // centroid: 4 % of it.
  const Fit2D r = FitRigid2D(est, truth);
  EXPECT_NEAR(r.theta, -0.3, 1e-12);
  Point2 c{0, 0};
  for (const Point2& p : est) c = {c.x + p.x / 6, c.y + p.y / 6};
  for (size_t i = 0; i < est.size(); ++i) {
    const Point2 p = r.Apply(est[i]);
    EXPECT_NEAR(std::hypot(p.x - truth[i].x, p.y - truth[i].y),
                0.04 * std::hypot(est[i].x - c.x, est[i].y - c.y), 1e-9);
  }
}

// Least squares has no defence against an outlier: one point 10 m off pulls the translation by
// 10/6 m (its share of the centroid) and turns the fit (here by -0.136 rad), so every inlier
// carries a residual (0.83-2.50 m here); the outlier keeps the largest one (7.90 m, less than its
// own 10 m), which the max error and the per-beacon table show.
TEST(PlanarFit, OneOutlierPullsTheFitAndKeepsTheLargestResidual) {
  const auto est = Points();
  auto truth = Moved(est, 0.4, 1.0, 1.0, 2.0);
  truth[2].x += 10;
  const Fit2D f = FitRigid2D(est, truth);
  EXPECT_NEAR(f.theta - 0.4, -0.136, 1e-3);
  std::vector<double> residual;
  for (size_t i = 0; i < est.size(); ++i) {
    const Point2 p = f.Apply(est[i]);
    residual.push_back(std::hypot(p.x - truth[i].x, p.y - truth[i].y));
  }
  for (size_t i = 0; i < est.size(); ++i) {
    if (i == 2) continue;
    EXPECT_GT(residual[i], 0.8) << i;  // every inlier is moved
    EXPECT_LT(residual[i], residual[2]) << i;
  }
  EXPECT_NEAR(residual[2], 7.90, 0.01);  // less than its own offset: the fit leaned towards it
  const ErrorSummary s = Summarize(residual);
  EXPECT_EQ(s.max, residual[2]);
}

TEST(PlanarFit, DegenerateInputs) {
  EXPECT_THROW(FitRigid2D({{0, 0}}, {}), std::invalid_argument);
  const Fit2D none = FitRigid2D({}, {});
  EXPECT_EQ(none.theta, 0);
  EXPECT_EQ(none.tx, 0);
  const Fit2D one = FitSimilarity2D({{1, 2}}, {{4, 6}});  // translation only, scale 1
  EXPECT_EQ(one.theta, 0);
  EXPECT_EQ(one.scale, 1);
  EXPECT_DOUBLE_EQ(one.tx, 3);
  EXPECT_DOUBLE_EQ(one.ty, 4);
}

TEST(PlanarFit, ApplyRotatesTheCovariance) {
  PlanarEstimate e;
  e.x = 1;
  e.sxx = 4;
  e.sxy = 0;
  e.syy = 1;
  Fit2D f;
  f.theta = M_PI / 2;
  const PlanarEstimate r = f.Apply(e);
  EXPECT_NEAR(r.x, 0, 1e-12);
  EXPECT_NEAR(r.y, 1, 1e-12);
  EXPECT_NEAR(r.sxx, 1, 1e-12);  // the long axis now along y
  EXPECT_NEAR(r.syy, 4, 1e-12);
  EXPECT_NEAR(r.sxy, 0, 1e-12);
  EXPECT_NEAR(r.theta, M_PI / 2, 1e-12);
}

TEST(PlanarSummary, RmsMedianMax) {
  const ErrorSummary s = Summarize({3, 1, 4, 1, 5, 9});
  EXPECT_EQ(s.n, 6u);
  EXPECT_DOUBLE_EQ(s.median, 3.5);
  EXPECT_DOUBLE_EQ(s.max, 9);
  EXPECT_DOUBLE_EQ(s.mean, 23.0 / 6);
  EXPECT_DOUBLE_EQ(s.rms, std::sqrt(133.0 / 6));
  EXPECT_DOUBLE_EQ(Summarize({2, 7, 1}).median, 2);
  EXPECT_TRUE(std::isnan(Summarize({}).rms));
}

TEST(PlanarNees, KnownValuesAndBand) {
  // C = diag(4, 1): e = (2, 1) gives 1 + 1 = 2.
  EXPECT_DOUBLE_EQ(Nees2(2, 1, 4, 0, 1), 2.0);
  // Correlated: C = [[2, 1], [1, 2]], C^-1 = [[2, -1], [-1, 2]] / 3; e = (1, 1): (2 - 2 + 2) / 3.
  EXPECT_DOUBLE_EQ(Nees2(1, 1, 2, 1, 2), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(Nees2(1, -1, 2, 1, 2), 2.0);
  EXPECT_TRUE(std::isnan(Nees2(1, 1, 1, 1, 1)));  // singular
  EXPECT_TRUE(std::isnan(Nees2(1, 1, -1, 0, 1)));
  EXPECT_TRUE(std::isnan(Nees2(1, 1, std::nan(""), 0, 1)));
  // Ten samples of NEES 2 (the expected value for 2 dof): inside the band chi2(20)/10, which is
  // [9.591, 34.17] / 10; NEES 4 is outside.
  const NeesSummary in = SummarizeNees(std::vector<double>(10, 2.0));
  EXPECT_EQ(in.n, 10u);
  EXPECT_NEAR(in.lo, 0.9591, 1e-4);
  EXPECT_NEAR(in.hi, 3.417, 1e-3);
  EXPECT_TRUE(in.InBand());
  const NeesSummary out = SummarizeNees({4, 4, 4, 4, 4, 4, 4, 4, 4, 4, std::nan("")});
  EXPECT_FALSE(out.InBand());
  EXPECT_EQ(out.skipped, 1u);
  EXPECT_FALSE(SummarizeNees({}).InBand());
}

PlanarEstimate Est(int64_t utime, double x, double y, int32_t id = -1) {
  PlanarEstimate e;
  e.utime = utime;
  e.id = id;
  e.x = x;
  e.y = y;
  return e;
}

TEST(PlanarMap, MissingExtraAndErrorsByFrame) {
  std::vector<PlanarEstimate> truth, est;
  const auto p = Points();
  const auto moved = Moved(p, 0.2, 1.0, 5, 5);  // the estimate, rotated and shifted
  for (int i = 0; i < 6; ++i) {
    truth.push_back(Est(0, p[i].x, p[i].y, i));
    if (i == 4) continue;  // beacon 4 missing
    PlanarEstimate e = Est(0, moved[i].x, moved[i].y, i);
    e.sxx = e.syy = 0.01;
    e.sxy = 0;
    est.push_back(e);
  }
  est.push_back(Est(0, std::nan(""), std::nan(""), 5));  // unplaced: counts as missing
  est.erase(est.begin() + 4);                            // (the placed 5 removed)
  est.push_back(Est(0, 1, 1, 99));                       // not in the truth
  const MapScore s = ScoreMap(est, truth);
  EXPECT_EQ(s.truth_count, 6u);
  EXPECT_EQ(s.matched.size(), 4u);
  EXPECT_EQ(s.missing, (std::vector<int32_t>{4, 5}));
  EXPECT_EQ(s.extra, (std::vector<int32_t>{99}));
  EXPECT_GT(s.truth_frame.rms, 5.0);
  EXPECT_NEAR(s.fitted.rms, 0, 1e-9);
  EXPECT_NEAR(s.fitted.max, 0, 1e-9);
  EXPECT_NEAR(s.rigid.theta, -0.2, 1e-12);
  EXPECT_NEAR(s.similarity.scale, 1, 1e-12);
  EXPECT_EQ(s.nees.n, 4u);
  EXPECT_NEAR(s.nees_fitted.mean, 0, 1e-9);
  EXPECT_GT(s.nees.mean, 1000);
}

// A hand-made path: truth every 1 s for 10 s; the estimate is the truth shifted by (0.3, 0.4)
// (0.5 m) with a 20 ms clock offset, and has nothing between 6 s and 8 s.
TEST(PlanarPath, AteAndCoverage) {
  std::vector<PlanarEstimate> truth, est;
  for (int k = 0; k <= 10; ++k) {
    truth.push_back(Est(k * 1000000, k, 0.1 * k * k));
    if (k >= 6 && k <= 8) continue;
    PlanarEstimate e = Est(k * 1000000 + 20000, k + 0.3, 0.1 * k * k + 0.4);
    e.sxx = e.syy = 0.25;
    e.sxy = 0;
    est.push_back(e);
  }
  const PathScore s = ScorePath(est, truth, 100000);
  EXPECT_EQ(s.truth_count, 11u);
  EXPECT_EQ(s.estimate_count, 8u);
  ASSERT_EQ(s.matched.size(), 8u);
  EXPECT_NEAR(s.truth_frame.rms, 0.5, 1e-12);
  EXPECT_NEAR(s.truth_frame.max, 0.5, 1e-12);
  EXPECT_NEAR(s.fitted.rms, 0, 1e-9);  // a pure shift: the rigid fit removes it
  EXPECT_NEAR(s.truth_span_s, 10, 1e-12);
  // Matched truth samples 0-5 and 9-10 stand for [0, 5.5] and [8.5, 10]: 7 s of 10.
  EXPECT_NEAR(s.coverage, 0.7, 1e-12);
  EXPECT_NEAR(s.nees.mean, 1.0, 1e-12);  // 0.25 / 0.25
  EXPECT_TRUE(s.nees.InBand());
  // A tolerance below the offset matches nothing.
  const PathScore none = ScorePath(est, truth, 10000);
  EXPECT_EQ(none.matched.size(), 0u);
  EXPECT_EQ(none.coverage, 0);
  // A fit given from outside (a map's) replaces the path's own.
  Fit2D shift;
  shift.tx = -0.3;
  shift.ty = -0.4;
  EXPECT_NEAR(ScorePath(est, truth, 100000, &shift).fitted.rms, 0, 1e-12);
  Fit2D identity;
  EXPECT_NEAR(ScorePath(est, truth, 100000, &identity).fitted.rms, 0.5, 1e-12);
}

TEST(PlanarPath, ErrorPlotIsWritten) {
  std::vector<PlanarEstimate> truth, est;
  for (int k = 0; k <= 50; ++k) {
    truth.push_back(Est(k * 200000, 0.5 * k, 0));
    est.push_back(Est(k * 200000, 0.5 * k, 0.01 * k));
  }
  const std::string png =
      (std::filesystem::temp_directory_path() / "civnav_eval_path_error.png").string();
  const PathScore s = SavePathErrorPng(est, truth, 1000, png);
  EXPECT_EQ(s.matched.size(), 51u);
  EXPECT_NEAR(s.truth_frame.max, 0.5, 1e-12);
  EXPECT_GT(std::filesystem::file_size(png), 1000u);
  std::filesystem::remove(png);
  EXPECT_THROW(SavePathErrorPng(est, truth, 1000, "/nonexistent-dir/x.png"), std::runtime_error);
}

// Readers.

struct TempFile {
  explicit TempFile(const std::string& name, const std::string& text)
      : path((std::filesystem::temp_directory_path() / ("civnav_eval_" + name)).string()) {
    std::ofstream(path) << text;
  }
  ~TempFile() { std::filesystem::remove(path); }
  std::string path;
};

// The message of the exception `f` throws ("" if none).
template <class F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(ResultFiles, BeaconsCsv) {
  const TempFile f("beacons.csv",
                   "id,x,y,z,sxx,sxy,syy,state,ranges\n"
                   "3,1.5,-2,0,0.04,0.01,0.09,converged,120\n"
                   "7,nan,nan,0,nan,nan,nan,gathering,2\n");
  const auto b = ReadBeaconsCsv(f.path);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b[0].id, 3);
  EXPECT_EQ(b[0].x, 1.5);
  EXPECT_EQ(b[0].y, -2);
  EXPECT_EQ(b[0].sxy, 0.01);
  EXPECT_EQ(b[0].syy, 0.09);
  EXPECT_TRUE(b[0].HasCovariance());
  EXPECT_TRUE(std::isnan(b[1].x));
  // Only id,x,y: no covariance.
  const TempFile plain("beacons_plain.csv", "id,x,y\n1,2,3\n");
  EXPECT_FALSE(ReadBeaconsCsv(plain.path)[0].HasCovariance());
  const TempFile bad_header("beacons_h.csv", "x,y,id\n1,2,3\n");
  EXPECT_NE(ErrorOf([&] { ReadBeaconsCsv(bad_header.path); }).find(":1: header 'x,y,id'"),
            std::string::npos)
      << ErrorOf([&] { ReadBeaconsCsv(bad_header.path); });
  const TempFile bad_number("beacons_n.csv", "id,x,y\n1,2,3\n2,abc,3\n");
  EXPECT_NE(ErrorOf([&] { ReadBeaconsCsv(bad_number.path); }).find(":3: x 'abc' is not a number"),
            std::string::npos)
      << ErrorOf([&] { ReadBeaconsCsv(bad_number.path); });
  const TempFile bad_id("beacons_i.csv", "id,x,y\n1.5,2,3\n");
  EXPECT_NE(ErrorOf([&] { ReadBeaconsCsv(bad_id.path); }).find(":2: id '1.5' is not an integer"),
            std::string::npos);
  const TempFile short_row("beacons_s.csv", "id,x,y\n1,2\n");
  EXPECT_NE(ErrorOf([&] { ReadBeaconsCsv(short_row.path); }).find(":2"), std::string::npos)
      << ErrorOf([&] { ReadBeaconsCsv(short_row.path); });
  EXPECT_NE(ErrorOf([] { ReadBeaconsCsv("/nonexistent/beacons.csv"); }).find("cannot open"),
            std::string::npos);
}

TEST(ResultFiles, TumPath) {
  const double h = 0.5 * 1.2;  // theta 1.2
  char text[256];
  std::snprintf(text, sizeof text,
                "# t x y z qx qy qz qw\n\n1.000000 1 2 0 0 0 %.17g %.17g\n"
                "1.200001 3 4 0 0 0 0 1\n",
                std::sin(h), std::cos(h));
  const TempFile f("path.tum", text);
  const auto p = ReadTumPath(f.path);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0].utime, 1000000);
  EXPECT_EQ(p[1].utime, 1200001);
  EXPECT_EQ(p[0].x, 1);
  EXPECT_EQ(p[1].y, 4);
  EXPECT_NEAR(p[0].theta, 1.2, 1e-12);
  EXPECT_EQ(p[0].id, -1);
  EXPECT_FALSE(p[0].HasCovariance());
  const TempFile few("path_f.tum", "1 2 3\n");
  EXPECT_NE(ErrorOf([&] { ReadTumPath(few.path); }).find(":1: expected 8 fields"),
            std::string::npos);
  const TempFile word("path_w.tum", "1 2 3 0 0 0 0 1\n2 x 3 0 0 0 0 1\n");
  EXPECT_NE(ErrorOf([&] { ReadTumPath(word.path); }).find(":2: x 'x' is not a number"),
            std::string::npos);
  const TempFile nan("path_n.tum", "1 nan 3 0 0 0 0 1\n");
  EXPECT_NE(ErrorOf([&] { ReadTumPath(nan.path); }).find(":1: x is not finite"), std::string::npos);
  const TempFile back("path_b.tum", "2 1 3 0 0 0 0 1\n1 1 3 0 0 0 0 1\n");
  EXPECT_NE(ErrorOf([&] { ReadTumPath(back.path); }).find(":2: time goes backwards"),
            std::string::npos);
}

TEST(ResultFiles, TagsCsv) {
  const TempFile f("tags.csv",
                   "utime,tag,x,y,sxx,sxy,syy,latency_s\n"
                   "1000000,0,1,2,0.1,0,0.1,0.01\n"
                   "1500000,2,3,4,0.2,0.05,0.3,0.02\n");
  const auto t = ReadTagsCsv(f.path);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[1].utime, 1500000);
  EXPECT_EQ(t[1].id, 2);
  EXPECT_EQ(t[1].x, 3);
  EXPECT_EQ(t[1].sxy, 0.05);
  std::vector<std::string> methods;
  const TempFile with_method("tags_m.csv",
                             "utime,tag,x,y,sxx,sxy,syy,method\n1,0,1,2,1,0,1,pf\n"
                             "1,0,1.5,2,1,0,1,toa\n");
  ASSERT_EQ(ReadTagsCsv(with_method.path, &methods).size(), 2u);
  EXPECT_EQ(methods, (std::vector<std::string>{"pf", "toa"}));
  ReadTagsCsv(f.path, &methods);
  EXPECT_EQ(methods, (std::vector<std::string>{"", ""}));
  const TempFile header("tags_h.csv", "utime,tag,x,y\n1,0,1,2\n");
  EXPECT_NE(ErrorOf([&] {
              ReadTagsCsv(header.path);
            }).find("does not start with 'utime,tag,x,y,sxx,sxy,syy'"),
            std::string::npos);
  const TempFile bad("tags_b.csv", "utime,tag,x,y,sxx,sxy,syy\n1e6,0,1,2,1,0,1\n");
  EXPECT_NE(ErrorOf([&] { ReadTagsCsv(bad.path); }).find(":2: utime '1e6' is not an integer"),
            std::string::npos);
}

}  // namespace
}  // namespace civnav::eval
