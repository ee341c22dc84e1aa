// stripe-to-scan end to end through file:// logs: rendered stripe images of a flat wall (grey,
// RGB and PNG) -> profiles at the wall's range; bad input (wrong size, an empty frame, garbage
// bytes, an unread format, a saturated stripe) counted and never NaN; configuration errors; the
// image importer on files written here; the real Khera images with the shipped config.
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <cmath>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <random>
#include <sstream>
#include <vector>

#include <civnav/image_t.hpp>
#include <civnav/range_profile_t.hpp>

#include "../structured_light/test_util.h"
#include "apps_test_util.h"
#include "civnav/core/csv.h"
#include "civnav/structured_light/camera.h"
#include "civnav/structured_light/laser.h"

namespace {

using civnav::image_t;
using civnav::range_profile_t;
using civnav::apps_test::Dir;
using civnav::apps_test::ReadText;
using civnav::apps_test::RunCmd;
using civnav::apps_test::WriteText;
namespace sl = civnav::structured_light;

constexpr int kW = 160, kH = 120;
constexpr double kAlpha = 20 * M_PI / 180, kPy = 0.1;  // laser 0.1 m above, tilted down 20 deg

std::string Source(const std::string& rel) { return std::string(CIVNAV_SOURCE_DIR) + "/" + rel; }

// The test camera: 160x120, fx = fy = 150, mild barrel distortion.
sl::CameraIntrinsics Intrinsics() {
  sl::CameraIntrinsics k;
  k.fx = k.fy = 150;
  k.cx = 79.5;
  k.cy = 59.5;
  k.k1 = -0.1;
  k.width = kW;
  k.height = kH;
  return k;
}

void WriteCamera(const std::string& path) {
  const sl::CameraIntrinsics k = Intrinsics();
  std::ostringstream s;
  s << "%YAML:1.0\n---\nimage_width: " << kW << "\nimage_height: " << kH
    << "\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ " << k.fx
    << ", 0., " << k.cx << ", 0., " << k.fy << ", " << k.cy
    << ", 0., 0., 1. ]\ndistortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n"
       "   dt: d\n   data: [ "
    << k.k1 << ", 0., 0., 0., 0. ]\n";
  WriteText(path, s.str());
}

// The general form of the paper's plane: (0, cos a, -sin a, P_Y).
std::string PlaneOption() {
  std::ostringstream s;
  s.precision(17);
  s << "0," << std::cos(kAlpha) << "," << -std::sin(kAlpha) << "," << kPy;
  return s.str();
}

// The raw row of the stripe of a flat wall at z_p = wall_z in column u (NaN where none).
double StripeRow(double wall_z, int u) {
  return sl::testing::StripeRow(sl::Camera(Intrinsics()), sl::LaserPlane::Paper(kAlpha, kPy),
                                wall_z, u);
}

// A grey wall image: background 20, a Gaussian stripe (sigma 1.2 px, peak `amplitude` above it),
// seeded noise of sigma 3; `amplitude` 0 draws no stripe.
std::vector<uint8_t> WallImage(double wall_z, double amplitude, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, 3);
  std::vector<uint8_t> im(static_cast<size_t>(kW) * kH);
  for (int u = 0; u < kW; ++u) {
    const double c = StripeRow(wall_z, u);
    for (int v = 0; v < kH; ++v) {
      double x = 20 + noise(rng);
      if (std::isfinite(c)) x += amplitude * std::exp(-0.5 * (v - c) * (v - c) / (1.2 * 1.2));
      im[static_cast<size_t>(v) * kW + u] =
          static_cast<uint8_t>(std::clamp(std::lround(x), 0L, 255L));
    }
  }
  return im;
}

image_t Grey(int64_t utime, const std::string& file, std::vector<uint8_t> px, int w = kW,
             int h = kH) {
  image_t m{};
  m.utime = utime;
  m.source = "stripe_cam";
  m.file_name = file;
  m.module = -1;
  m.width = w;
  m.height = h;
  m.row_stride = w;
  m.pixel_format = image_t::PIXEL_GRAY8;
  m.data = std::move(px);
  m.size = static_cast<int32_t>(m.data.size());
  return m;
}

// A red stripe on a warm background, as RGB8: red = grey, green = background level.
image_t Rgb(int64_t utime, const std::vector<uint8_t>& grey) {
  image_t m = Grey(utime, "rgb.raw", {});
  m.pixel_format = image_t::PIXEL_RGB8;
  m.row_stride = 3 * kW;
  for (uint8_t g : grey) {
    m.data.push_back(static_cast<uint8_t>(std::min(255, g + 60)));
    m.data.push_back(60);
    m.data.push_back(10);
  }
  m.size = static_cast<int32_t>(m.data.size());
  return m;
}

image_t Png(int64_t utime, const std::vector<uint8_t>& grey) {
  image_t m = Grey(utime, "wall.png", {});
  const cv::Mat im(kH, kW, CV_8UC1, const_cast<uint8_t*>(grey.data()));
  cv::imencode(".png", im, m.data);
  m.pixel_format = image_t::PIXEL_PNG;
  m.row_stride = 0;
  m.size = static_cast<int32_t>(m.data.size());
  return m;
}

class LogWriter {
 public:
  explicit LogWriter(const std::string& path) : log_(path, "w") {}
  template <class T>
  void Write(const std::string& channel, const T& msg) {
    std::vector<uint8_t> buf(msg.getEncodedSize());
    msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
    Raw(channel, msg.utime, buf);
  }
  void Raw(const std::string& channel, int64_t utime, std::vector<uint8_t> bytes) {
    lcm::LogEvent e{};
    e.eventnum = n_++;
    e.timestamp = utime;
    e.channel = channel;
    e.datalen = static_cast<int32_t>(bytes.size());
    e.data = bytes.data();
    log_.writeEvent(&e);
  }

 private:
  lcm::LogFile log_;
  int64_t n_ = 0;
};

template <class T>
std::vector<T> ReadLog(const std::string& path, const std::string& channel) {
  std::vector<T> out;
  lcm::LogFile log(path, "r");
  if (!log.good()) return out;
  while (const lcm::LogEvent* e = log.readNextEvent()) {
    if (e->channel != channel) continue;
    T m;
    if (m.decode(e->data, 0, e->datalen) == e->datalen) out.push_back(m);
  }
  return out;
}

std::string StripeCmd(const std::string& config, const std::string& in, const std::string& out,
                      const std::string& extra = "") {
  return std::string(STRIPE_EXE) + " --config " + config + " --in 'file://" + in +
         "?speed=0' --out 'file://" + out + "?mode=w' " + extra;
}

void ExpectFinite(const range_profile_t& p) {
  for (const auto& q : p.points) {
    EXPECT_TRUE(std::isfinite(q.u_px) && std::isfinite(q.v_px) && std::isfinite(q.X_m) &&
                std::isfinite(q.Y_m) && std::isfinite(q.Z_m) && std::isfinite(q.x_m) &&
                std::isfinite(q.z_m) && std::isfinite(q.resolution_m) && std::isfinite(q.quality));
  }
}

// Every field of a CSV file parses as a finite number, except the named text columns.
void ExpectCsvFinite(const std::string& path, const std::vector<std::string>& text_columns,
                     uint64_t* rows) {
  civnav::CsvReader csv(path);
  std::vector<std::string> f;
  *rows = 0;
  while (csv.Next(&f)) {
    ++*rows;
    for (size_t i = 0; i < f.size(); ++i) {
      if (std::find(text_columns.begin(), text_columns.end(), csv.header()[i]) !=
          text_columns.end())
        continue;
      char* end = nullptr;
      const double v = std::strtod(f[i].c_str(), &end);
      ASSERT_TRUE(end == f[i].c_str() + f[i].size() && std::isfinite(v))
          << path << ":" << csv.line() << " " << csv.header()[i] << " = '" << f[i] << "'";
    }
  }
}

TEST(StripeToScan, ImageLogToProfileLogThroughFiles) {
  Dir d("stripe_e2e");
  WriteCamera(d / "cam.yaml");
  // The camera named in the config, relative: taken from the config file's folder.
  WriteText(d / "stripe.ini", "[camera]\nfile = cam.yaml\n[laser]\nplane = " + PlaneOption() +
                                  "\n[detector]\nexpected_width_px = 2.8\ncolour = red-green\n");
  const double walls[4] = {0.6, 0.8, 1.0, 1.2};
  {
    LogWriter log(d / "images.lcmlog");
    for (int i = 0; i < 4; ++i)
      log.Write("CIVNAV_STRIPE_IMAGES", Grey(1000 + i * 100000, "wall" + std::to_string(i) + ".pgm",
                                             WallImage(walls[i], 160, 10 + i)));
    log.Write("CIVNAV_STRIPE_IMAGES", Rgb(500000, WallImage(0.9, 160, 20)));
    log.Write("CIVNAV_STRIPE_IMAGES", Png(600000, WallImage(1.1, 160, 21)));
  }
  std::string out;
  // From another working folder: the config's relative camera file still resolves.
  ASSERT_EQ(RunCmd("cd / && " + StripeCmd(d / "stripe.ini", d / "images.lcmlog", d / "prof.lcmlog",
                                          "--results " + (d / "res") + " --ply true"),
                   &out),
            0)
      << out;
  EXPECT_NE(out.find("stripe-to-scan: in 6, out 6, rejected 0, accepted 6"), std::string::npos)
      << out;
  const auto profiles = ReadLog<range_profile_t>(d / "prof.lcmlog", "CIVNAV_RANGE_PROFILES");
  ASSERT_EQ(profiles.size(), 6u);
  const double expected[6] = {0.6, 0.8, 1.0, 1.2, 0.9, 1.1};
  for (size_t i = 0; i < profiles.size(); ++i) {
    const range_profile_t& p = profiles[i];
    ExpectFinite(p);
    EXPECT_EQ(p.source, "stripe_cam");
    EXPECT_EQ(p.columns, kW);
    EXPECT_GE(p.n_points, kW * 9 / 10) << i;
    double sum = 0;
    int near = 0;
    for (const auto& q : p.points) {
      EXPECT_EQ(q.column, static_cast<int>(q.u_px));
      EXPECT_GT(q.resolution_m, 0);
      near += std::abs(q.z_m - expected[i]) < 3 * q.resolution_m;
      sum += q.z_m;
    }
    EXPECT_GE(near, p.n_points * 95 / 100) << "profile " << i;
    EXPECT_NEAR(sum / p.n_points, expected[i], 0.01) << "profile " << i;
  }
  EXPECT_EQ(profiles[0].file_name, "wall0.pgm");
  EXPECT_EQ(profiles[5].file_name, "wall.png");
  EXPECT_EQ(profiles[0].utime, 1000);
  // The result files.
  const std::string header = ReadText(d / "res/profiles.csv").substr(0, 100);
  EXPECT_EQ(header.substr(0, header.find('\n')),
            "utime,source,column,u_px,v_px,X_m,Y_m,Z_m,x_m,z_m,resolution_m,quality,flags");
  uint64_t rows = 0;
  ExpectCsvFinite(d / "res/profiles.csv", {"source"}, &rows);
  uint64_t points = 0;
  for (const auto& p : profiles) points += p.n_points;
  EXPECT_EQ(rows, points);
  civnav::CsvReader cov(d / "res/coverage.csv");
  EXPECT_EQ(cov.header(),
            (std::vector<std::string>{"utime", "source", "columns_with_point", "columns"}));
  std::vector<std::string> f;
  ASSERT_TRUE(cov.Next(&f));
  EXPECT_EQ(f[1], "wall0.pgm");
  EXPECT_EQ(std::stoi(f[2]), profiles[0].n_points);
  EXPECT_EQ(f[3], std::to_string(kW));
  EXPECT_TRUE(civnav::apps_test::fs::exists(d / "res/stripe_0_wall0.pgm.png"));
  EXPECT_TRUE(civnav::apps_test::fs::exists(d / "res/profiles.png"));
  EXPECT_NE(ReadText(d / "res/provenance.ini").find("cam.yaml"), std::string::npos);
  const std::string ply = ReadText(d / "res/points.ply");
  EXPECT_NE(ply.find("element vertex " + std::to_string(points) + "\n"), std::string::npos);
}

TEST(StripeToScan, BadInputIsCountedAndNeverNaN) {
  Dir d("stripe_bad");
  WriteCamera(d / "cam.yaml");
  WriteText(d / "stripe.ini", "[camera]\nfile = cam.yaml\n[laser]\nplane = " + PlaneOption() +
                                  "\n[detector]\nexpected_width_px = 2.8\n");
  {
    LogWriter log(d / "images.lcmlog");
    const std::string ch = "CIVNAV_STRIPE_IMAGES";
    log.Write(ch, Grey(1, "good.pgm", WallImage(1.0, 160, 1)));
    log.Write(ch, Grey(2, "small.pgm", std::vector<uint8_t>(80 * 60, 30), 80, 60));  // wrong size
    log.Write(ch, Grey(3, "dark.pgm", WallImage(1.0, 0, 2)));                        // no stripe
    image_t garbage = Grey(4, "garbage.jpg", {});
    garbage.pixel_format = image_t::PIXEL_JPEG;
    garbage.row_stride = 0;
    std::mt19937 rng(5);
    for (int i = 0; i < 3000; ++i) garbage.data.push_back(static_cast<uint8_t>(rng()));
    garbage.size = static_cast<int32_t>(garbage.data.size());
    log.Write(ch, garbage);  // garbage compressed bytes
    image_t deep = Grey(5, "deep.raw", std::vector<uint8_t>(2 * kW * kH, 9));
    deep.pixel_format = image_t::PIXEL_GRAY16;
    deep.row_stride = 2 * kW;
    log.Write(ch, deep);  // a format it does not read
    std::vector<uint8_t> noise(500);
    for (auto& b : noise) b = static_cast<uint8_t>(rng());
    log.Raw(ch, 6, noise);                                         // not an image_t at all
    log.Write(ch, Grey(7, "bright.pgm", WallImage(1.0, 400, 3)));  // clipped at 255: saturated
  }
  std::string out;
  ASSERT_EQ(RunCmd(StripeCmd(d / "stripe.ini", d / "images.lcmlog", d / "prof.lcmlog",
                             "--results " + (d / "res")),
                   &out),
            0)
      << out;
  EXPECT_NE(out.find("in 7, out 3, rejected 4 (format 1, size 1, undecodable 1, "
                     "undecodable_image 1), accepted 3"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("empty_frame 1"), std::string::npos) << out;
  EXPECT_NE(out.find("saturated_frame 1"), std::string::npos) << out;
  EXPECT_NE(out.find("small.pgm: image of 80x60, the calibration is for 160x120"),
            std::string::npos)
      << out;
  const auto profiles = ReadLog<range_profile_t>(d / "prof.lcmlog", "CIVNAV_RANGE_PROFILES");
  ASSERT_EQ(profiles.size(), 3u);
  EXPECT_EQ(profiles[1].file_name, "dark.pgm");
  EXPECT_EQ(profiles[1].n_points, 0);  // an empty frame gives an empty profile
  EXPECT_EQ(profiles[1].columns, kW);
  int saturated = 0;
  for (const auto& p : profiles) {
    ExpectFinite(p);
    for (const auto& q : p.points)
      saturated += (q.flags & civnav::range_point_t::FLAG_SATURATED) != 0;
  }
  EXPECT_GT(saturated, kW / 2);
  EXPECT_EQ(profiles[0].points.size() > 0 ? profiles[0].points[0].flags : -1, 0);
  uint64_t rows = 0;
  ExpectCsvFinite(d / "res/profiles.csv", {"source"}, &rows);
  EXPECT_GT(rows, 0u);
}

TEST(StripeToScan, NoPointFromAPixelWhereTheDistortionFolds) {
  Dir d("stripe_fold");
  // Strong k3: the model folds at about 55 px from the centre, inside this 160x120 image.
  WriteText(d / "K.txt", "100 0 79.5\n0 100 59.5\n0 0 1\n");
  WriteText(d / "D.txt", "-0.2 0 0 0 -0.5\n");
  WriteText(d / "stripe.ini", "[camera]\nfile = K.txt,D.txt\n[laser]\nplane = " + PlaneOption() +
                                  "\n[detector]\nexpected_width_px = 2.8\n");
  // A stripe along row 20 over the whole width: its ends lie in the folded corners.
  std::vector<uint8_t> im(static_cast<size_t>(kW) * kH, 20);
  for (int u = 0; u < kW; ++u)
    for (int v = 17; v <= 23; ++v)
      im[static_cast<size_t>(v) * kW + u] =
          static_cast<uint8_t>(20 + 180 * std::exp(-0.5 * (v - 20) * (v - 20) / 1.44));
  {
    LogWriter log(d / "images.lcmlog");
    log.Write("CIVNAV_STRIPE_IMAGES", Grey(1, "fold.pgm", im));
  }
  std::string out;
  ASSERT_EQ(RunCmd(StripeCmd(d / "stripe.ini", d / "images.lcmlog", d / "prof.lcmlog"), &out), 0)
      << out;
  EXPECT_NE(out.find("masked_frame 1"), std::string::npos) << out;
  const auto profiles = ReadLog<range_profile_t>(d / "prof.lcmlog", "CIVNAV_RANGE_PROFILES");
  ASSERT_EQ(profiles.size(), 1u);
  sl::CameraIntrinsics k;
  k.fx = k.fy = 100;
  k.cx = 79.5;
  k.cy = 59.5;
  k.k1 = -0.2;
  k.k3 = -0.5;
  k.width = kW;
  k.height = kH;
  const sl::ValidityMask mask = sl::BuildValidityMask(sl::Camera(k));
  ASSERT_GT(mask.masked, 0);
  int masked_on_stripe = 0;
  for (int u = 0; u < kW; ++u) masked_on_stripe += !mask.at(u, 20);
  ASSERT_GT(masked_on_stripe, 10);
  EXPECT_LE(profiles[0].n_points, kW - masked_on_stripe);
  for (const auto& q : profiles[0].points) {
    EXPECT_TRUE(mask.at(q.column, static_cast<int>(std::lround(q.v_px))))
        << "a point from masked pixel (" << q.u_px << ", " << q.v_px << ")";
  }
  ExpectFinite(profiles[0]);
}

TEST(StripeToScan, TheReferencePathThroughTheProgram) {
  Dir d("stripe_reference");
  WriteCamera(d / "cam.yaml");
  WriteText(d / "stripe.ini", "[camera]\nfile = cam.yaml\n[laser]\nplane = " + PlaneOption() +
                                  "\n[detector]\npath = reference\n[reference]\nkernel_rows = 3\n");
  {
    LogWriter log(d / "images.lcmlog");
    log.Write("CIVNAV_STRIPE_IMAGES", Grey(1, "wall.pgm", WallImage(0.8, 160, 4)));
  }
  std::string out;
  ASSERT_EQ(RunCmd(StripeCmd(d / "stripe.ini", d / "images.lcmlog", d / "prof.lcmlog",
                             "--results " + (d / "res")),
                   &out),
            0)
      << out;
  const auto profiles = ReadLog<range_profile_t>(d / "prof.lcmlog", "CIVNAV_RANGE_PROFILES");
  ASSERT_EQ(profiles.size(), 1u);
  ExpectFinite(profiles[0]);
  EXPECT_GE(profiles[0].n_points, kW * 8 / 10);
  for (const auto& q : profiles[0].points) {
    EXPECT_EQ(q.column, std::lround(q.u_px));  // the raw column nearest u_px
    EXPECT_NEAR(q.z_m, 0.8, 1.5 * q.resolution_m);
  }
  WriteText(d / "bad.ini", "[camera]\nfile = cam.yaml\n[laser]\nplane = " + PlaneOption() +
                               "\n[detector]\npath = paper\n");
  EXPECT_EQ(RunCmd(StripeCmd(d / "bad.ini", d / "images.lcmlog", d / "p2.lcmlog"), &out), 2);
  EXPECT_NE(out.find("[detector] path"), std::string::npos) << out;
}

TEST(StripeToScan, ConfigurationMistakesStopAtStartNamingTheKey) {
  Dir d("stripe_config");
  WriteCamera(d / "cam.yaml");
  WriteText(d / "empty.lcmlog", "");
  std::string out;
  const std::string ini = Source("config/stripe_to_scan.ini");
  EXPECT_EQ(RunCmd(StripeCmd(ini, d / "none.lcmlog", d / "o.lcmlog"), &out), 2);
  EXPECT_NE(out.find("[camera] file: no camera calibration"), std::string::npos) << out;
  EXPECT_EQ(
      RunCmd(StripeCmd(ini, d / "none.lcmlog", d / "o.lcmlog", "--camera " + (d / "cam.yaml")),
             &out),
      2);
  EXPECT_NE(out.find("[laser] plane: no laser plane"), std::string::npos) << out;
  EXPECT_EQ(RunCmd(StripeCmd(ini, d / "none.lcmlog", d / "o.lcmlog",
                             "--camera " + (d / "cam.yaml") + " --laser-plane 0,1,0"),
                   &out),
            2);
  EXPECT_NE(out.find("--laser-plane"), std::string::npos) << out;
  EXPECT_EQ(
      RunCmd(StripeCmd(ini, d / "none.lcmlog", d / "o.lcmlog",
                       "--camera " + (d / "missing.yaml") + " --laser-plane " + PlaneOption()),
             &out),
      2);
  EXPECT_NE(out.find("missing.yaml"), std::string::npos) << out;
  WriteText(d / "typo.ini", "[detector]\nthreshhold = 30\n");
  EXPECT_EQ(RunCmd(StripeCmd(d / "typo.ini", d / "none.lcmlog", d / "o.lcmlog",
                             "--camera " + (d / "cam.yaml") + " --laser-plane " + PlaneOption()),
                   &out),
            2);
  EXPECT_NE(out.find("[detector] threshhold: unknown key"), std::string::npos) << out;
}

TEST(ImageImporter, FolderInNaturalOrderFilesInTheGivenOrder) {
  Dir d("stripe_import");
  civnav::apps_test::fs::create_directories(d.path / "imgs");
  const cv::Mat grey(kH, kW, CV_8UC1, cv::Scalar(50));
  const cv::Mat colour(kH, kW, CV_8UC3, cv::Scalar(10, 20, 30));
  ASSERT_TRUE(cv::imwrite(d / "imgs/img1.png", grey));
  ASSERT_TRUE(cv::imwrite(d / "imgs/img2.jpg", colour));
  WriteText(d / "imgs/img3.png", "not a png");  // unreadable: skipped, its slot kept
  ASSERT_TRUE(cv::imwrite(d / "imgs/img10.bmp", colour));
  WriteText(d / "imgs/notes.txt", "ignored");
  std::string out;
  ASSERT_EQ(RunCmd(std::string(IMPORT_EXE) + " images " + (d / "imgs") + " --out " +
                       (d / "a.lcmlog") + " --fps 20 --start-utime 1000 --source cam0",
                   &out),
            0)
      << out;
  EXPECT_NE(out.find("img3.png"), std::string::npos) << out;
  EXPECT_NE(out.find("images 3, skipped 1"), std::string::npos) << out;
  const auto a = ReadLog<image_t>(d / "a.lcmlog", "CIVNAV_STRIPE_IMAGES");
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(a[0].file_name, "img1.png");
  EXPECT_EQ(a[1].file_name, "img2.jpg");
  EXPECT_EQ(a[2].file_name, "img10.bmp");
  EXPECT_EQ(a[0].utime, 1000);
  EXPECT_EQ(a[1].utime, 1000 + 50000);
  EXPECT_EQ(a[2].utime, 1000 + 150000);  // i = 3: img3's slot stays unused
  EXPECT_EQ(a[0].source, "cam0");
  EXPECT_EQ(int{a[0].pixel_format}, int{image_t::PIXEL_PNG});
  EXPECT_EQ(int{a[1].pixel_format}, int{image_t::PIXEL_JPEG});
  EXPECT_EQ(int{a[2].pixel_format}, int{image_t::PIXEL_BGR8});
  EXPECT_EQ(a[2].row_stride, 3 * kW);
  EXPECT_EQ(a[2].data[2], 30);  // BGR order: red third
  for (const auto& m : a) EXPECT_EQ(m.width * 1000 + m.height, kW * 1000 + kH);
  // Files in the order given, defaults (10 Hz from 0, source camera), another channel.
  ASSERT_EQ(RunCmd(std::string(IMPORT_EXE) + " images " + (d / "imgs/img10.bmp") + " " +
                       (d / "imgs/img1.png") + " --out 'file://" + (d / "b.lcmlog") +
                       "?mode=w' --channel CAM",
                   &out),
            0)
      << out;
  const auto b = ReadLog<image_t>(d / "b.lcmlog", "CAM");
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b[0].file_name, "img10.bmp");
  EXPECT_EQ(b[1].file_name, "img1.png");
  EXPECT_EQ(b[1].utime, 100000);
  EXPECT_EQ(b[0].source, "camera");
  // Usage errors: exit 2.
  EXPECT_EQ(
      RunCmd(std::string(IMPORT_EXE) + " images " + (d / "nothing") + " --out x.lcmlog", &out), 2);
  EXPECT_NE(out.find("no such file or folder"), std::string::npos) << out;
  EXPECT_EQ(RunCmd(std::string(IMPORT_EXE) + " images " + (d / "imgs") + " --fps 0 --out " +
                       (d / "c.lcmlog"),
                   &out),
            2);
}

TEST(ImageImporter, AVideoBecomesRawFramesAtTheGivenRate) {
  Dir d("stripe_video");
  {
    cv::VideoWriter w(d / "clip.avi", cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25,
                      cv::Size(kW, kH));
    if (!w.isOpened()) GTEST_SKIP() << "OpenCV cannot write an MJPG AVI here";
    for (int i = 0; i < 4; ++i) w.write(cv::Mat(kH, kW, CV_8UC3, cv::Scalar(0, 0, 50 * i)));
  }
  std::string out;
  ASSERT_EQ(RunCmd(std::string(IMPORT_EXE) + " images " + (d / "clip.avi") + " --fps 25 --out " +
                       (d / "v.lcmlog") + " --source front",
                   &out),
            0)
      << out;
  const auto v = ReadLog<image_t>(d / "v.lcmlog", "CIVNAV_STRIPE_IMAGES");
  ASSERT_EQ(v.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(v[i].file_name, "clip.avi#" + std::to_string(i));
    EXPECT_EQ(v[i].utime, i * 40000);
    EXPECT_EQ(int{v[i].pixel_format}, int{image_t::PIXEL_BGR8});
    EXPECT_EQ(v[i].size, 3 * kW * kH);
    EXPECT_EQ(v[i].source, "front");
  }
  EXPECT_NEAR(v[3].data[2], 150, 8);  // red of frame 3 (MJPEG is lossy)
}

TEST(StripeToScan, RealKheraImagesEndToEndWithTheShippedConfig) {
  const std::string dir = std::string(CIVNAV_DATA_DIR) + "/stripe/khera";
  if (!std::ifstream(dir + "/calib_transcribed.yaml")) {
    std::printf("skipped: the real images are absent (%s)\n", dir.c_str());
    GTEST_SKIP() << "real images absent: " << dir;
  }
  Dir d("stripe_khera");
  std::string out;
  ASSERT_EQ(
      RunCmd(std::string(IMPORT_EXE) + " images " + dir + " --out " + (d / "khera.lcmlog"), &out),
      0)
      << out;
  // laser_plane_ABCD of calib_transcribed.yaml.
  ASSERT_EQ(
      RunCmd(StripeCmd(Source("config/stripe_to_scan.ini"), d / "khera.lcmlog", d / "prof.lcmlog",
                       "--camera " + dir +
                           "/calib_transcribed.yaml --laser-plane "
                           "0.04493705,-0.93709475,0.3461706,-0.16562456 --results " +
                           (d / "res")),
             &out),
      0)
      << out;
  std::printf("%s", out.c_str());
  EXPECT_NE(out.find("in 10, out 10, rejected 0"), std::string::npos) << out;
  EXPECT_NE(out.find("masked_columns=0"), std::string::npos) << out;
  const auto profiles = ReadLog<range_profile_t>(d / "prof.lcmlog", "CIVNAV_RANGE_PROFILES");
  ASSERT_EQ(profiles.size(), 10u);
  int64_t points = 0, outside = 0;
  for (const auto& p : profiles) {
    ExpectFinite(p);
    EXPECT_EQ(p.columns, 640);
    EXPECT_GE(p.n_points, 0.85 * p.columns) << p.file_name;
    points += p.n_points;
    // In all ten images the stripe lies in rows 190-310 (the floor and the blocks' tops, by
    // inspection of the overlays): a point outside that band is not the stripe.
    for (const auto& q : p.points) outside += q.v_px < 190 || q.v_px > 310;
  }
  EXPECT_GE(points - outside, 6100);  // 6173 measured; 5983 with continuity = neighbours
  EXPECT_LE(outside, 100);            // 64 measured; 406 with continuity = neighbours
  EXPECT_EQ(profiles[0].file_name, "img0002.jpg");
  EXPECT_EQ(profiles[9].file_name, "img0086.jpg");
  uint64_t rows = 0;
  ExpectCsvFinite(d / "res/profiles.csv", {"source"}, &rows);
  EXPECT_EQ(rows, static_cast<uint64_t>(points));
}

// The shipped config ([detector] continuity = path) against a copy of it with continuity =
// neighbours, on the same real images: under neighbours the red hose reel at the top of img0086
// (rows 12-35 over columns 528-557, brighter in red-green than the stripe there) takes 29 of those
// columns from the stripe, and the columns of img0040 where the blocks hide the stripe (150-200)
// each give a point from whatever is brightest there; the path takes 9 reel points (mostly columns
// 550-556, where the stripe is wide and the reel not) and leaves most occluded columns empty,
// counted as unsupported. docs/stripe.md, "Real images".
TEST(StripeToScan, RealKheraImagesPathContinuityDropsTheReelAndTheOccludedColumns) {
  const std::string dir = std::string(CIVNAV_DATA_DIR) + "/stripe/khera";
  if (!std::ifstream(dir + "/calib_transcribed.yaml")) {
    std::printf("skipped: the real images are absent (%s)\n", dir.c_str());
    GTEST_SKIP() << "real images absent: " << dir;
  }
  Dir d("stripe_khera_path");
  std::string out;
  ASSERT_EQ(RunCmd(std::string(IMPORT_EXE) + " images " + dir + "/img0040.jpg " + dir +
                       "/img0086.jpg --out " + (d / "khera.lcmlog"),
                   &out),
            0)
      << out;
  {
    std::ifstream in(Source("config/stripe_to_scan.ini"));
    std::ofstream o(d / "neighbours.ini");
    std::string line;
    while (std::getline(in, line)) {
      if (line.rfind("continuity", 0) == 0) line = "continuity = neighbours";
      o << line << "\n";
    }
  }
  struct Counts {
    int reel = 0, occluded = 0;
  };
  auto run = [&](const std::string& config, const std::string& name) {
    const std::string prof = d / (name + ".lcmlog");
    EXPECT_EQ(RunCmd(StripeCmd(config, d / "khera.lcmlog", prof,
                               "--camera " + dir +
                                   "/calib_transcribed.yaml --laser-plane "
                                   "0.04493705,-0.93709475,0.3461706,-0.16562456"),
                     &out),
              0)
        << out;
    const auto profiles = ReadLog<range_profile_t>(prof, "CIVNAV_RANGE_PROFILES");
    EXPECT_EQ(profiles.size(), 2u);
    Counts c;
    for (const auto& p : profiles) {
      ExpectFinite(p);
      for (const auto& q : p.points) {
        if (p.file_name == "img0086.jpg" && q.u_px >= 528 && q.u_px < 558 && q.v_px < 60) ++c.reel;
        if (p.file_name == "img0040.jpg" && q.u_px >= 150 && q.u_px < 200) ++c.occluded;
      }
    }
    return c;
  };
  const Counts path = run(Source("config/stripe_to_scan.ini"), "path");
  const Counts neighbours = run(d / "neighbours.ini", "neighbours");
  std::printf(
      "reel points: neighbours %d, path %d; occluded-column points: neighbours %d, "
      "path %d\n",
      neighbours.reel, path.reel, neighbours.occluded, path.occluded);
  EXPECT_GE(neighbours.reel, 20);
  EXPECT_LE(path.reel, 10);  // 9 measured: mostly columns 550-556, where the stripe is wide
  EXPECT_GE(neighbours.occluded, 45);
  EXPECT_LE(path.occluded, 15);
  EXPECT_NE(out.find("unsupported_columns="), std::string::npos) << out;
}

}  // namespace
