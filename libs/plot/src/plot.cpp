#include "civnav/plot/plot.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace civnav::plot {

namespace {

// ---------------------------------------------------------------------------------------------
// Drawing conventions. Everything is laid out in output pixels (doubles) and drawn on a canvas
// kSs times larger, which is then averaged down (INTER_AREA): this gives fractional line widths
// and smoother Hershey text than drawing at 1x. Sub-pixel positions use kShift fractional bits.

constexpr int kSs = 2;
constexpr int kShift = 3;
constexpr double kFrac = 1 << kShift;
constexpr int kFace = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kTextColor(30, 30, 30);
const cv::Scalar kFrameColor(70, 70, 70);
const cv::Scalar kGridColor(222, 222, 222);
const cv::Scalar kMutedText(140, 140, 140);
const cv::Scalar kLegendBorder(195, 195, 195);

constexpr std::array<Rgb, 8> kPalette = {{{0, 114, 178},
                                          {213, 94, 0},
                                          {0, 158, 115},
                                          {230, 159, 0},
                                          {204, 121, 167},
                                          {86, 180, 233},
                                          {0, 0, 0},
                                          {240, 228, 66}}};

struct Font {
  double scale;  // at 1x
  int thick;     // at kSs
};
const Font kTickFont{0.42, 2};
const Font kLegendFont{0.42, 2};
const Font kLabelFont{0.48, 2};
const Font kTitleFont{0.55, 3};
const Font kFigTitleFont{0.65, 3};
const Font kValueFont{0.36, 2};

constexpr double kTickLen = 4;

cv::Scalar Bgr(const Rgb& c) { return cv::Scalar(c.b, c.g, c.r); }

// Hershey fonts are ASCII only: spell out a few symbols engineers put in labels, '?' otherwise.
std::string Ascii(const std::string& s) {
  static const std::array<std::pair<const char*, const char*>, 13> kMap = {{{"\xCF\x83", "sigma"},
                                                                            {"\xCE\xA3", "Sigma"},
                                                                            {"\xC2\xB1", "+/-"},
                                                                            {"\xC2\xB5", "u"},
                                                                            {"\xCE\xBC", "u"},
                                                                            {"\xC2\xB0", "deg"},
                                                                            {"\xC2\xB2", "^2"},
                                                                            {"\xC2\xB3", "^3"},
                                                                            {"\xCE\x94", "Delta"},
                                                                            {"\xCE\xB8", "theta"},
                                                                            {"\xCF\x86", "phi"},
                                                                            {"\xE2\x88\x92", "-"},
                                                                            {"\xC3\x97", "x"}}};
  std::string out;
  out.reserve(s.size());
  for (size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      out += (c >= 0x20 || c == '\t') ? static_cast<char>(c == '\t' ? ' ' : c) : '?';
      ++i;
      continue;
    }
    bool mapped = false;
    for (const auto& [from, to] : kMap) {
      const size_t n = std::strlen(from);
      if (s.compare(i, n, from) == 0) {
        out += to;
        i += n;
        mapped = true;
        break;
      }
    }
    if (mapped) {
      continue;
    }
    const size_t len = c >= 0xF0 ? 4 : c >= 0xE0 ? 3 : c >= 0xC0 ? 2 : 1;
    out += '?';
    i += len;
  }
  return out;
}

int Fix(double v) {
  v = std::clamp(v, -1e5, 1e5);
  return static_cast<int>(std::lround(v * kSs * kFrac));
}
cv::Point Fp(double x, double y) { return {Fix(x), Fix(y)}; }
int Thick(double w) { return std::max(1, static_cast<int>(std::lround(w * kSs))); }

struct TextBox {
  double w, h, base;  // width, cap height, descent (1x)
};

TextBox Measure(const std::string& s, const Font& f) {
  int base = 0;
  const cv::Size sz = cv::getTextSize(s, kFace, f.scale * kSs, f.thick, &base);
  return {sz.width / double(kSs), sz.height / double(kSs), base / double(kSs)};
}

// ha: 0 left, 0.5 centre, 1 right of x. va: 0 top, 0.5 middle, 1 baseline at y (cap height).
void PutText(cv::Mat& m, const std::string& s, double x, double y, const Font& f,
             const cv::Scalar& c, double ha, double va) {
  if (s.empty()) {
    return;
  }
  const TextBox b = Measure(s, f);
  const double ox = x - ha * b.w;
  const double oy = y + b.h * (1 - va);
  cv::putText(m, s, cv::Point(int(std::lround(ox * kSs)), int(std::lround(oy * kSs))), kFace,
              f.scale * kSs, c, f.thick, cv::LINE_AA);
}

// Blend colour c into m through an 8-bit coverage mask placed with its top-left at (x0, y0).
void BlendMask(cv::Mat& m, const cv::Mat& mask, int x0, int y0, const cv::Scalar& c) {
  for (int r = 0; r < mask.rows; ++r) {
    const int y = y0 + r;
    if (y < 0 || y >= m.rows) {
      continue;
    }
    const auto* mr = mask.ptr<uchar>(r);
    auto* dr = m.ptr<cv::Vec3b>(y);
    for (int col = 0; col < mask.cols; ++col) {
      const int x = x0 + col;
      if (x < 0 || x >= m.cols || mr[col] == 0) {
        continue;
      }
      const int a = mr[col];
      for (int k = 0; k < 3; ++k) {
        dr[x][k] = static_cast<uchar>((dr[x][k] * (255 - a) + int(c[k]) * a + 127) / 255);
      }
    }
  }
}

// Text rotated 90 degrees counter-clockwise (reads bottom to top), centred on (cx, cy).
void PutTextVertical(cv::Mat& m, const std::string& s, double cx, double cy, const Font& f,
                     const cv::Scalar& c) {
  if (s.empty()) {
    return;
  }
  int base = 0;
  const cv::Size sz = cv::getTextSize(s, kFace, f.scale * kSs, f.thick, &base);
  const int pad = 2 * kSs;
  cv::Mat mask = cv::Mat::zeros(sz.height + 2 * pad, sz.width + 2 * pad, CV_8UC1);
  cv::putText(mask, s, cv::Point(pad, pad + sz.height), kFace, f.scale * kSs, cv::Scalar(255),
              f.thick, cv::LINE_AA);
  cv::Mat rot;
  cv::rotate(mask, rot, cv::ROTATE_90_COUNTERCLOCKWISE);
  BlendMask(m, rot, int(std::lround(cx * kSs)) - rot.cols / 2,
            int(std::lround(cy * kSs)) - rot.rows / 2, c);
}

// Axis-aligned 1x-pixel-exact filled rectangle (crisp frame, grid, ticks, bars).
void CrispRect(cv::Mat& m, int x, int y, int w, int h, const cv::Scalar& c) {
  if (w <= 0 || h <= 0) {
    return;
  }
  cv::rectangle(m, cv::Rect(x * kSs, y * kSs, w * kSs, h * kSs), c, cv::FILLED);
}

// ---------------------------------------------------------------------------------------------
// Scales and ticks.

struct Range {
  double lo, hi;
};

struct Scale {
  Range r;
  double p0, p1;  // pixel positions of r.lo and r.hi (relative to the plot area)
  double Px(double v) const { return p0 + (v - r.lo) / (r.hi - r.lo) * (p1 - p0); }
};

struct Ticks {
  std::vector<double> major;  // data units
  std::vector<std::string> labels;
};

// 1-2-5 step for about `target` intervals over span; mult/mag give the exact decomposition.
double NiceStep(double span, int target, double* mult, double* mag) {
  const double raw = span / std::max(1, target);
  const double e = std::floor(std::log10(raw));
  const double p = std::pow(10.0, e);
  const double n = raw / p;
  const double m = n < 1.5 ? 1 : n < 3 ? 2 : n < 7 ? 5 : 10;
  if (mult) {
    *mult = m;
  }
  if (mag) {
    *mag = p;
  }
  return m * p;
}

// Smallest number of decimals (<= 12) that represents step exactly enough.
int DecimalsFor(double step) {
  for (int d = 0; d <= 12; ++d) {
    const double s = step * std::pow(10.0, d);
    if (std::fabs(s - std::round(s)) <= 1e-6 * std::max(1.0, s)) {
      return d;
    }
  }
  return 12;
}

void StripZeros(std::string* s) {
  const size_t e = s->find_first_of("eE");
  std::string mant = e == std::string::npos ? *s : s->substr(0, e);
  const std::string exp = e == std::string::npos ? "" : s->substr(e);
  if (mant.find('.') != std::string::npos) {
    while (!mant.empty() && mant.back() == '0') {
      mant.pop_back();
    }
    if (!mant.empty() && mant.back() == '.') {
      mant.pop_back();
    }
  }
  if (mant == "-0") {
    mant = "0";
  }
  *s = mant + exp;
}

enum class Notation { kAuto, kSci };

std::string Format(double v, double step, Notation mode) {
  if (std::isnan(v)) {
    return "nan";
  }
  if (std::isinf(v)) {
    return v > 0 ? "inf" : "-inf";
  }
  step = std::fabs(step);
  if (!(step > 0) || !std::isfinite(step)) {
    step = v != 0 ? std::fabs(v) : 1;
  }
  const double av = std::fabs(v);
  if (av < step * 1e-6) {
    return "0";
  }
  char buf[64];
  const int ev = int(std::floor(std::log10(av)));
  const int es = int(std::floor(std::log10(step) + 1e-9));
  const int dm = DecimalsFor(step / std::pow(10.0, es));  // digits of the step's mantissa
  const int sci_digits = std::clamp(ev - es + dm, 0, 15);
  const bool sci = mode == Notation::kSci ||
                   (mode == Notation::kAuto && (av < 1e-4 || (av >= 1e6 && sci_digits <= 4)));
  if (sci) {
    std::snprintf(buf, sizeof(buf), "%.*e", sci_digits, v);
  } else {
    std::snprintf(buf, sizeof(buf), "%.*f", DecimalsFor(step), v);
  }
  std::string out = buf;
  StripZeros(&out);
  return out;
}

// Labels for one axis share a notation: if any needs scientific notation, all nonzero do.
std::vector<std::string> AxisLabels(const std::vector<double>& v, double step) {
  std::vector<std::string> out;
  bool sci = false;
  for (double x : v) {
    out.push_back(Format(x, step, Notation::kAuto));
    sci = sci || out.back().find('e') != std::string::npos;
  }
  if (sci) {
    for (size_t i = 0; i < v.size(); ++i) {
      out[i] = Format(v[i], step, Notation::kSci);
    }
  }
  return out;
}

Ticks LinearTicks(const Range& r, int target) {
  Ticks t;
  t.major = NiceTicks(r.lo, r.hi, target);
  const double step = t.major.size() >= 2 ? t.major[1] - t.major[0] : std::fabs(r.hi - r.lo);
  t.labels = AxisLabels(t.major, step);
  return t;
}

double MaxLabelWidth(const Ticks& t, const Font& f) {
  double w = 0;
  for (const auto& s : t.labels) {
    w = std::max(w, Measure(s, f).w);
  }
  return w;
}

// Range with a margin; a degenerate range is widened so that it still shows.
Range AutoRange(double lo, double hi, double margin) {
  if (hi - lo <= 1e-12 * std::max({1.0, std::fabs(lo), std::fabs(hi)})) {
    const double d = lo != 0 ? std::fabs(lo) * 0.1 : 1.0;
    return {lo - d, hi + d};
  }
  const double s = hi - lo;
  return {lo - margin * s, hi + margin * s};
}

// ---------------------------------------------------------------------------------------------
// Panel layout and frame.

struct PanelText {
  std::string title, xlabel, ylabel;
};

// Plot area (1x, canvas coordinates) inside the panel rectangle.
cv::Rect PlotArea(const cv::Rect& panel, const PanelText& txt, double ytick_w, bool xticks) {
  const double th = Measure("0", kTickFont).h;
  const double lh = Measure("Ag", kLabelFont).h;
  const double tt = Measure("Ag", kTitleFont).h;
  const double top = 12 + (txt.title.empty() ? 0 : tt + 12);
  const double bottom =
      6 + (xticks ? kTickLen + 6 + th : 0) + (txt.xlabel.empty() ? 0 : lh + 12) + 4;
  const double left =
      8 + (txt.ylabel.empty() ? 0 : lh + 12) + (ytick_w > 0 ? ytick_w + 6 + kTickLen : 0) + 4;
  const double right = 22;
  const int x = panel.x + int(std::ceil(left));
  const int y = panel.y + int(std::ceil(top));
  const int w = std::max(20, panel.width - int(std::ceil(left + right)));
  const int h = std::max(20, panel.height - int(std::ceil(top + bottom)));
  return {x, y, w, h};
}

int Column(const cv::Rect& area, double px) {
  return area.x + std::clamp(int(std::floor(px)), 0, area.width - 1);
}
int Row(const cv::Rect& area, double py) {
  return area.y + std::clamp(int(std::floor(py)), 0, area.height - 1);
}

void DrawGrid(cv::Mat& m, const cv::Rect& area, const Scale* xs, const Ticks* xt, const Scale& ys,
              const Ticks& yt) {
  if (xs && xt) {
    for (double v : xt->major) {
      CrispRect(m, Column(area, xs->Px(v)), area.y, 1, area.height, kGridColor);
    }
  }
  for (double v : yt.major) {
    CrispRect(m, area.x, Row(area, ys.Px(v)), area.width, 1, kGridColor);
  }
}

void DrawFrame(cv::Mat& m, const cv::Rect& a) {
  CrispRect(m, a.x - 1, a.y - 1, a.width + 2, 1, kFrameColor);
  CrispRect(m, a.x - 1, a.y + a.height, a.width + 2, 1, kFrameColor);
  CrispRect(m, a.x - 1, a.y - 1, 1, a.height + 2, kFrameColor);
  CrispRect(m, a.x + a.width, a.y - 1, 1, a.height + 2, kFrameColor);
}

void DrawYTicks(cv::Mat& m, const cv::Rect& a, const Scale& ys, const Ticks& yt) {
  const int tl = int(kTickLen);
  for (size_t i = 0; i < yt.major.size(); ++i) {
    const int row = Row(a, ys.Px(yt.major[i]));
    CrispRect(m, a.x - 1 - tl, row, tl, 1, kFrameColor);
    PutText(m, yt.labels[i], a.x - 1 - tl - 5, row + 0.5, kTickFont, kTextColor, 1.0, 0.5);
  }
}

void DrawXTicks(cv::Mat& m, const cv::Rect& a, const Scale& xs, const Ticks& xt) {
  const int tl = int(kTickLen);
  for (size_t i = 0; i < xt.major.size(); ++i) {
    const int col = Column(a, xs.Px(xt.major[i]));
    CrispRect(m, col, a.y + a.height + 1, 1, tl, kFrameColor);
    PutText(m, xt.labels[i], col + 0.5, a.y + a.height + 1 + tl + 6, kTickFont, kTextColor, 0.5,
            0.0);
  }
}

// Title above the area, x label under the tick labels, y label rotated on the left edge.
void DrawPanelText(cv::Mat& m, const cv::Rect& panel, const cv::Rect& a, const PanelText& txt,
                   bool xticks) {
  if (!txt.title.empty()) {
    PutText(m, txt.title, a.x + a.width / 2.0, panel.y + 12, kTitleFont, kTextColor, 0.5, 0.0);
  }
  if (!txt.xlabel.empty()) {
    const double th = Measure("0", kTickFont).h;
    const double y = a.y + a.height + 1 + (xticks ? kTickLen + 6 + th : 0) + 12;
    PutText(m, txt.xlabel, a.x + a.width / 2.0, y, kLabelFont, kTextColor, 0.5, 0.0);
  }
  if (!txt.ylabel.empty()) {
    const double lh = Measure("Ag", kLabelFont).h;
    PutTextVertical(m, txt.ylabel, panel.x + 8 + lh / 2 + 1, a.y + a.height / 2.0, kLabelFont,
                    kTextColor);
  }
}

void DrawNoData(cv::Mat& m, const cv::Rect& panel, const PanelText& txt) {
  const cv::Rect a = PlotArea(panel, txt, 0, false);
  DrawFrame(m, a);
  PutText(m, "no data", a.x + a.width / 2.0, a.y + a.height / 2.0, kLabelFont, kMutedText, 0.5,
          0.5);
  DrawPanelText(m, panel, a, txt, false);
}

// ---------------------------------------------------------------------------------------------
// Legend.

struct LegendEntry {
  std::string label;
  cv::Scalar color;
  bool line, marker, band;
  double line_width, marker_size;
};

struct LegendGeom {
  double w, h, row;
};

LegendGeom LegendSize(const std::vector<LegendEntry>& e) {
  double tw = 0, th = 0;
  for (const auto& x : e) {
    const TextBox b = Measure(x.label, kLegendFont);
    tw = std::max(tw, b.w);
    th = std::max(th, b.h + b.base);
  }
  const double row = std::max(16.0, th + 6);
  return {8 + 26 + 7 + tw + 9, 5 + row * e.size() + 5, row};
}

// Candidate corners (top-left of the box, area coordinates) in preference order.
std::array<cv::Point2d, 4> LegendCorners(const LegendGeom& g, double W, double H) {
  const double in = 8;
  return {{{W - in - g.w, in}, {in, in}, {W - in - g.w, H - in - g.h}, {in, H - in - g.h}}};
}

int LegendIndex(LegendPos p) {
  switch (p) {
    case LegendPos::kUpperRight:
      return 0;
    case LegendPos::kUpperLeft:
      return 1;
    case LegendPos::kLowerRight:
      return 2;
    case LegendPos::kLowerLeft:
      return 3;
    default:
      return -1;
  }
}

// Draws into the plot-area ROI. `cost(corner_rect)` scores how much data a corner would hide.
template <typename Cost>
void DrawLegend(cv::Mat& roi, const std::vector<LegendEntry>& entries, LegendPos pos, double W,
                double H, Cost cost) {
  if (entries.empty() || pos == LegendPos::kNone) {
    return;
  }
  const LegendGeom g = LegendSize(entries);
  const auto corners = LegendCorners(g, W, H);
  int best = LegendIndex(pos);
  if (best < 0) {
    double best_cost = kInf;
    for (int i = 0; i < 4; ++i) {
      const double c = cost(cv::Rect2d(corners[i].x, corners[i].y, g.w, g.h));
      if (c < best_cost) {
        best_cost = c;
        best = i;
      }
    }
  }
  const int x0 = int(std::lround(corners[best].x)), y0 = int(std::lround(corners[best].y));
  const int w = int(std::lround(g.w)), h = int(std::lround(g.h));
  CrispRect(roi, x0, y0, w, h, kLegendBorder);
  CrispRect(roi, x0 + 1, y0 + 1, w - 2, h - 2, kWhite);
  for (size_t i = 0; i < entries.size(); ++i) {
    const LegendEntry& e = entries[i];
    const double cy = y0 + 5 + g.row * (i + 0.5);
    const double sx0 = x0 + 8, sx1 = sx0 + 26;
    if (e.band) {
      cv::Mat patch = roi.clone();
      CrispRect(patch, int(sx0), int(std::lround(cy - 5)), 26, 10, e.color);
      cv::addWeighted(patch, 0.22, roi, 0.78, 0, roi);
    }
    if (e.line) {
      cv::line(roi, Fp(sx0, cy), Fp(sx1, cy), e.color, Thick(e.line_width), cv::LINE_AA, kShift);
    }
    if (e.marker) {
      cv::circle(roi, Fp((sx0 + sx1) / 2, cy), Fix(e.marker_size), e.color, cv::FILLED, cv::LINE_AA,
                 kShift);
    }
    PutText(roi, e.label, sx1 + 7, cy + 0.5, kLegendFont, kTextColor, 0.0, 0.5);
  }
}

// ---------------------------------------------------------------------------------------------
// Series drawing (in plot-area ROI coordinates: x in [0, W], y in [0, H]).

// Liang-Barsky clip of segment a-b to [x0,x1]x[y0,y1]; reports whether each end moved.
bool ClipSegment(cv::Point2d* a, cv::Point2d* b, double x0, double y0, double x1, double y1,
                 bool* moved_a, bool* moved_b) {
  const double dx = b->x - a->x, dy = b->y - a->y;
  double t0 = 0, t1 = 1;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {a->x - x0, x1 - a->x, a->y - y0, y1 - a->y};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0) {
      if (q[i] < 0) {
        return false;
      }
      continue;
    }
    const double t = q[i] / p[i];
    if (p[i] < 0) {
      if (t > t1) {
        return false;
      }
      t0 = std::max(t0, t);
    } else {
      if (t < t0) {
        return false;
      }
      t1 = std::min(t1, t);
    }
  }
  const cv::Point2d a0 = *a;
  *moved_a = t0 > 0;
  *moved_b = t1 < 1;
  if (*moved_b) {
    *b = {a0.x + t1 * dx, a0.y + t1 * dy};
  }
  if (*moved_a) {
    *a = {a0.x + t0 * dx, a0.y + t0 * dy};
  }
  return true;
}

// Appends the visible parts of a polyline run (pixel coordinates) as fixed-point polylines.
void ClipRun(const std::vector<cv::Point2d>& run, double W, double H,
             std::vector<std::vector<cv::Point>>* out) {
  const double m = 8;
  std::vector<cv::Point> cur;
  auto flush = [&] {
    if (cur.size() >= 2) {
      out->push_back(std::move(cur));
    }
    cur.clear();
  };
  for (size_t i = 1; i < run.size(); ++i) {
    cv::Point2d a = run[i - 1], b = run[i];
    bool ma = false, mb = false;
    if (!ClipSegment(&a, &b, -m, -m, W + m, H + m, &ma, &mb)) {
      flush();
      continue;
    }
    const cv::Point pb = Fp(b.x, b.y);
    if (cur.empty() || ma) {
      flush();
      cur.push_back(Fp(a.x, a.y));
    }
    if (cur.back() != pb) {
      cur.push_back(pb);
    }
    if (mb) {
      flush();
    }
  }
  flush();
}

struct Prepared {
  const Series* s;
  cv::Scalar color;
};

void DrawBand(cv::Mat& roi, const Prepared& p, const Scale& xs, const Scale& ys, double W,
              double H) {
  const Series& s = *p.s;
  if (s.band_lo.empty()) {
    return;
  }
  const double m = 20;
  std::vector<std::vector<cv::Point>> polys;
  std::vector<cv::Point2d> hi, lo;
  auto flush = [&] {
    if (hi.size() >= 2) {
      std::vector<cv::Point> poly;
      poly.reserve(hi.size() * 2);
      for (const auto& q : hi) {
        poly.push_back(Fp(q.x, q.y));
      }
      for (auto it = lo.rbegin(); it != lo.rend(); ++it) {
        poly.push_back(Fp(it->x, it->y));
      }
      polys.push_back(std::move(poly));
    }
    hi.clear();
    lo.clear();
  };
  for (size_t i = 0; i < s.x.size(); ++i) {
    const double px = xs.Px(s.x[i]);
    const double ph = ys.Px(s.band_hi[i]);
    const double pl = ys.Px(s.band_lo[i]);
    if (!std::isfinite(px) || !std::isfinite(ph) || !std::isfinite(pl)) {
      flush();
      continue;
    }
    auto cl = [&](double v, double lim) { return std::clamp(v, -m, lim + m); };
    hi.emplace_back(cl(px, W), cl(ph, H));
    lo.emplace_back(cl(px, W), cl(pl, H));
  }
  flush();
  if (polys.empty()) {
    return;
  }
  cv::Mat overlay = roi.clone();
  cv::fillPoly(overlay, polys, p.color, cv::LINE_AA, kShift);
  cv::addWeighted(overlay, 0.22, roi, 0.78, 0, roi);
}

void DrawSeries(cv::Mat& roi, const Prepared& p, const Scale& xs, const Scale& ys, double W,
                double H) {
  const Series& s = *p.s;
  const bool lines = s.style != Style::kPoints;
  const bool markers = s.style == Style::kPoints || s.style == Style::kLinePoints;
  std::vector<std::vector<cv::Point>> polys;
  std::vector<cv::Point2d> run, dots, marks;
  auto flush = [&] {
    if (lines && run.size() == 1 && !markers) {
      dots.push_back(run[0]);
    }
    if (lines && run.size() >= 2) {
      ClipRun(run, W, H, &polys);
    }
    run.clear();
  };
  const double r = std::max(0.5, s.marker_size);
  for (size_t i = 0; i < s.x.size(); ++i) {
    const double px = xs.Px(s.x[i]), py = ys.Px(s.y[i]);
    if (!std::isfinite(px) || !std::isfinite(py)) {
      flush();
      continue;
    }
    run.emplace_back(px, py);
    if (markers && px >= -r && px <= W + r && py >= -r && py <= H + r) {
      marks.emplace_back(px, py);
    }
  }
  flush();
  const int th = Thick(s.line_width);
  if (!polys.empty()) {
    cv::polylines(roi, polys, false, p.color, th, cv::LINE_AA, kShift);
  }
  for (const auto& d : dots) {
    cv::circle(roi, Fp(d.x, d.y), Fix(std::max(1.0, s.line_width)), p.color, cv::FILLED,
               cv::LINE_AA, kShift);
  }
  for (const auto& d : marks) {
    cv::circle(roi, Fp(d.x, d.y), Fix(r), p.color, cv::FILLED, cv::LINE_AA, kShift);
  }
}

// ---------------------------------------------------------------------------------------------
// Validation.

[[noreturn]] void Fail(const std::string& what) {
  throw std::runtime_error("civnav::plot: " + what);
}

std::string Quote(const std::string& s) { return "'" + s + "'"; }

void CheckLimits(const std::optional<std::pair<double, double>>& lim, const char* name,
                 const std::string& where) {
  if (!lim) {
    return;
  }
  const auto [lo, hi] = *lim;
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(lo < hi)) {
    Fail(where + ": " + name + " must be finite with lo < hi");
  }
}

void Validate(const Axes& ax, size_t index) {
  const std::string where =
      "panel " + std::to_string(index) + (ax.title.empty() ? "" : " " + Quote(ax.title));
  for (size_t i = 0; i < ax.series.size(); ++i) {
    const Series& s = ax.series[i];
    const std::string sw =
        where + ", series " + std::to_string(i) + (s.label.empty() ? "" : " " + Quote(s.label));
    if (s.x.size() != s.y.size()) {
      Fail(sw + ": x has " + std::to_string(s.x.size()) + " values but y has " +
           std::to_string(s.y.size()));
    }
    if (s.band_lo.size() != s.band_hi.size() ||
        (!s.band_lo.empty() && s.band_lo.size() != s.x.size())) {
      Fail(sw + ": band_lo/band_hi must both be empty or have as many values as x (" +
           std::to_string(s.x.size()) + "), got " + std::to_string(s.band_lo.size()) + "/" +
           std::to_string(s.band_hi.size()));
    }
    if (!std::isfinite(s.line_width) || s.line_width <= 0 || s.line_width > 50) {
      Fail(sw + ": line_width must be in (0, 50]");
    }
    if (!std::isfinite(s.marker_size) || s.marker_size <= 0 || s.marker_size > 50) {
      Fail(sw + ": marker_size must be in (0, 50]");
    }
  }
  CheckLimits(ax.xlim, "xlim", where);
  CheckLimits(ax.ylim, "ylim", where);
}

void CheckCanvas(long w, long h, const std::string& what) {
  if (w < 120 || h < 80 || w > 16000 || h > 16000 || w * h > 16'000'000L) {
    Fail(what + ": image size " + std::to_string(w) + "x" + std::to_string(h) +
         " out of range (at least 120x80, at most 16000 per side and 16 Mpixel)");
  }
}

// ---------------------------------------------------------------------------------------------
// Axes panel.

void DrawAxes(cv::Mat& m, const cv::Rect& panel, const Axes& ax) {
  const PanelText txt{Ascii(ax.title), Ascii(ax.xlabel), Ascii(ax.ylabel)};
  auto yok = [](double v) { return std::isfinite(v); };

  // Data extent: x over all valid points (or xlim), y over valid points inside the x range.
  double xmin = kInf, xmax = -kInf;
  bool has = false;
  for (const auto& s : ax.series) {
    const bool band = !s.band_lo.empty();
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i])) {
        continue;
      }
      if (yok(s.y[i]) || (band && (yok(s.band_lo[i]) || yok(s.band_hi[i])))) {
        xmin = std::min(xmin, s.x[i]);
        xmax = std::max(xmax, s.x[i]);
        has = true;
      }
    }
  }
  const double xa = ax.xlim ? ax.xlim->first : xmin, xb = ax.xlim ? ax.xlim->second : xmax;
  double ymin = kInf, ymax = -kInf;
  for (const auto& s : ax.series) {
    const bool band = !s.band_lo.empty();
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || s.x[i] < xa || s.x[i] > xb) {
        continue;
      }
      for (double v : {s.y[i], band ? s.band_lo[i] : kNaN, band ? s.band_hi[i] : kNaN}) {
        if (!yok(v)) {
          continue;
        }
        ymin = std::min(ymin, v);
        ymax = std::max(ymax, v);
      }
    }
  }
  if (!has) {
    DrawNoData(m, panel, txt);
    return;
  }
  if (!(ymin <= ymax)) {  // points exist but none inside xlim
    ymin = 1;
    ymax = 1;
  }
  const Range bx = ax.xlim ? Range{ax.xlim->first, ax.xlim->second} : AutoRange(xmin, xmax, 0.03);
  const Range by = ax.ylim ? Range{ax.ylim->first, ax.ylim->second} : AutoRange(ymin, ymax, 0.06);

  // Layout: the y tick labels set the left margin; an equal aspect ratio then changes the
  // ranges and hence the labels, so iterate until the labels fit.
  const bool equal = ax.equal_aspect;
  Range xr = bx, yr = by;
  Ticks yt;
  cv::Rect area;
  double ytw = 0;
  for (int iter = 0; iter < 4; ++iter) {
    area = PlotArea(panel, txt, std::max(ytw, 1.0), true);
    xr = bx;
    yr = by;
    if (equal) {
      const double sx = area.width / (xr.hi - xr.lo), sy = area.height / (yr.hi - yr.lo);
      if (sx > sy) {
        const double c = (xr.lo + xr.hi) / 2, h = area.width / sy / 2;
        xr = {c - h, c + h};
      } else {
        const double c = (yr.lo + yr.hi) / 2, h = area.height / sx / 2;
        yr = {c - h, c + h};
      }
    }
    yt = LinearTicks(yr, std::clamp(area.height / 55, 2, 8));
    const double w = MaxLabelWidth(yt, kTickFont);
    if (w <= ytw) {
      break;
    }
    ytw = w;
  }
  const double W = area.width, H = area.height;
  Ticks xt;
  for (int target = std::clamp(area.width / 100, 2, 10); target >= 1; --target) {
    xt = LinearTicks(xr, target);
    if (xt.major.size() < 2) {
      break;
    }
    const double spacing = (xt.major[1] - xt.major[0]) / (xr.hi - xr.lo) * W;
    if (MaxLabelWidth(xt, kTickFont) + 14 <= spacing) {
      break;
    }
  }
  const Scale xs{xr, 0, W};
  const Scale ys{yr, H, 0};

  cv::Mat roi = m(cv::Rect(area.x * kSs, area.y * kSs, area.width * kSs, area.height * kSs));
  DrawGrid(m, area, &xs, &xt, ys, yt);

  std::vector<Prepared> prep;
  int next = 0;
  for (const auto& s : ax.series) {
    prep.push_back({&s, Bgr(PaletteColor(s.color >= 0 ? s.color : next++))});
  }
  for (const auto& p : prep) {
    DrawBand(roi, p, xs, ys, W, H);
  }
  for (const auto& p : prep) {
    DrawSeries(roi, p, xs, ys, W, H);
  }

  std::vector<LegendEntry> entries;
  for (const auto& p : prep) {
    const Series& s = *p.s;
    if (s.label.empty()) {
      continue;
    }
    entries.push_back({Ascii(s.label), p.color, s.style != Style::kPoints,
                       s.style == Style::kPoints || s.style == Style::kLinePoints,
                       !s.band_lo.empty(), s.line_width, s.marker_size});
  }
  DrawLegend(roi, entries, ax.legend, W, H, [&](const cv::Rect2d& r) {
    double n = 0;
    for (const auto& s : ax.series) {
      for (size_t i = 0; i < s.x.size(); ++i) {
        const double px = xs.Px(s.x[i]), py = ys.Px(s.y[i]);
        if (px >= r.x && px <= r.x + r.width && py >= r.y && py <= r.y + r.height) {
          n += 1;
        }
      }
    }
    return n;
  });

  DrawFrame(m, area);
  DrawYTicks(m, area, ys, yt);
  DrawXTicks(m, area, xs, xt);
  DrawPanelText(m, panel, area, txt, true);
}

// ---------------------------------------------------------------------------------------------
// Output.

void WritePng(const cv::Mat& big, const std::string& path) {
  if (path.empty()) {
    Fail("cannot write '': empty path");
  }
  cv::Mat out;
  cv::resize(big, out, cv::Size(big.cols / kSs, big.rows / kSs), 0, 0, cv::INTER_AREA);
  std::vector<uchar> buf;
  if (!cv::imencode(".png", out, buf, {cv::IMWRITE_PNG_COMPRESSION, 6})) {
    Fail("PNG encoding failed for '" + path + "'");
  }
  errno = 0;
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) {
    Fail("cannot write '" + path + "': " + (errno ? std::strerror(errno) : "cannot open"));
  }
  f.write(reinterpret_cast<const char*>(buf.data()), std::streamsize(buf.size()));
  f.close();
  if (!f) {
    Fail("cannot write '" + path + "': write failed");
  }
}

cv::Mat NewCanvas(int w, int h) { return cv::Mat(h * kSs, w * kSs, CV_8UC3, kWhite); }

}  // namespace

int PaletteSize() { return int(kPalette.size()); }

Rgb PaletteColor(int index) {
  const int n = PaletteSize();
  return kPalette[size_t(((index % n) + n) % n)];
}

std::vector<double> NiceTicks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) {
    return {};
  }
  if (lo > hi) {
    std::swap(lo, hi);
  }
  const double span = hi - lo;
  if (!std::isfinite(span)) {
    return {};
  }
  if (span <= 1e-12 * std::max(std::fabs(lo), std::fabs(hi)) || span == 0) {
    return {lo};
  }
  double mult = 1, mag = 1;
  const double step = NiceStep(span, target, &mult, &mag);
  const double k0 = std::ceil(lo / step - 1e-9), k1 = std::floor(hi / step + 1e-9);
  std::vector<double> out;
  // Value k*mult*mag computed so that it is the closest double to the decimal (0.6, not
  // 0.6000000000000001): divide by an exact power of ten when the magnitude is below one.
  const double inv = mag < 1 ? std::round(1 / mag) : 0;
  const long n = long(std::min(1000.0, k1 - k0 + 1));
  for (long i = 0; i < n; ++i) {
    const double k = k0 + double(i);
    double v = inv > 0 && inv < 1e22 ? (k * mult) / inv : k * mult * mag;
    if (std::fabs(v) < step * 1e-9) {
      v = 0;
    }
    out.push_back(v);
  }
  return out;
}

std::string FormatTick(double v, double step) { return Format(v, step, Notation::kAuto); }

void SavePng(const Figure& fig, const std::string& path) {
  if (fig.columns < 1) {
    Fail("figure for '" + path + "': columns must be >= 1");
  }
  for (size_t i = 0; i < fig.panels.size(); ++i) {
    Validate(fig.panels[i], i);
  }
  const int n = std::max<int>(1, int(fig.panels.size()));
  const int cols = std::min(fig.columns, n);
  const int rows = (n + cols - 1) / cols;
  const std::string title = Ascii(fig.title);
  const int title_h = title.empty() ? 0 : int(std::ceil(Measure("Ag", kFigTitleFont).h + 22));
  const long w = long(cols) * fig.panel_width, h = long(rows) * fig.panel_height + title_h;
  if (fig.panel_width < 120 || fig.panel_height < 80) {
    Fail("figure for '" + path + "': panel size must be at least 120x80");
  }
  CheckCanvas(w, h, "figure for '" + path + "'");
  cv::Mat m = NewCanvas(int(w), int(h));
  if (fig.panels.empty()) {
    DrawNoData(m, cv::Rect(0, title_h, fig.panel_width, fig.panel_height), {});
  }
  for (size_t i = 0; i < fig.panels.size(); ++i) {
    const int r = int(i) / cols, c = int(i) % cols;
    DrawAxes(m,
             cv::Rect(c * fig.panel_width, title_h + r * fig.panel_height, fig.panel_width,
                      fig.panel_height),
             fig.panels[i]);
  }
  if (!title.empty()) {
    PutText(m, title, w / 2.0, 12, kFigTitleFont, kTextColor, 0.5, 0.0);
  }
  WritePng(m, path);
}

void SavePng(const Axes& axes, const std::string& path) {
  Figure f;
  f.panels.push_back(axes);
  SavePng(f, path);
}

void SaveImagePng(const ImageOverlay& o, const std::string& path) {
  if (o.data == nullptr || o.width <= 0 || o.height <= 0 || (o.channels != 1 && o.channels != 3) ||
      o.stride < o.width * o.channels) {
    Fail("image for '" + path + "': invalid image (size, channels or stride)");
  }
  if (o.width > 16000 || o.height > 16000 || long(o.width) * o.height > 16'000'000L) {
    Fail("image for '" + path + "': image size " + std::to_string(o.width) + "x" +
         std::to_string(o.height) + " out of range (at most 16000 per side and 16 Mpixel)");
  }
  const cv::Mat src(o.height, o.width, o.channels == 1 ? CV_8UC1 : CV_8UC3,
                    const_cast<unsigned char*>(o.data), static_cast<size_t>(o.stride));
  cv::Mat colour;
  if (o.channels == 1)
    cv::cvtColor(src, colour, cv::COLOR_GRAY2BGR);
  else
    colour = src;
  // WritePng reduces by kSs (area): enlarge by pixel replication so that the image comes back
  // unchanged, and draw each point as one whole output pixel.
  cv::Mat m;
  cv::resize(colour, m, cv::Size(o.width * kSs, o.height * kSs), 0, 0, cv::INTER_NEAREST);
  const Rgb c = PaletteColor(o.color);
  const cv::Scalar bgr(c.b, c.g, c.r);
  for (const auto& p : o.points) {
    if (!std::isfinite(p.first) || !std::isfinite(p.second)) continue;
    const long x = std::lround(p.first), y = std::lround(p.second);
    if (x < 0 || y < 0 || x >= o.width || y >= o.height) continue;
    cv::rectangle(m, cv::Rect(int(x) * kSs, int(y) * kSs, kSs, kSs), bgr, cv::FILLED);
  }
  const std::string title = Ascii(o.title);
  if (!title.empty()) PutText(m, title, 6, 6, kTickFont, bgr, 0.0, 0.0);
  WritePng(m, path);
}

}  // namespace civnav::plot
