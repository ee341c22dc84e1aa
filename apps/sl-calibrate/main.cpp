// sl-calibrate: calibration of the structured-light sensor (libs/structured_light calibrate.h).
//
//   sl-calibrate camera --board TYPE --pattern COLSxROWS --spacing-mm S --out FILE.yaml
//                       [--fix-k3] [--fix-aspect-ratio] [--zero-tangential] IMAGE|FOLDER...
//   sl-calibrate laser --camera FILE|K_FILE,D_FILE --board TYPE --pattern COLSxROWS --spacing-mm S
//                      [--board-images IMAGE|FOLDER...] --stripe-images IMAGE|FOLDER...
//                      --out PLANE.txt [detector and fit options]
//   sl-calibrate laser --camera FILE --target-distances-m Z1,Z2,... --stripe-images ... --out
//   PLANE.txt
//
// Exit status: 0 success, 2 for bad usage, an unreadable image or camera file, images of the
// wrong size, too few boards, or a calibration that cannot be done; 1 when the output cannot be
// written.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "civnav/datasets/files.h"
#include "civnav/runtime/program.h"
#include "civnav/structured_light/calibrate.h"
#include "civnav/structured_light/camera_io.h"

namespace {

namespace sl = civnav::structured_light;
namespace fs = std::filesystem;

const char* const kUsage =
    "usage:\n"
    "  sl-calibrate camera --board chessboard|circles|asymmetric-circles --pattern COLSxROWS\n"
    "                      --spacing-mm S --out FILE.yaml [--fix-k3] [--fix-aspect-ratio]\n"
    "                      [--zero-tangential] [--subpix-window PX] IMAGE|FOLDER...\n"
    "  sl-calibrate laser --camera FILE|K_FILE,D_FILE --board TYPE --pattern COLSxROWS\n"
    "                     --spacing-mm S [--board-images IMAGE|FOLDER...]\n"
    "                     --stripe-images IMAGE|FOLDER... --out PLANE.txt [OPTIONS]\n"
    "  sl-calibrate laser --camera FILE --target-distances-m Z1,Z2,...\n"
    "                     --stripe-images IMAGE|FOLDER... --out PLANE.txt [OPTIONS]\n"
    "  sl-calibrate --help | --version\n"
    "\n"
    "camera: intrinsics by Zhang's method (OpenCV calibrateCamera, k1 k2 p1 p2 k3) from board\n"
    "  images (files in the order given; a folder: its images in natural order). Images where\n"
    "  the board is not found are listed and skipped. Writes an OpenCV FileStorage file\n"
    "  (camera_matrix, distortion_coefficients, image_width, image_height, rms_px) and prints\n"
    "  rms_px=<RMS reprojection error> on its last line. --subpix-window: cornerSubPix's\n"
    "  half-window in pixels (default: 0.4 x the corner spacing, 2 to 11; OpenCV's samples: 11).\n"
    "laser: the laser plane from the stripe on the board. The k-th board image (laser off) and "
    "the\n"
    "  k-th stripe image (laser on) show the same pose; the stripe is found on their difference.\n"
    "  Without --board-images each stripe image serves for both (use a laser colour that the\n"
    "  board does not have, e.g. --colour red-green). With --target-distances-m the k-th stripe\n"
    "  image shows a flat target perpendicular to the optical axis at z = Z_k metres (no board).\n"
    "  Writes A,B,C,D to PLANE.txt (A x + B y + C z + D = 0, camera frame, metres, (A,B,C) unit,\n"
    "  D >= 0: what stripe-to-scan --laser-plane takes) and prints it with its RMS residual.\n"
    "  options: --colour grey|red|red-green|... (default grey), --threshold T (default 40),\n"
    "           --expected-width-px W (default 4), --inlier-mm M (RANSAC threshold, default 2),\n"
    "           --board-margin-mm M (stripe points kept up to M beyond the pattern's outer\n"
    "           points; default one spacing for a chessboard, half for circles)\n"
    "Board spacing: the square size (chessboard), the centre spacing (circles); for\n"
    "asymmetric-circles half the distance between neighbouring centres of one row (OpenCV's).\n"
    "Exit status: 0 done; 2 bad usage, unreadable input, too few boards, impossible calibration;\n"
    "1 the output could not be written.\n";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

const std::vector<std::string> kImageExtensions = {".png", ".jpg", ".jpeg", ".bmp",
                                                   ".pgm", ".ppm", ".tif",  ".tiff"};

// Files in the order given; a folder contributes its images in natural order.
std::vector<std::string> ExpandImages(const std::vector<std::string>& args) {
  std::vector<std::string> out;
  for (const auto& a : args) {
    std::error_code ec;
    if (fs::is_directory(a, ec)) {
      const auto files = civnav::datasets::ListFilesNaturally(a, kImageExtensions);
      if (files.empty()) throw UsageError(a + ": folder holds no images");
      out.insert(out.end(), files.begin(), files.end());
    } else {
      out.push_back(a);
    }
  }
  return out;
}

struct Image {
  cv::Mat mat;  // 8-bit grey or BGR
  sl::ImageView view() const {
    sl::ImageView v;
    v.width = mat.cols;
    v.height = mat.rows;
    v.stride = static_cast<int>(mat.step[0]);
    v.format = mat.channels() == 1 ? sl::ImageView::Format::kGray8 : sl::ImageView::Format::kBgr8;
    v.data = mat.data;
    return v;
  }
};

Image ReadImage(const std::string& path) {
  Image im;
  im.mat = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (im.mat.empty()) throw UsageError(path + ": cannot read the image");
  if (im.mat.depth() != CV_8U) throw UsageError(path + ": not an 8-bit image");
  if (im.mat.channels() == 4) cv::cvtColor(im.mat, im.mat, cv::COLOR_BGRA2BGR);
  if (im.mat.channels() != 1 && im.mat.channels() != 3)
    throw UsageError(path + ": not a grey or colour image");
  return im;
}

double ParseNumber(const std::string& option, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(v))
    throw UsageError(option + ": \"" + text + "\" is not a number");
  return v;
}

std::vector<double> ParseList(const std::string& option, const std::string& text) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(ParseNumber(option, item));
  if (out.empty()) throw UsageError(option + ": empty list");
  return out;
}

// --key value options, --flag flags, and lists (--stripe-images A B C) up to the next option.
struct Args {
  std::map<std::string, std::string> values;
  std::map<std::string, std::vector<std::string>> lists;
  std::vector<std::string> positional;
  std::map<std::string, bool> flags;
  bool Has(const std::string& k) const { return values.count(k) > 0; }
  std::string Need(const std::string& k) const {
    const auto it = values.find(k);
    if (it == values.end()) throw UsageError("missing " + k);
    return it->second;
  }
};

Args Parse(int argc, char** argv, const std::vector<std::string>& value_opts,
           const std::vector<std::string>& list_opts, const std::vector<std::string>& flag_opts) {
  auto in = [](const std::vector<std::string>& v, const std::string& s) {
    return std::find(v.begin(), v.end(), s) != v.end();
  };
  Args a;
  for (int i = 2; i < argc; ++i) {
    const std::string s = argv[i];
    if (s.rfind("--", 0) != 0) {
      a.positional.push_back(s);
    } else if (in(flag_opts, s)) {
      a.flags[s] = true;
    } else if (in(value_opts, s)) {
      if (i + 1 >= argc) throw UsageError(s + " needs a value");
      if (a.values.count(s)) throw UsageError(s + " given twice");
      a.values[s] = argv[++i];
    } else if (in(list_opts, s)) {
      if (a.lists.count(s)) throw UsageError(s + " given twice");
      auto& l = a.lists[s];
      while (i + 1 < argc && std::string(argv[i + 1]).rfind("--", 0) != 0) l.push_back(argv[++i]);
      if (l.empty()) throw UsageError(s + " needs at least one image");
    } else {
      throw UsageError("unknown option " + s);
    }
  }
  return a;
}

sl::BoardSpec ParseBoard(const Args& a) {
  sl::BoardSpec b;
  std::string error;
  if (!sl::ParseBoardType(a.Need("--board"), &b.type, &error))
    throw UsageError("--board: " + error);
  if (!sl::ParsePattern(a.Need("--pattern"), &b.cols, &b.rows, &error))
    throw UsageError("--pattern: " + error);
  b.spacing_m = ParseNumber("--spacing-mm", a.Need("--spacing-mm")) * 1e-3;
  if (!b.IsValid(&error)) throw UsageError(error);
  return b;
}

void CheckSize(const std::string& path, const cv::Mat& m, int* width, int* height) {
  if (*width == 0) {
    *width = m.cols;
    *height = m.rows;
  } else if (m.cols != *width || m.rows != *height) {
    std::ostringstream e;
    e << path << ": image is " << m.cols << " x " << m.rows << ", the first was " << *width << " x "
      << *height;
    throw UsageError(e.str());
  }
}

void WriteOrFail(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  f.close();
  if (!f) throw std::ios_base::failure(path + ": cannot write");
}

int Camera(int argc, char** argv) {
  const Args a =
      Parse(argc, argv, {"--board", "--pattern", "--spacing-mm", "--out", "--subpix-window"}, {},
            {"--fix-k3", "--fix-aspect-ratio", "--zero-tangential"});
  const sl::BoardSpec board = ParseBoard(a);
  const std::string out = a.Need("--out");
  if (a.positional.empty()) throw UsageError("no images given");
  const auto files = ExpandImages(a.positional);
  int window = 0;
  if (a.Has("--subpix-window")) {
    const double w = ParseNumber("--subpix-window", a.Need("--subpix-window"));
    if (!(w >= 1 && w <= 50 && w == std::floor(w)))
      throw UsageError("--subpix-window: an integer in [1, 50] pixels");
    window = static_cast<int>(w);
  }
  std::vector<std::vector<Eigen::Vector2d>> views;
  std::vector<std::string> used;
  int width = 0, height = 0, not_found = 0;
  for (const auto& f : files) {
    const Image im = ReadImage(f);
    CheckSize(f, im.mat, &width, &height);
    auto points = sl::DetectBoard(im.view(), board, window);
    if (!points) {
      std::cout << "board not found, skipped: " << f << "\n";
      ++not_found;
      continue;
    }
    views.push_back(std::move(*points));
    used.push_back(f);
  }
  sl::CameraCalibrationOptions opt;
  opt.fix_k3 = a.flags.count("--fix-k3") > 0;
  opt.fix_aspect_ratio = a.flags.count("--fix-aspect-ratio") > 0;
  opt.zero_tangential = a.flags.count("--zero-tangential") > 0;
  const sl::CameraCalibration cal = sl::CalibrateCamera(views, board, width, height, opt);
  const auto& k = cal.intrinsics;
  {
    cv::FileStorage fsout(out, cv::FileStorage::WRITE);
    if (!fsout.isOpened()) throw std::ios_base::failure(out + ": cannot write");
    fsout << "image_width" << width << "image_height" << height;
    fsout << "camera_matrix" << (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
    fsout << "distortion_coefficients" << (cv::Mat_<double>(1, 5) << k.k1, k.k2, k.p1, k.p2, k.k3);
    fsout << "distortion_model"
          << "plumb_bob";
    fsout << "rms_px" << cal.rms_px;
    fsout << "views_used" << static_cast<int>(views.size());
    fsout << "board" << sl::ToString(board.type);
    fsout << "pattern" << (std::to_string(board.cols) + "x" + std::to_string(board.rows));
    fsout << "spacing_m" << board.spacing_m;
  }
  for (size_t i = 0; i < used.size(); ++i)
    std::cout << "view " << used[i] << ": rms_px=" << cal.view_rms_px[i] << "\n";
  std::cout << std::setprecision(10) << "fx=" << k.fx << " fy=" << k.fy << " cx=" << k.cx
            << " cy=" << k.cy << " k1=" << k.k1 << " k2=" << k.k2 << " p1=" << k.p1
            << " p2=" << k.p2 << " k3=" << k.k3 << "\n"
            << "views " << views.size() << " of " << files.size() << " (board not found in "
            << not_found << "), written " << out << "\n"
            << std::setprecision(6) << "rms_px=" << cal.rms_px << std::endl;
  return 0;
}

int Laser(int argc, char** argv) {
  const Args a =
      Parse(argc, argv,
            {"--camera", "--board", "--pattern", "--spacing-mm", "--out", "--target-distances-m",
             "--colour", "--threshold", "--expected-width-px", "--inlier-mm", "--board-margin-mm"},
            {"--board-images", "--stripe-images"}, {});
  if (!a.positional.empty()) throw UsageError("unexpected argument " + a.positional.front());
  const std::string out = a.Need("--out");
  sl::Camera camera(sl::LoadCamera(a.Need("--camera")));
  const bool flat = a.Has("--target-distances-m");
  if (flat && (a.Has("--board") || a.lists.count("--board-images")))
    throw UsageError("--target-distances-m is the flat-target form: no --board, --board-images");
  const auto stripe_it = a.lists.find("--stripe-images");
  if (stripe_it == a.lists.end()) throw UsageError("missing --stripe-images");
  const auto stripes = ExpandImages(stripe_it->second);
  std::vector<std::string> boards;
  if (a.lists.count("--board-images")) {
    boards = ExpandImages(a.lists.at("--board-images"));
    if (boards.size() != stripes.size())
      throw UsageError("--board-images gives " + std::to_string(boards.size()) +
                       " images, --stripe-images " + std::to_string(stripes.size()));
  }
  sl::BoardSpec board;
  std::vector<double> distances;
  if (flat) {
    distances = ParseList("--target-distances-m", a.Need("--target-distances-m"));
    if (distances.size() != stripes.size())
      throw UsageError("--target-distances-m gives " + std::to_string(distances.size()) +
                       " distances, --stripe-images " + std::to_string(stripes.size()));
    for (double z : distances)
      if (!(z > 0)) throw UsageError("--target-distances-m: distances must be > 0");
  } else {
    board = ParseBoard(a);
  }
  sl::DetectorSettings det;
  std::string error;
  if (a.Has("--colour")) {
    const auto c = sl::LaserColour::Parse(a.Need("--colour"), &error);
    if (!c) throw UsageError("--colour: " + error);
    det.colour = *c;
  }
  if (a.Has("--threshold")) det.threshold = ParseNumber("--threshold", a.Need("--threshold"));
  if (a.Has("--expected-width-px"))
    det.expected_width_px = ParseNumber("--expected-width-px", a.Need("--expected-width-px"));
  if (!det.IsValid(&error)) throw UsageError(error);
  sl::PlaneFitOptions fit_opt;
  if (a.Has("--inlier-mm"))
    fit_opt.inlier_threshold_m = ParseNumber("--inlier-mm", a.Need("--inlier-mm")) * 1e-3;
  if (!(fit_opt.inlier_threshold_m > 0)) throw UsageError("--inlier-mm must be > 0");
  double margin =
      board.type == sl::BoardSpec::Type::kChessboard ? board.spacing_m : 0.5 * board.spacing_m;
  if (a.Has("--board-margin-mm"))
    margin = ParseNumber("--board-margin-mm", a.Need("--board-margin-mm")) * 1e-3;

  std::vector<std::vector<Eigen::Vector3d>> views;
  std::vector<std::string> names;
  int skipped = 0;
  for (size_t k = 0; k < stripes.size(); ++k) {
    const Image stripe = ReadImage(stripes[k]);
    std::string size_error;
    if (!camera.SetImageSize(stripe.mat.cols, stripe.mat.rows, &size_error))
      throw UsageError(stripes[k] + ": " + size_error);
    Image board_image;
    if (!boards.empty()) {
      board_image = ReadImage(boards[k]);
      if (board_image.mat.size() != stripe.mat.size() ||
          board_image.mat.channels() != stripe.mat.channels())
        throw UsageError(boards[k] + ": not the size and format of " + stripes[k]);
    }
    sl::TargetPlane target;
    if (flat) {
      target = sl::FlatTarget(distances[k]);
    } else {
      const Image& b = boards.empty() ? stripe : board_image;
      const auto points = sl::DetectBoard(b.view(), board);
      const auto pose = points ? sl::EstimateBoardPose(camera, board, *points) : std::nullopt;
      if (!pose) {
        std::cout << "board not found, skipped: " << (boards.empty() ? stripes[k] : boards[k])
                  << "\n";
        ++skipped;
        continue;
      }
      target = sl::BoardTarget(*pose, board, margin);
    }
    const sl::ImageView bv = board_image.view();
    const sl::IntensityImage I =
        sl::StripeIntensity(stripe.view(), boards.empty() ? nullptr : &bv, det.colour);
    const sl::StripeOnTarget s = sl::StripePointsOnTarget(camera, I, det, target);
    std::cout << "view " << stripes[k] << ": columns " << s.columns << ", stripe " << s.found
              << ", on target " << s.points.size() << ", off target " << s.off_target << ", no ray "
              << s.no_ray;
    if (target.pose) std::cout << ", board pose rms_px=" << target.pose->rms_px;
    std::cout << "\n";
    views.push_back(s.points);
    names.push_back(stripes[k]);
  }
  if (!flat && views.size() < 2)
    throw sl::CalibrationError("too few boards found: " + std::to_string(views.size()) +
                               " (need at least two poses)");
  const sl::PlaneFit fit = sl::FitLaserPlane(views, fit_opt);
  for (size_t k = 0; k < names.size(); ++k)
    std::cout << "view " << names[k] << ": inliers " << fit.view_inliers[k] << ", outliers "
              << fit.view_outliers[k] << "\n";
  std::ostringstream plane;
  plane << std::setprecision(9) << fit.abcd[0] << "," << fit.abcd[1] << "," << fit.abcd[2] << ","
        << fit.abcd[3];
  WriteOrFail(out, plane.str() + "\n");
  std::cout << "views used " << fit.views_used << " of " << stripes.size() << " (skipped "
            << skipped << "), inliers " << fit.inliers << ", outliers " << fit.outliers
            << ", written " << out << "\n"
            << "plane=" << plane.str() << " rms_mm=" << std::setprecision(4) << fit.rms_m * 1e3
            << std::endl;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
    std::cout << kUsage;
    return 0;
  }
  if (argc >= 2 && std::string(argv[1]) == "--version") {
    std::cout << "sl-calibrate " << civnav::runtime::Version() << "\n";
    return 0;
  }
  try {
    if (argc < 2) throw UsageError("no subcommand (camera or laser)");
    const std::string cmd = argv[1];
    if (cmd == "camera") return Camera(argc, argv);
    if (cmd == "laser") return Laser(argc, argv);
    throw UsageError("unknown subcommand \"" + cmd + "\" (camera or laser)");
  } catch (const UsageError& e) {
    std::cerr << "sl-calibrate: " << e.what() << "\n" << kUsage;
    return 2;
  } catch (const sl::CameraFileError& e) {
    std::cerr << "sl-calibrate: --camera: " << e.what() << "\n";
    return 2;
  } catch (const sl::CalibrationError& e) {
    std::cerr << "sl-calibrate: " << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "sl-calibrate: " << e.what() << "\n";
    return 2;
  } catch (const std::runtime_error& e) {
    // Folder listing errors (datasets) and the like are input errors; write failures are
    // ios_base::failure below.
    if (dynamic_cast<const std::ios_base::failure*>(&e)) {
      std::cerr << "sl-calibrate: " << e.what() << "\n";
      return 1;
    }
    std::cerr << "sl-calibrate: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "sl-calibrate: " << e.what() << "\n";
    return 1;
  }
}
