// PNG plots for engineers reading results: line and point series with optional shaded bands,
// multi-panel figures and equal-aspect map views.
//
// Drawing is done with OpenCV (kept private to the library: this header does not include it).
// Output is deterministic: the same input always gives a byte-identical PNG.
//
// Text is drawn with OpenCV's Hershey font, which only covers ASCII; a few common symbols in
// UTF-8 labels are spelled out (e.g. "σ" -> "sigma", "±" -> "+/-", "µ" -> "u", "°" -> "deg").
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace civnav::plot {

enum class Style { kLine, kPoints, kLinePoints };

// Where the legend box goes inside the plot area; kAuto picks the corner covering the fewest
// data points, kNone hides it. Series with an empty label are not listed.
enum class LegendPos { kAuto, kUpperRight, kUpperLeft, kLowerRight, kLowerLeft, kNone };

struct Series {
  std::string label;
  std::vector<double> x, y;  // same length; NaN/Inf points are skipped (gaps in lines)
  Style style = Style::kLine;
  int color = -1;  // index into the colour-blind-safe palette (PaletteColor); -1 = next in panel
  std::vector<double> band_lo, band_hi;  // optional shaded band (e.g. +/-2 sigma), same length as x
  double line_width = 1.5;               // pixels
  double marker_size = 3.0;              // marker radius in pixels (kPoints, kLinePoints)
};

struct Axes {
  std::string title, xlabel, ylabel;
  std::vector<Series> series;
  // Default: data range with a small margin and "nice" (1-2-5) ticks.
  std::optional<std::pair<double, double>> xlim, ylim;
  bool equal_aspect = false;  // map view: one metre is as long on x as on y
  LegendPos legend = LegendPos::kAuto;
};

struct Figure {
  std::vector<Axes> panels;  // stacked in a grid, row by row
  int columns = 1;
  int panel_width = 900, panel_height = 360;  // pixels
  std::string title;                          // optional figure title
};

// Each throws std::runtime_error naming the path when the file cannot be written, or describing
// the invalid input (x/y or band size mismatch, bad limits or sizes). Empty panels show "no data".
void SavePng(const Figure& fig, const std::string& path);
void SavePng(const Axes& axes, const std::string& path);  // one panel of 900 x 360 pixels

// A camera image with points drawn on it (e.g. the detected stripe centres), written as a PNG
// of the image's own size. `data` is 8-bit grey (channels 1) or BGR (channels 3), row v at
// data + v * stride; each point (x, y) in pixel coordinates (pixel centres at integers) is drawn as
// the pixel nearest it in palette colour `color`, points outside the image and non-finite ones
// are skipped. Throws std::runtime_error for an invalid image or an unwritable path.
struct ImageOverlay {
  int width = 0, height = 0, channels = 1, stride = 0;
  const unsigned char* data = nullptr;
  std::vector<std::pair<double, double>> points;
  int color = 0;
  std::string title;  // drawn in the top-left corner when not empty
};
void SaveImagePng(const ImageOverlay& overlay, const std::string& path);

// The fixed colour-blind-safe palette (Okabe-Ito): blue, vermillion, bluish green, orange,
// reddish purple, sky blue, black, yellow. PaletteColor wraps any index (negative too).
struct Rgb {
  unsigned char r, g, b;
};
int PaletteSize();
Rgb PaletteColor(int index);

// Tick helpers used by the axes, exposed for tests and for callers laying out their own labels.
// NiceTicks: multiples of a 1-2-5 step inside [lo, hi], about `target` intervals, e.g.
// NiceTicks(0, 1, 5) = {0, 0.2, 0.4, 0.6, 0.8, 1}. Empty for non-finite input; {lo} if lo == hi.
std::vector<double> NiceTicks(double lo, double hi, int target);
// FormatTick: compact label for tick value v on an axis with tick spacing step, e.g.
// FormatTick(0.30000000004, 0.1) = "0.3", FormatTick(1e-6, 1e-6) = "1e-06", FormatTick(0, 1) = "0".
std::string FormatTick(double v, double step);

}  // namespace civnav::plot
