#include "civnav/structured_light/detect.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

namespace civnav::structured_light {
namespace {

template <typename... T>
bool Fail(std::string* error, const T&... parts) {
  if (error) {
    std::ostringstream m;
    (m << ... << parts);
    *error = m.str();
  }
  return false;
}

struct Region {
  int begin = 0, end = 0;  // rows [begin, end)
  int peak = 0;
  double peak_value = 0, background = 0, width = 0, centre = 0;
  bool saturated = false;
};

// Least-squares parabola y = c0 + c1 x + c2 x^2 through (x_i, y_i); the vertex offset, or
// nullopt when the fit opens upwards or is degenerate.
std::optional<double> ParabolaVertex(const double* x, const double* y, int n) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d f(1, x[i], x[i] * x[i]);
    A += f * f.transpose();
    b += f * y[i];
  }
  if (!(std::abs(A.determinant()) > 1e-9)) return std::nullopt;
  const Eigen::Vector3d c = A.ldlt().solve(b);
  if (!(c[2] < 0)) return std::nullopt;
  const double v = -c[1] / (2 * c[2]);
  if (!std::isfinite(v)) return std::nullopt;
  return v;
}

// 32 bytes in a vector register (GCC's and Clang's vector extension: SSE2 or AVX2/AVX-512 as
// the target has them).
typedef uint8_t V32 __attribute__((vector_size(32)));

constexpr double kInf = std::numeric_limits<double>::infinity();

// One image column read in place: I[v] is the value of row v (as a float, exact for 8 bits), and
// Sum(a, b) = I[a] + ... + I[b - 1] (an integer: exact).
struct Column {
  const uint8_t* p;
  size_t stride;
  float operator[](int v) const { return p[static_cast<size_t>(v) * stride]; }
  int Sum(int a, int b) const {
    int sum = 0;
    for (const uint8_t* q = p + static_cast<size_t>(a) * stride; a < b; ++a, q += stride) sum += *q;
    return sum;
  }
};

// The centroid of I above max(threshold, the line through I[a - 1] and I[b + 1]) over the rows
// [a, b] (Measure's centre; `peak` when nothing is above).
double Centroid(const Column& I, int n, int a, int b, int peak, double threshold) {
  double sw = 0, swv = 0;
  const double ea = a > 0 ? I[a - 1] : threshold, eb = b < n - 1 ? I[b + 1] : threshold;
  if (ea <= threshold && eb <= threshold) {
    // The line stays at or below max(ea, eb) (in floating point too): the threshold rules.
    for (int v = a; v <= b; ++v) {
      const double w = I[v] - threshold;
      if (w <= 0) continue;
      sw += w;
      swv += w * v;
    }
  } else {
    for (int v = a; v <= b; ++v) {
      const double line = ea + (eb - ea) * (v - a + 1) / double(b - a + 2);
      const double w = I[v] - std::max<double>(threshold, line);
      if (w <= 0) continue;
      sw += w;
      swv += w * v;
    }
  }
  return sw > 0 ? swv / sw : peak;
}

// Region statistics on one column `I` of `n` rows (see the header for the definitions).
Region Measure(const Column& I, int n, int begin, int end, int peak, const DetectorSettings& s) {
  Region r;
  r.begin = begin;
  r.end = end;
  r.peak = peak;
  r.peak_value = I[peak];
  // The centroid's window for the expected width, computed first: it does not wait for the
  // background and the width, and it is the window in most regions (a narrow region clips it).
  const int h0 = static_cast<int>(std::ceil(s.expected_width_px));
  const int a0 = std::max(begin, peak - h0), b0 = std::min(end - 1, peak + h0);
  const double centre0 = Centroid(I, n, a0, b0, peak, s.threshold);
  // Background: the lower of the mean levels just above and just below the region (one side may
  // hold a neighbouring lobe).
  const int m = static_cast<int>(std::ceil(s.background_margin_px));
  const int gap = static_cast<int>(std::ceil(0.5 * s.expected_width_px));
  double bg = r.peak_value;
  for (const auto& [a, b] :
       {std::pair<int, int>{std::max(0, begin - gap - m), std::max(0, begin - gap)},
        std::pair<int, int>{std::min(n, end + gap), std::min(n, end + gap + m)}}) {
    if (b <= a) continue;
    const double sum = static_cast<double>(I.Sum(a, b));  // an integer: exact
    bg = std::min(bg, sum / (b - a));
  }
  r.background = bg;
  // Full width at half height inside the region, edges interpolated.
  const double half = r.background + 0.5 * (r.peak_value - r.background);
  int lo = peak, hi = peak;
  while (lo > begin && I[lo - 1] >= half) --lo;
  while (hi < end - 1 && I[hi + 1] >= half) ++hi;
  double left = lo - 0.5, right = hi + 0.5;
  if (lo > 0 && I[lo] > I[lo - 1] && I[lo - 1] < half)
    left = lo - (I[lo] - half) / (I[lo] - I[lo - 1]);
  if (hi < n - 1 && I[hi] > I[hi + 1] && I[hi + 1] < half)
    right = hi + (I[hi] - half) / (I[hi] - I[hi + 1]);
  r.width = right - left;
  // Saturated plateau around the peak.
  if (r.peak_value >= s.saturation_level) {
    r.saturated = true;
    int s0 = peak, s1 = peak;
    while (s0 > begin && I[s0 - 1] >= s.saturation_level) --s0;
    while (s1 < end - 1 && I[s1 + 1] >= s.saturation_level) ++s1;
    if (s1 > s0) {
      r.centre = 0.5 * (s0 + s1);
      return r;
    }
  }
  if (s.centre != DetectorSettings::Centre::kCentroid && !r.saturated) {
    // The rows at or above half height (at least the peak and its neighbours).
    const int a = std::max(0, std::min(lo, peak - 1)), b = std::min(n - 1, std::max(hi, peak + 1));
    double x[64], y[64];
    int k = 0;
    for (int v = a; v <= b && k < 64; ++v) {
      const double val = I[v] - r.background;
      if (s.centre == DetectorSettings::Centre::kGaussian && !(val > 0)) continue;
      x[k] = v - peak;
      y[k] = s.centre == DetectorSettings::Centre::kGaussian ? std::log(val) : I[v];
      ++k;
    }
    if (k >= 3)
      if (const auto off = ParabolaVertex(x, y, k); off && std::abs(*off) <= 0.5 * (b - a) + 0.5) {
        r.centre = peak + *off;
        return r;
      }
  }
  // Centroid of I above max(threshold, the line through the values just outside the window) over
  // the window peak +- max(expected, measured width) within the region: a neighbouring lobe's
  // pedestal (a wide reflection close by) tilts that line instead of pulling the centre.
  const int h = static_cast<int>(std::ceil(std::max(s.expected_width_px, r.width)));
  const int a = std::max(begin, peak - h), b = std::min(end - 1, peak + h);
  r.centre = a == a0 && b == b0 ? centre0 : Centroid(I, n, a, b, peak, s.threshold);
  return r;
}

// Splits the run [a, b) of rows above the threshold into lobes: from its highest row not yet
// taken, outwards while the value does not rise more than valley_depth * (I_p - threshold) above
// the lowest value met on that side; repeated on the rows left.
// Only the lobes whose centre lies in [gate_lo, gate_hi] go to `out`, in order.
void Lobes(const Column& I, int n, int a, int b, const DetectorSettings& s, double gate_lo,
           double gate_hi, std::vector<Region>* out, std::vector<uint8_t>* taken) {
  auto keep = [&](const Region& r) {
    if (r.centre >= gate_lo && r.centre <= gate_hi) out->push_back(r);
  };
  {
    // The first lobe: nothing is taken yet. Most runs are one lobe: then no bookkeeping.
    int p = a;
    for (int v = a + 1; v < b; ++v)
      if (I[v] > I[p]) p = v;
    const float tol = static_cast<float>(s.valley_depth * (I[p] - s.threshold));
    int lo = p, hi = p;
    float m = I[p];
    while (lo > a && I[lo - 1] <= m + tol) m = std::min(m, I[--lo]);
    m = I[p];
    while (hi < b - 1 && I[hi + 1] <= m + tol) m = std::min(m, I[++hi]);
    keep(Measure(I, n, lo, hi + 1, p, s));
    if (lo == a && hi == b - 1) return;
    std::fill(taken->begin() + a, taken->begin() + b, 0);
    std::fill(taken->begin() + lo, taken->begin() + hi + 1, 1);
  }
  for (;;) {
    int p = -1;
    for (int v = a; v < b; ++v)
      if (!(*taken)[v] && (p < 0 || I[v] > I[p])) p = v;
    if (p < 0) return;
    const float tol = static_cast<float>(s.valley_depth * (I[p] - s.threshold));
    int lo = p, hi = p;
    float m = I[p];
    while (lo > a && !(*taken)[lo - 1] && I[lo - 1] <= m + tol) m = std::min(m, I[--lo]);
    m = I[p];
    while (hi < b - 1 && !(*taken)[hi + 1] && I[hi + 1] <= m + tol) m = std::min(m, I[++hi]);
    std::fill(taken->begin() + lo, taken->begin() + hi + 1, 1);
    keep(Measure(I, n, lo, hi + 1, p, s));
  }
}

double Score(const Region& r, double column_max, const DetectorSettings& s,
             const std::optional<double>& ref) {
  const double range = column_max - s.threshold;
  double score = range > 0 ? std::min(1.0, (r.peak_value - s.threshold) / range) : 1.0;
  score -=
      s.width_weight * std::min(1.0, std::abs(r.width - s.expected_width_px) / s.expected_width_px);
  if (ref)
    score -= s.continuity_weight * std::min(1.0, std::abs(r.centre - *ref) / s.continuity_px);
  return score;
}

}  // namespace

bool ImageView::IsValid(std::string* error) const {
  if (!data) return Fail(error, "image has no data");
  if (width <= 0 || height <= 0) return Fail(error, "image size ", width, " x ", height);
  if (stride < width * channels())
    return Fail(error, "image stride ", stride, " < width ", width, " x ", channels(),
                " bytes per pixel");
  return true;
}

std::optional<LaserColour> LaserColour::Parse(const std::string& name, std::string* error) {
  auto channel = [](const std::string& c) -> std::optional<Eigen::Vector3d> {
    if (c == "red") return Eigen::Vector3d(1, 0, 0);
    if (c == "green") return Eigen::Vector3d(0, 1, 0);
    if (c == "blue") return Eigen::Vector3d(0, 0, 1);
    return std::nullopt;
  };
  if (name == "grey" || name == "gray") return LaserColour{};
  Eigen::Vector3d w;
  const size_t dash = name.find('-');
  if (dash == std::string::npos) {
    const auto c = channel(name);
    if (!c) {
      Fail(error, "laser colour \"", name,
           "\" is not grey, red, green, blue or a difference such as red-green");
      return std::nullopt;
    }
    w = *c;
  } else {
    const auto a = channel(name.substr(0, dash)), b = channel(name.substr(dash + 1));
    if (!a || !b || *a == *b) {
      Fail(error, "laser colour \"", name,
           "\" is not a difference of two different channels such as red-green");
      return std::nullopt;
    }
    w = *a - *b;
  }
  return LaserColour{w.x(), w.y(), w.z()};
}

IntensityImage ToIntensity(const ImageView& im, const LaserColour& c) {
  IntensityImage out;
  ToIntensity(im, c, &out);
  return out;
}

namespace {

// One row of a colour image to intensity; R, G, B at byte offsets kR, 1, kB of each pixel.
template <int kR, int kB>
inline void ColourRow(const uint8_t* __restrict row, int width, int wr, int wg, int wb,
                      uint8_t* __restrict o) {
  for (int u = 0; u < width; ++u) {
    const uint8_t* p = row + 3 * u;
    const int x = (wr * p[kR] + wg * p[1] + wb * p[kB] + 128) >> 8;
    o[u] = static_cast<uint8_t>(std::clamp(x, 0, 255));
  }
}

// The compiler vectorises the three-byte pixels with AVX2's shuffles, not with the baseline
// x86-64 instructions: an AVX2 clone is chosen at load time where the CPU has it.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define CIVNAV_SL_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define CIVNAV_SL_CLONES
#endif
CIVNAV_SL_CLONES void RgbRow(const uint8_t* row, int width, int wr, int wg, int wb, uint8_t* o) {
  ColourRow<0, 2>(row, width, wr, wg, wb, o);
}
CIVNAV_SL_CLONES void BgrRow(const uint8_t* row, int width, int wr, int wg, int wb, uint8_t* o) {
  ColourRow<2, 0>(row, width, wr, wg, wb, o);
}

}  // namespace

void ToIntensity(const ImageView& im, const LaserColour& c, IntensityImage* out) {
  std::string error;
  if (!im.IsValid(&error)) throw std::invalid_argument("structured_light::ToIntensity: " + error);
  out->width = im.width;
  out->height = im.height;
  out->data.resize(static_cast<size_t>(im.width) * im.height);
  // Weights in 1/256 units: integer arithmetic, exact for 0/1/-1 weights.
  const int wr = static_cast<int>(std::lround(c.r * 256)),
            wg = static_cast<int>(std::lround(c.g * 256)),
            wb = static_cast<int>(std::lround(c.b * 256));
  const bool rgb = im.format == ImageView::Format::kRgb8;
  for (int v = 0; v < im.height; ++v) {
    const uint8_t* row = im.data + static_cast<size_t>(v) * im.stride;
    uint8_t* o = out->data.data() + static_cast<size_t>(v) * im.width;
    if (im.format == ImageView::Format::kGray8)
      std::copy(row, row + im.width, o);
    else if (rgb)
      RgbRow(row, im.width, wr, wg, wb, o);
    else
      BgrRow(row, im.width, wr, wg, wb, o);
  }
}

bool DetectorSettings::IsValid(std::string* error) const {
  auto bad = [&](const char* key, double v, const char* want) {
    return Fail(error, "detector ", key, " = ", v, ", must be ", want);
  };
  if (!(threshold >= 0 && threshold < 255)) return bad("threshold", threshold, "in [0, 255)");
  if (!(expected_width_px > 0 && std::isfinite(expected_width_px)))
    return bad("expected_width_px", expected_width_px, "> 0");
  if (!(width_weight >= 0 && std::isfinite(width_weight)))
    return bad("width_weight", width_weight, ">= 0");
  if (!(continuity_px > 0 && std::isfinite(continuity_px)))
    return bad("continuity_px", continuity_px, "> 0");
  if (!(continuity_weight >= 0 && std::isfinite(continuity_weight)))
    return bad("continuity_weight", continuity_weight, ">= 0");
  if (continuity_columns < 0) return bad("continuity_columns", continuity_columns, ">= 0");
  if (!(background_margin_px >= 1 && background_margin_px <= 1000))
    return bad("background_margin_px", background_margin_px, "in [1, 1000]");
  if (!(saturation_level > threshold && saturation_level <= 255))
    return bad("saturation_level", saturation_level, "in (threshold, 255]");
  if (!(valley_depth > 0 && valley_depth <= 1))
    return bad("valley_depth", valley_depth, "in (0, 1]");
  if (max_regions < 1) return bad("max_regions", max_regions, ">= 1");
  if (!(break_cost >= 0 && std::isfinite(break_cost))) return bad("break_cost", break_cost, ">= 0");
  if (!std::isfinite(gap_score)) return bad("gap_score", gap_score, "finite");
  if (!std::isfinite(colour.r) || !std::isfinite(colour.g) || !std::isfinite(colour.b))
    return Fail(error, "detector colour weights must be finite");
  return true;
}

struct StripeDetector::Scratch {
  std::vector<uint8_t> in_run, taken;
  std::vector<int> start, first_run, next, first_candidate, pred, null_pred;
  struct Run {
    int u, begin, end;
  };
  std::vector<Run> runs, by_column;
  std::vector<Region> candidates;
  std::vector<double> column_max, peaks, unary, value, null_value, first, near, base;
  IntensityImage intensity;
};

StripeDetector::StripeDetector(const DetectorSettings& settings)
    : settings_(settings), scratch_(std::make_unique<Scratch>()) {
  std::string error;
  if (!settings_.IsValid(&error))
    throw std::invalid_argument("structured_light::StripeDetector: " + error);
}
StripeDetector::~StripeDetector() = default;
StripeDetector::StripeDetector(StripeDetector&&) noexcept = default;
StripeDetector& StripeDetector::operator=(StripeDetector&&) noexcept = default;

Detection DetectStripe(const IntensityImage& im, const DetectorSettings& s, const RowGate* gate) {
  std::string error;
  if (!s.IsValid(&error)) throw std::invalid_argument("structured_light::DetectStripe: " + error);
  StripeDetector detector(s);
  Detection d;
  detector.Detect(im.data.data(), im.width, im.height, static_cast<size_t>(im.width), gate, &d);
  return d;
}

void StripeDetector::Detect(const ImageView& image, const RowGate* gate, Detection* out) {
  std::string error;
  if (!image.IsValid(&error))
    throw std::invalid_argument("structured_light::StripeDetector: " + error);
  if (image.format == ImageView::Format::kGray8) {
    Detect(image.data, image.width, image.height, static_cast<size_t>(image.stride), gate, out);
    return;
  }
  ToIntensity(image, settings_.colour, &scratch_->intensity);
  const IntensityImage& im = scratch_->intensity;
  Detect(im.data.data(), im.width, im.height, static_cast<size_t>(im.width), gate, out);
}

void StripeDetector::Detect(const uint8_t* data, int W, int H, size_t stride, const RowGate* gate,
                            Detection* out) {
  const DetectorSettings& s = settings_;
  Scratch& z = *scratch_;
  if (gate && static_cast<int>(gate->size()) != W)
    throw std::invalid_argument("structured_light::DetectStripe: the row gate has " +
                                std::to_string(gate->size()) + " columns, the image " +
                                std::to_string(W));
  Detection& d = *out;
  d.found = d.empty = d.gated = d.unsupported = 0;
  d.columns.clear();
  if (W <= 0 || H <= 0) return;
  d.columns.assign(W, StripeCentre{});
  // Runs of rows above the threshold, found row by row in the image's memory order (the
  // per-row comparison vectorises; only the columns where a run starts or ends are visited), then
  // bucketed by column in row order. A value I is above the threshold T when I > T, i.e. (8-bit
  // values) I > floor(T).
  const int t8 = static_cast<int>(std::floor(s.threshold));
  const int Wp = (W + 7) / 8 * 8;
  using Run = Scratch::Run;
  std::vector<uint8_t>& in_run = z.in_run;
  std::vector<int>& start = z.start;
  in_run.assign(Wp, 0);
  start.assign(W, 0);
  std::vector<Run>& runs = z.runs;
  runs.clear();
  // The columns whose state changes at row v: one byte each (0 or 1) in the word w of the columns
  // u0 .. u0 + 7; a run starts or ends there.
  auto changes = [&](uint64_t w, int u0, int v) {
    while (w) {
      const int u = u0 + (__builtin_ctzll(w) >> 3);
      w &= w - 1;
      if (!in_run[u]) {
        in_run[u] = 1;
        start[u] = v;
      } else {
        in_run[u] = 0;
        runs.push_back({u, start[u], v});
      }
    }
  };
  const V32 tv = V32{} + static_cast<uint8_t>(t8);
  for (int v = 0; v < H; ++v) {
    const uint8_t* row = data + static_cast<size_t>(v) * stride;
    int u0 = 0;
    // 32 columns at a time: the comparison and the change in vector registers; most blocks have
    // no change.
    for (; u0 + 32 <= W; u0 += 32) {
      V32 x, ir;
      std::memcpy(&x, row + u0, 32);
      std::memcpy(&ir, in_run.data() + u0, 32);
      const V32 c = (reinterpret_cast<V32>(x > tv) & 1) ^ ir;
      uint64_t w[4];
      std::memcpy(w, &c, 32);
      if (!(w[0] | w[1] | w[2] | w[3])) continue;
      for (int k = 0; k < 4; ++k) changes(w[k], u0 + 8 * k, v);
    }
    for (; u0 < W; u0 += 8) {
      uint64_t w = 0;
      for (int i = 0; i < 8 && u0 + i < W; ++i)
        w |= static_cast<uint64_t>((row[u0 + i] > t8) ^ in_run[u0 + i]) << (8 * i);
      changes(w, u0, v);
    }
  }
  for (int u = 0; u < W; ++u)
    if (in_run[u]) runs.push_back({u, start[u], H});
  // Bucket by column (stable: each column's runs stay in row order).
  std::vector<int>& first_run = z.first_run;
  first_run.assign(W + 1, 0);
  for (const Run& r : runs) ++first_run[r.u + 1];
  for (int u = 0; u < W; ++u) first_run[u + 1] += first_run[u];
  std::vector<Run>& by_column = z.by_column;
  by_column.resize(runs.size());
  {
    std::vector<int>& next = z.next;
    next.assign(first_run.begin(), first_run.end() - 1);
    for (const Run& r : runs) by_column[next[r.u]++] = r;
  }
  // Per column, the lobes of each run, read in the image where they lie (no copy of the column:
  // Measure reads the region, a row beyond it and the background rows).
  std::vector<Region>& candidates = z.candidates;  // of column u: [first_candidate[u], +1)
  candidates.clear();
  std::vector<int>& first_candidate = z.first_candidate;
  first_candidate.assign(W + 1, 0);
  std::vector<double>& column_max = z.column_max;
  column_max.assign(W, 0);
  std::vector<uint8_t>& taken = z.taken;
  taken.resize(H);
  for (int u = 0; u < W; ++u) {
    const size_t c0 = candidates.size();
    const bool any = first_run[u + 1] > first_run[u];
    const Column column{data + u, stride};
    for (int k = first_run[u]; k < first_run[u + 1]; ++k) {
      const Run& run = by_column[k];
      if (gate)
        Lobes(column, H, run.begin, run.end, s, (*gate)[u].first, (*gate)[u].second, &candidates,
              &taken);
      else
        Lobes(column, H, run.begin, run.end, s, -kInf, kInf, &candidates, &taken);
    }
    if (static_cast<int>(candidates.size() - c0) > s.max_regions) {
      std::partial_sort(
          candidates.begin() + c0, candidates.begin() + c0 + s.max_regions, candidates.end(),
          [](const Region& a, const Region& b) { return a.peak_value > b.peak_value; });
      candidates.resize(c0 + s.max_regions);
    }
    for (size_t i = c0; i < candidates.size(); ++i)
      column_max[u] = std::max(column_max[u], candidates[i].peak_value);
    first_candidate[u + 1] = static_cast<int>(candidates.size());
    if (!any)
      ++d.empty;
    else if (candidates.size() == c0)
      ++d.gated;
  }
  auto n_candidates = [&](int u) { return first_candidate[u + 1] - first_candidate[u]; };
  // Score(candidate, column_max, s, ref): the part without the continuity term (`base`, computed
  // once per candidate by the neighbours' passes) minus the continuity term, as Score forms it.
  std::vector<double>& base = z.base;
  auto score = [&](int i, const std::optional<double>& ref) {
    double sc = base[i];
    if (ref)
      sc -= s.continuity_weight *
            std::min(1.0, std::abs(candidates[i].centre - *ref) / s.continuity_px);
    return sc;
  };
  auto choose = [&](int u, const std::optional<double>& ref, double* best_score) -> int {
    int best = -1;
    for (int i = first_candidate[u]; i < first_candidate[u + 1]; ++i) {
      const double sc = score(i, ref);
      if (best < 0 || sc > *best_score) {
        best = i;
        *best_score = sc;
      }
    }
    return best;
  };
  auto emit = [&](int u, const Region& r, double score) {
    StripeCentre& out = d.columns[u];
    out.found = true;
    out.row = r.centre;
    out.peak_contrast = r.peak_value - r.background;
    out.width_px = r.width;
    out.saturated = r.saturated;
    out.score = score;
    out.region_begin = r.begin;
    out.region_end = r.end;
    ++d.found;
  };
  if (s.continuity == DetectorSettings::Continuity::kPath) {
    // One path through the frame (dynamic programming over the columns, see the header): the
    // value of ending column u in candidate k (or in "no stripe") and the best predecessor
    // (a candidate index of column u - 1, or -1 for its "no stripe"). Pieces touching the
    // image's left or right edge pay no break cost there.
    // The amplitude term is relative to the frame's typical brightest region (the median of the
    // columns' highest peaks), not to the column's own: a column whose only region is dim (an
    // occluded column's background) does not score as high as the stripe, and a bright object
    // next to the stripe does not lower the stripe's score in its columns.
    std::vector<double>& peaks = z.peaks;
    peaks.clear();
    for (int u = 0; u < W; ++u)
      if (n_candidates(u) > 0) peaks.push_back(column_max[u]);
    double frame_peak = 0;
    if (!peaks.empty()) {
      std::nth_element(peaks.begin(), peaks.begin() + peaks.size() / 2, peaks.end());
      frame_peak = peaks[peaks.size() / 2];
    }
    const size_t K = candidates.size();
    std::vector<double>& unary = z.unary;
    std::vector<double>& value = z.value;
    std::vector<int>& pred = z.pred;
    unary.resize(K);
    value.resize(K);
    pred.resize(K);
    std::vector<double>& null_value = z.null_value;
    std::vector<int>& null_pred = z.null_pred;
    null_value.resize(W);
    null_pred.resize(W);
    for (int u = 0; u < W; ++u) {
      const double prev_null = u > 0 ? null_value[u - 1] : 0.0;
      int best_prev = -1;  // the best candidate of column u - 1
      if (u > 0)
        for (int j = first_candidate[u - 1]; j < first_candidate[u]; ++j)
          if (best_prev < 0 || value[j] > value[best_prev]) best_prev = j;
      // No stripe in column u: from "no stripe", or ending a piece.
      null_value[u] = s.gap_score + prev_null;
      null_pred[u] = -1;
      if (best_prev >= 0 && value[best_prev] - s.break_cost > prev_null) {
        null_value[u] = s.gap_score + value[best_prev] - s.break_cost;
        null_pred[u] = best_prev;
      }
      for (int i = first_candidate[u]; i < first_candidate[u + 1]; ++i) {
        unary[i] = Score(candidates[i], frame_peak, s, std::nullopt);
        double v = prev_null - (u > 0 ? s.break_cost : 0.0);
        int p = -1;
        if (u > 0)
          for (int j = first_candidate[u - 1]; j < first_candidate[u]; ++j) {
            const double jump = std::min(2 * s.break_cost,
                                         s.continuity_weight *
                                             std::abs(candidates[i].centre - candidates[j].centre) /
                                             s.continuity_px);
            const double w = value[j] - jump;
            if (w > v) {
              v = w;
              p = j;
            }
          }
        value[i] = unary[i] + v;
        pred[i] = p;
      }
    }
    // Back from the best end state of the last column.
    int state = -1;
    for (int i = first_candidate[W - 1]; i < first_candidate[W]; ++i)
      if (value[i] > (state < 0 ? null_value[W - 1] : value[state])) state = i;
    for (int u = W - 1; u >= 0; --u) {
      if (state >= 0) {
        emit(u, candidates[state], unary[state]);
        state = pred[state];
      } else {
        if (n_candidates(u) > 0) ++d.unsupported;
        state = null_pred[u];
      }
    }
    return;
  }
  // Pass 1: no continuity. Pass 2: continuity to the median of the neighbours' first choices.
  std::vector<double>& first = z.first;
  first.assign(W, std::nan(""));
  base.resize(candidates.size());
  for (int u = 0; u < W; ++u)
    for (int i = first_candidate[u]; i < first_candidate[u + 1]; ++i)
      base[i] = Score(candidates[i], column_max[u], s, std::nullopt);
  for (int u = 0; u < W; ++u) {
    double sc = 0;
    if (const int i = choose(u, std::nullopt, &sc); i >= 0) first[u] = candidates[i].centre;
  }
  std::vector<double>& near = z.near;
  for (int u = 0; u < W; ++u) {
    if (n_candidates(u) == 0) continue;
    std::optional<double> ref;
    if (s.continuity_columns > 0 && n_candidates(u) > 1) {
      near.clear();
      for (int k = std::max(0, u - s.continuity_columns);
           k <= std::min(W - 1, u + s.continuity_columns); ++k)
        if (k != u && std::isfinite(first[k])) near.push_back(first[k]);
      if (!near.empty()) {
        std::nth_element(near.begin(), near.begin() + near.size() / 2, near.end());
        ref = near[near.size() / 2];
      }
    }
    double sc = 0;
    const int i = choose(u, ref, &sc);
    emit(u, candidates[i], sc);
  }
}

bool ReferenceSettings::IsValid(std::string* error) const {
  if (kernel_rows < 1 || kernel_rows % 2 == 0 || kernel_rows > 255)
    return Fail(error, "reference kernel_rows = ", kernel_rows, ", must be odd, in [1, 255]");
  if (!(threshold >= 0 && threshold < 255))
    return Fail(error, "reference threshold = ", threshold, ", must be in [0, 255)");
  return true;
}

std::vector<ReferenceCentre> DetectReference(const IntensityImage& im, const Camera& camera,
                                             const ReferenceSettings& s) {
  std::string error;
  if (!s.IsValid(&error))
    throw std::invalid_argument("structured_light::DetectReference: " + error);
  if (camera.intrinsics().width != im.width || camera.intrinsics().height != im.height)
    throw std::invalid_argument("structured_light::DetectReference: image " +
                                std::to_string(im.width) + " x " + std::to_string(im.height) +
                                " is not the camera's size");
  const int W = im.width, H = im.height;
  // The undistorted image with the same K: ideal pixel -> ray -> raw pixel.
  cv::Mat mapx(H, W, CV_32F), mapy(H, W, CV_32F);
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const Eigen::Vector2d q = camera.Unproject(Eigen::Vector2d(u, v));
      Eigen::Vector2d raw(-1e6, -1e6);
      if (q.norm() < camera.fold_radius()) raw = camera.Distort(q);
      mapx.at<float>(v, u) = static_cast<float>(raw.x());
      mapy.at<float>(v, u) = static_cast<float>(raw.y());
    }
  const cv::Mat src8(H, W, CV_8U, const_cast<uint8_t*>(im.data.data()));
  cv::Mat src, und, filt;
  src8.convertTo(src, CV_32F);
  cv::remap(src, und, mapx, mapy, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  cv::blur(und, filt, cv::Size(1, s.kernel_rows), cv::Point(-1, -1), cv::BORDER_REPLICATE);
  std::vector<ReferenceCentre> out;
  const float T = static_cast<float>(s.threshold);
  for (int u = 0; u < W; ++u) {
    int best_b = -1, best_e = -1;
    for (int v = 0; v < H;) {
      if (filt.at<float>(v, u) <= T) {
        ++v;
        continue;
      }
      int e = v;
      while (e < H && filt.at<float>(e, u) > T) ++e;
      if (e - v > best_e - best_b) {
        best_b = v;
        best_e = e;
      }
      v = e;
    }
    if (best_b < 0) continue;
    double sw = 0, swv = 0;
    for (int v = best_b; v < best_e; ++v) {
      const double w = filt.at<float>(v, u);
      sw += w;
      swv += w * v;
    }
    ReferenceCentre c;
    c.column = u;
    c.ideal_row = swv / sw;
    c.raw = camera.Distort(camera.Unproject(Eigen::Vector2d(u, c.ideal_row)));
    c.region_rows = best_e - best_b;
    out.push_back(c);
  }
  return out;
}

}  // namespace civnav::structured_light
