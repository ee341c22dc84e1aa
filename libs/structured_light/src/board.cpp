#include "civnav/structured_light/board.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace civnav::structured_light {
namespace {

bool Fail(std::string* error, const std::string& why) {
  if (error) *error = why;
  return false;
}

// A positive integer, the whole string.
bool ParsePositive(const std::string& s, int* out) {
  if (s.empty() || s.size() > 6) return false;
  for (char c : s)
    if (c < '0' || c > '9') return false;
  *out = std::atoi(s.c_str());
  return *out > 0;
}

}  // namespace

bool BoardSpec::IsValid(std::string* error) const {
  const int min = type == Type::kChessboard ? 3 : 2;
  if (cols < min || rows < min)
    return Fail(error, "board pattern " + std::to_string(cols) + "x" + std::to_string(rows) +
                           ": need at least " + std::to_string(min) + "x" + std::to_string(min));
  if (!(spacing_m > 0 && std::isfinite(spacing_m)))
    return Fail(error, "board spacing must be finite and > 0");
  return true;
}

std::vector<Eigen::Vector3d> BoardSpec::ObjectPoints() const {
  std::vector<Eigen::Vector3d> p;
  p.reserve(static_cast<size_t>(cols) * rows);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) {
      const double x =
          type == Type::kAsymmetricCircles ? (2 * j + i % 2) * spacing_m : j * spacing_m;
      p.emplace_back(x, i * spacing_m, 0);
    }
  return p;
}

Eigen::Vector4d BoardSpec::Extent() const {
  Eigen::Vector4d e(
      std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
      std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity());
  for (const auto& p : ObjectPoints()) {
    e[0] = std::min(e[0], p.x());
    e[1] = std::max(e[1], p.x());
    e[2] = std::min(e[2], p.y());
    e[3] = std::max(e[3], p.y());
  }
  return e;
}

bool ParseBoardType(const std::string& text, BoardSpec::Type* type, std::string* error) {
  if (text == "chessboard")
    *type = BoardSpec::Type::kChessboard;
  else if (text == "circles")
    *type = BoardSpec::Type::kCircles;
  else if (text == "asymmetric-circles")
    *type = BoardSpec::Type::kAsymmetricCircles;
  else
    return Fail(error, "board \"" + text + "\" is not chessboard, circles or asymmetric-circles");
  return true;
}

const char* ToString(BoardSpec::Type type) {
  switch (type) {
    case BoardSpec::Type::kChessboard:
      return "chessboard";
    case BoardSpec::Type::kCircles:
      return "circles";
    case BoardSpec::Type::kAsymmetricCircles:
      return "asymmetric-circles";
  }
  return "unknown";
}

bool ParsePattern(const std::string& text, int* cols, int* rows, std::string* error) {
  const size_t x = text.find_first_of("xX");
  if (x == std::string::npos || !ParsePositive(text.substr(0, x), cols) ||
      !ParsePositive(text.substr(x + 1), rows))
    return Fail(error, "pattern \"" + text + "\" is not COLSxROWS (e.g. 9x6)");
  return true;
}

std::optional<std::vector<Eigen::Vector2d>> DetectBoard(const ImageView& image,
                                                        const BoardSpec& board,
                                                        int subpix_half_window_px) {
  std::string error;
  if (!image.IsValid(&error))
    throw std::invalid_argument("structured_light::DetectBoard: " + error);
  if (!board.IsValid(&error))
    throw std::invalid_argument("structured_light::DetectBoard: " + error);
  const cv::Mat view(image.height, image.width, image.channels() == 1 ? CV_8UC1 : CV_8UC3,
                     const_cast<uint8_t*>(image.data), static_cast<size_t>(image.stride));
  cv::Mat grey;
  if (image.format == ImageView::Format::kGray8)
    grey = view;
  else
    cv::cvtColor(
        view, grey,
        image.format == ImageView::Format::kRgb8 ? cv::COLOR_RGB2GRAY : cv::COLOR_BGR2GRAY);
  const cv::Size size(board.cols, board.rows);
  std::vector<cv::Point2f> points;
  bool found = false;
  if (board.type == BoardSpec::Type::kChessboard) {
    found = cv::findChessboardCorners(
        grey, size, points,
        cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK);
    if (found) {
      // Window half-size: under half the smallest distance between neighbouring corners, so the
      // window never reaches the next corner; at most 11 px (OpenCV's samples), at least 2 px.
      double spacing = std::numeric_limits<double>::infinity();
      for (int i = 0; i < board.rows; ++i)
        for (int j = 0; j < board.cols; ++j) {
          const cv::Point2f& p = points[i * board.cols + j];
          if (j + 1 < board.cols)
            spacing = std::min(spacing, cv::norm(points[i * board.cols + j + 1] - p));
          if (i + 1 < board.rows)
            spacing = std::min(spacing, cv::norm(points[(i + 1) * board.cols + j] - p));
        }
      const int half = subpix_half_window_px > 0
                           ? subpix_half_window_px
                           : std::clamp(static_cast<int>(0.4 * spacing), 2, 11);
      cv::cornerSubPix(
          grey, points, cv::Size(half, half), cv::Size(-1, -1),
          cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-3));
    }
  } else {
    found =
        cv::findCirclesGrid(grey, size, points,
                            board.type == BoardSpec::Type::kCircles ? cv::CALIB_CB_SYMMETRIC_GRID
                                                                    : cv::CALIB_CB_ASYMMETRIC_GRID);
  }
  if (!found || points.size() != static_cast<size_t>(board.cols) * board.rows) return std::nullopt;
  std::vector<Eigen::Vector2d> out;
  out.reserve(points.size());
  for (const auto& p : points) out.emplace_back(p.x, p.y);
  return out;
}

}  // namespace civnav::structured_light
