// Speed of the stripe pipeline (docs/stripe.md, "Speed"), 640x480 grey frames, one thread:
//   Fast      the fast path from the raw image bytes: ProfileBuilder::Build (intensity, per-column
//             detection, undistortion of the centres only, triangulation, r(k))
//   OpenCV    an OpenCV full-frame pipeline written plainly: remap with precomputed maps,
//             filter2D with a 7x1 kernel to float, threshold, a column scan for the longest run
//             (its centre row, no triangulation)
//   FastShipped  Fast with config/stripe_to_scan.ini's [detector] and [range] settings as shipped
//             (continuity = path, expected_width_px = 3, the 0.02-5 m gate; its colour is
//             ignored for grey frames)
//   DetectOnly  StripeDetector alone on the grey frame (the split of Fast)
//   KheraFast  the shipped settings on the Khera images (../shared/data/stripe/khera, or
//             KHERA_DIR), BGR8 as decoded, the transcribed calibration: what stripe-to-scan's
//             handler runs per frame (colour to intensity included); skipped when absent
//   KheraJpegDecode  cv::imdecode of the Khera JPEG files' bytes (IMREAD_UNCHANGED, what
//             stripe-to-scan does with a PIXEL_JPEG image_t): the decode's own cost
//   Argmax    a bare per-column argmax over the same frames (row-wise, so the compiler
//             vectorises it)
// each on one cache-resident frame (/1) and on 64 frames cycled (/64, 19.7 MB: beyond the
// caches). Built with -O3 -march=native (this target only).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "civnav/core/config.h"
#include "civnav/structured_light/camera_io.h"
#include "civnav/structured_light/profile.h"
#include "test_util.h"

namespace sl = civnav::structured_light;

namespace {

constexpr int kW = 640, kH = 480;

// 64 frames: a stripe (sigma 1.5 px, peak 200) that wanders over the image, 2% noise, and a
// weaker reflection in a fifth of the columns.
const std::vector<sl::IntensityImage>& Frames() {
  static const std::vector<sl::IntensityImage> frames = [] {
    std::vector<sl::IntensityImage> f;
    for (int i = 0; i < 64; ++i) {
      const double base = 200 + 60 * std::sin(0.3 * i);
      f.push_back(sl::testing::Render(
          kW, kH, 20,
          [&](int u) {
            std::vector<sl::testing::Line> l{{base + 40 * std::sin(u * 0.01 + i), 1.5, 200}};
            if ((u / 16 + i) % 5 == 0) l.push_back({base + 70, 3, 120});
            return l;
          },
          5.1, 1000 + i));
    }
    return f;
  }();
  return frames;
}

sl::ImageView View(const sl::IntensityImage& im) {
  sl::ImageView v;
  v.width = im.width;
  v.height = im.height;
  v.stride = im.width;
  v.format = sl::ImageView::Format::kGray8;
  v.data = im.data.data();
  return v;
}

// config/stripe_to_scan.ini as shipped (CIVNAV_SOURCE_DIR: the repository, from CMake).
sl::ProfileSettings ShippedSettings() {
  const civnav::Config c =
      civnav::Config::FromFile(std::string(CIVNAV_SOURCE_DIR) + "/config/stripe_to_scan.ini");
  return sl::LoadStripeSettings(c).profile;
}

void Run(benchmark::State& state, sl::ProfileBuilder* b, const std::vector<sl::ImageView>& views) {
  const int n = std::min<int>(static_cast<int>(state.range(0)), static_cast<int>(views.size()));
  sl::Profile p;
  std::string error;
  int i = 0;
  int64_t points = 0;
  for (auto _ : state) {
    if (!b->Build(views[i], &p, &error)) state.SkipWithError(error.c_str());
    points += static_cast<int64_t>(p.points.size());
    benchmark::DoNotOptimize(p.points.data());
    i = (i + 1) % n;
  }
  state.counters["points_per_frame"] = static_cast<double>(points) / state.iterations();
  state.counters["frames"] = n;
}

std::string KheraDir() {
  const char* env = std::getenv("KHERA_DIR");
  return env ? env : std::string(CIVNAV_SOURCE_DIR) + "/../shared/data/stripe/khera";
}

const char* const kKheraNames[] = {"img0002", "img0010", "img0020", "img0030", "img0040",
                                   "img0050", "img0060", "img0070", "img0080", "img0086"};

std::vector<sl::ImageView> Views() {
  std::vector<sl::ImageView> v;
  for (const auto& f : Frames()) v.push_back(View(f));
  return v;
}

void Fast(benchmark::State& state) {
  sl::ProfileSettings ps;
  ps.detector.expected_width_px = 3.5;
  // The paper's laser: 20 deg, 0.1 m above the camera.
  sl::ProfileBuilder b(sl::Camera(sl::testing::DistortedCamera()), sl::LaserPlane::Paper(0.35, 0.1),
                       ps);
  Run(state, &b, Views());
}

void FastShipped(benchmark::State& state) {
  sl::ProfileBuilder b(sl::Camera(sl::testing::DistortedCamera()), sl::LaserPlane::Paper(0.35, 0.1),
                       ShippedSettings());
  Run(state, &b, Views());
}

// The split of Fast: the detector alone on the grey frame (read in place, no triangulation).
void DetectOnly(benchmark::State& state) {
  const auto& frames = Frames();
  const int n = static_cast<int>(state.range(0));
  sl::DetectorSettings d;
  d.expected_width_px = 3.5;
  sl::StripeDetector detector(d);
  sl::Detection det;
  int i = 0;
  for (auto _ : state) {
    detector.Detect(View(frames[i]), nullptr, &det);
    benchmark::DoNotOptimize(det.columns.data());
    i = (i + 1) % n;
  }
}

void KheraFast(benchmark::State& state) {
  const char* env = std::getenv("KHERA_DIR");
  const std::string dir =
      env ? env : std::string(CIVNAV_SOURCE_DIR) + "/../shared/data/stripe/khera";
  static std::vector<cv::Mat> images;
  if (images.empty())
    for (const char* name : {"img0002", "img0010", "img0020", "img0030", "img0040", "img0050",
                             "img0060", "img0070", "img0080", "img0086"}) {
      const cv::Mat im = cv::imread(dir + "/" + name + ".jpg", cv::IMREAD_COLOR);
      if (!im.empty()) images.push_back(im);
    }
  if (images.empty()) {
    state.SkipWithError(("Khera images absent: " + dir).c_str());
    for (auto _ : state) {
    }
    return;
  }
  std::vector<sl::ImageView> views;
  for (const cv::Mat& im : images)
    views.push_back(sl::ImageView{im.cols, im.rows, static_cast<int>(im.step),
                                  sl::ImageView::Format::kBgr8, im.data});
  // The transcribed calibration's laser_plane_ABCD (docs/stripe.md, "Program").
  sl::ProfileBuilder b(
      sl::Camera(sl::LoadCamera(dir + "/calib_transcribed.yaml")),
      sl::LaserPlane(Eigen::Vector4d(0.04493705, -0.93709475, 0.3461706, -0.16562456)),
      ShippedSettings());
  Run(state, &b, views);
}

void OpenCv(benchmark::State& state) {
  const auto& frames = Frames();
  const int n = static_cast<int>(state.range(0));
  const auto k = sl::testing::DistortedCamera();
  const cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  const cv::Mat D = (cv::Mat_<double>(1, 5) << k.k1, k.k2, k.p1, k.p2, k.k3);
  cv::Mat map1, map2;
  cv::initUndistortRectifyMap(K, D, cv::Mat(), K, cv::Size(kW, kH), CV_32FC1, map1, map2);
  const cv::Mat kernel = cv::Mat::ones(7, 1, CV_32F) / 7.0f;
  cv::Mat undist, filtered, binary;
  std::vector<float> centre(kW);
  int i = 0;
  for (auto _ : state) {
    const cv::Mat raw(kH, kW, CV_8UC1, const_cast<uint8_t*>(frames[i].data.data()));
    cv::remap(raw, undist, map1, map2, cv::INTER_LINEAR);
    cv::filter2D(undist, filtered, CV_32F, kernel);
    cv::threshold(filtered, binary, 40, 1, cv::THRESH_BINARY);
    // The longest run of each column; its middle row.
    for (int u = 0; u < kW; ++u) {
      int best = 0, best_start = -1, run = 0;
      for (int v = 0; v < kH; ++v) {
        if (binary.at<float>(v, u) > 0) {
          if (++run > best) {
            best = run;
            best_start = v - run + 1;
          }
        } else {
          run = 0;
        }
      }
      centre[u] = best_start < 0 ? -1.f : best_start + 0.5f * (best - 1);
    }
    benchmark::DoNotOptimize(centre.data());
    i = (i + 1) % n;
  }
}

void Argmax(benchmark::State& state) {
  const auto& frames = Frames();
  const int n = static_cast<int>(state.range(0));
  std::vector<uint8_t> best(kW);
  std::vector<uint16_t> arg(kW);
  int i = 0;
  for (auto _ : state) {
    const uint8_t* img = frames[i].data.data();
    std::fill(best.begin(), best.end(), 0);
    std::fill(arg.begin(), arg.end(), 0);
    for (int v = 0; v < kH; ++v) {
      const uint8_t* row = img + static_cast<size_t>(v) * kW;
      for (int u = 0; u < kW; ++u) {
        const bool gt = row[u] > best[u];
        best[u] = gt ? row[u] : best[u];
        arg[u] = gt ? static_cast<uint16_t>(v) : arg[u];
      }
    }
    benchmark::DoNotOptimize(arg.data());
    i = (i + 1) % n;
  }
}

void KheraJpegDecode(benchmark::State& state) {
  std::vector<std::vector<uint8_t>> files;
  for (const char* name : kKheraNames) {
    std::ifstream f(KheraDir() + "/" + name + ".jpg", std::ios::binary);
    std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(f)),
                               std::istreambuf_iterator<char>());
    if (!bytes.empty()) files.push_back(std::move(bytes));
  }
  if (files.empty()) {
    state.SkipWithError(("Khera images absent: " + KheraDir()).c_str());
    for (auto _ : state) {
    }
    return;
  }
  const int n = std::min<int>(static_cast<int>(state.range(0)), static_cast<int>(files.size()));
  int i = 0;
  for (auto _ : state) {
    const cv::Mat bytes(1, static_cast<int>(files[i].size()), CV_8UC1, files[i].data());
    const cv::Mat im = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
    benchmark::DoNotOptimize(im.data);
    i = (i + 1) % n;
  }
}

}  // namespace

BENCHMARK(Fast)->Arg(1)->Arg(64)->Unit(benchmark::kMicrosecond);
BENCHMARK(FastShipped)->Arg(1)->Arg(64)->Unit(benchmark::kMicrosecond);
BENCHMARK(DetectOnly)->Arg(1)->Arg(64)->Unit(benchmark::kMicrosecond);
BENCHMARK(OpenCv)->Arg(1)->Arg(64)->Unit(benchmark::kMicrosecond);
BENCHMARK(Argmax)->Arg(1)->Arg(64)->Unit(benchmark::kMicrosecond);
BENCHMARK(KheraFast)->Arg(1)->Arg(10)->Unit(benchmark::kMicrosecond);
BENCHMARK(KheraJpegDecode)->Arg(10)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
