#include "civnav/displacement/frame_assembler.h"

#include <stdexcept>

namespace civnav::displacement {

FrameAssembler::FrameAssembler(int modules, bool screen_a_expected, bool screen_b_expected,
                               int64_t window_us)
    : pending_(static_cast<size_t>(modules)),
      expect_a_(screen_a_expected),
      expect_b_(screen_b_expected),
      window_us_(window_us) {
  if (modules < 1) throw std::invalid_argument("FrameAssembler: modules must be >= 1");
  if (window_us < 0) throw std::invalid_argument("FrameAssembler: window must be >= 0");
}

bool FrameAssembler::Complete(const Pending& p) const {
  return (!expect_a_ || p.has_a) && (!expect_b_ || p.has_b);
}

void FrameAssembler::Release(Pending* p, std::vector<Frame>* ready) {
  if (!p->active) return;
  p->frame.complete = Complete(*p);
  ready->push_back(std::move(p->frame));
  *p = Pending{};
}

void FrameAssembler::Add(int module, int64_t utime, const Observation& part,
                         std::vector<Frame>* ready) {
  if (module < 0 || module >= static_cast<int>(pending_.size()))
    throw std::out_of_range("FrameAssembler: module " + std::to_string(module) + " out of range");
  bool has_a = false;
  bool has_b = false;
  for (const auto& s : part.spots) (s.screen == Screen::kA ? has_a : has_b) = true;

  Pending& p = pending_[module];
  if (p.active) {
    const bool in_window =
        utime - p.frame.utime <= window_us_ && p.frame.utime - utime <= window_us_;
    const bool overlaps =
        (has_a && p.has_a) || (has_b && p.has_b) || (part.range_m && p.frame.observation.range_m);
    if (!in_window || overlaps) Release(&p, ready);
  }
  if (!p.active) {
    p.active = true;
    p.frame.utime = utime;
    p.frame.module = module;
    p.frame.observation = Observation{};
  }
  Observation& obs = p.frame.observation;
  obs.spots.insert(obs.spots.end(), part.spots.begin(), part.spots.end());
  if (part.range_m) {
    obs.range_m = part.range_m;
    obs.range_sigma_m = part.range_sigma_m;
  }
  p.has_a = p.has_a || has_a;
  p.has_b = p.has_b || has_b;
  if (Complete(p)) Release(&p, ready);
}

void FrameAssembler::Flush(std::vector<Frame>* ready) {
  for (auto& p : pending_) Release(&p, ready);
}

int FrameAssembler::pending() const {
  int n = 0;
  for (const auto& p : pending_) n += p.active ? 1 : 0;
  return n;
}

}  // namespace civnav::displacement
