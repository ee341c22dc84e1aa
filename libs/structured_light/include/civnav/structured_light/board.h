// Calibration boards: their geometry and their detection in an image (OpenCV calib3d).
//
// Board frame: the board's plane is z = 0, x along the pattern's columns, y along its rows,
// metres; the first detected point is the origin. Object points, point (i, j) of row i and
// column j (cols x rows as "COLSxROWS" gives them, OpenCV's patternSize = (cols, rows)):
//   chessboard          (j s, i s, 0)          inner corners, s the square size
//   circles             (j s, i s, 0)          symmetric grid, s the centre spacing
//   asymmetric-circles  ((2 j + i % 2) s, i s, 0)
//                       OpenCV's asymmetric grid: cols circles per row, every other row shifted
//                       by s; s is half the distance between neighbouring centres of one row
//                       (the diagonal neighbour spacing is s sqrt(2)), as in OpenCV's samples.
// Detection: findChessboardCorners (adaptive threshold, normalised image) refined by cornerSubPix
// (window half-size 0.4 x the smallest corner spacing in pixels, 2 to 11 px, 1e-3 px), or
// findCirclesGrid (blob centroids, sub-pixel by construction). Points come in OpenCV's order, row
// by row.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "civnav/structured_light/detect.h"

namespace civnav::structured_light {

struct BoardSpec {
  enum class Type { kChessboard, kCircles, kAsymmetricCircles };
  Type type = Type::kChessboard;
  int cols = 0, rows = 0;  // points per row, rows (OpenCV's patternSize)
  double spacing_m = 0;    // s above, metres

  // cols, rows >= 2 (chessboard >= 3 x 3), spacing finite and > 0.
  bool IsValid(std::string* error) const;
  // The board points in the board frame, row by row.
  std::vector<Eigen::Vector3d> ObjectPoints() const;
  // The pattern's extent in the board frame: [x_min, x_max] x [y_min, y_max] of ObjectPoints.
  Eigen::Vector4d Extent() const;
};

// "chessboard" | "circles" | "asymmetric-circles"; false with the reason otherwise.
bool ParseBoardType(const std::string& text, BoardSpec::Type* type, std::string* error);
const char* ToString(BoardSpec::Type type);
// "COLSxROWS", e.g. "9x6": two positive integers; false with the reason otherwise.
bool ParsePattern(const std::string& text, int* cols, int* rows, std::string* error);

// The board's points in a grey or colour image (colour is converted to luminance), or nullopt
// when the board is not found (all points or none). Throws std::invalid_argument for an invalid
// view or board.
// `subpix_half_window_px` (chessboard only): cornerSubPix's window half-size; 0 (default) takes
// it from the corners' spacing as above, OpenCV's samples use 11.
std::optional<std::vector<Eigen::Vector2d>> DetectBoard(const ImageView& image,
                                                        const BoardSpec& board,
                                                        int subpix_half_window_px = 0);

}  // namespace civnav::structured_light
