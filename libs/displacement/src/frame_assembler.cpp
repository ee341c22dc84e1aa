#include "civnav/displacement/frame_assembler.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace civnav::displacement {
namespace {
// Bounds the memory of a module whose other screen never reports within the latency.
constexpr size_t kMaxPendingPerModule = 256;
}  // namespace

FrameAssembler::FrameAssembler(int modules, bool screen_a_expected, bool screen_b_expected,
                               int64_t window_us, int64_t max_latency_us)
    : modules_(static_cast<size_t>(std::max(modules, 0))),
      expect_a_(screen_a_expected),
      expect_b_(screen_b_expected),
      window_us_(window_us),
      max_latency_us_(max_latency_us) {
  if (modules < 1) throw std::invalid_argument("FrameAssembler: modules must be >= 1");
  if (window_us < 0 || max_latency_us < window_us)
    throw std::invalid_argument("FrameAssembler: need 0 <= window <= max latency");
}

bool FrameAssembler::Complete(const Pending& p) const {
  return (!expect_a_ || p.has_a) && (!expect_b_ || p.has_b);
}

void FrameAssembler::Add(int module, int64_t utime, const Observation& part,
                         std::vector<Frame>* ready) {
  if (module < 0 || module >= static_cast<int>(modules_.size()))
    throw std::out_of_range("FrameAssembler: module " + std::to_string(module) + " out of range");
  if (part.spots.empty() && !part.range_m) return;
  bool has_a = false;
  bool has_b = false;
  for (const auto& s : part.spots) (s.screen == Screen::kA ? has_a : has_b) = true;

  Module& m = modules_[module];
  m.newest_utime = std::max(m.newest_utime, utime);
  Pending* target = nullptr;
  for (auto& p : m.frames) {
    const int64_t dt = utime > p.frame.utime ? utime - p.frame.utime : p.frame.utime - utime;
    const bool overlaps =
        (has_a && p.has_a) || (has_b && p.has_b) || (part.range_m && p.frame.observation.range_m);
    if (dt <= window_us_ && !overlaps) {
      target = &p;
      break;
    }
  }
  if (target == nullptr) {
    const auto pos = std::find_if(m.frames.begin(), m.frames.end(),
                                  [utime](const Pending& p) { return p.frame.utime > utime; });
    target = &*m.frames.insert(pos, Pending{});
    target->frame.utime = utime;
    target->frame.module = module;
  }
  // A frame's utime is its parts' smallest; merging within the window keeps the deque ordered
  // except against a neighbour closer than the window, which is re-sorted here.
  target->frame.utime = std::min(target->frame.utime, utime);
  Observation& obs = target->frame.observation;
  obs.spots.insert(obs.spots.end(), part.spots.begin(), part.spots.end());
  if (part.range_m) {
    obs.range_m = part.range_m;
    obs.range_sigma_m = part.range_sigma_m;
  }
  target->has_a = target->has_a || has_a;
  target->has_b = target->has_b || has_b;
  std::stable_sort(m.frames.begin(), m.frames.end(), [](const Pending& a, const Pending& b) {
    return a.frame.utime < b.frame.utime;
  });

  while (!m.frames.empty()) {
    Pending& oldest = m.frames.front();
    const bool complete = Complete(oldest);
    if (!complete && m.newest_utime - oldest.frame.utime <= max_latency_us_ &&
        m.frames.size() <= kMaxPendingPerModule)
      break;
    oldest.frame.complete = complete;
    ready->push_back(std::move(oldest.frame));
    m.frames.pop_front();
  }
}

void FrameAssembler::Flush(std::vector<Frame>* ready) {
  for (auto& m : modules_) {
    for (auto& p : m.frames) {
      p.frame.complete = Complete(p);
      ready->push_back(std::move(p.frame));
    }
    m.frames.clear();
  }
}

int FrameAssembler::pending() const {
  int n = 0;
  for (const auto& m : modules_) n += static_cast<int>(m.frames.size());
  return n;
}

}  // namespace civnav::displacement
