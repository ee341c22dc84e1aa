#include "civnav/displacement/frame_assembler.h"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <tuple>

namespace civnav::displacement {

const char* ToString(PartStatus s) {
  switch (s) {
    case PartStatus::kPending:
      return "pending";
    case PartStatus::kIgnored:
      return "ignored";
    case PartStatus::kLate:
      return "late";
    case PartStatus::kConflict:
      return "conflict";
  }
  return "?";
}

FrameAssembler::FrameAssembler(std::vector<FrameComponents> expected, int64_t window_us,
                               int64_t max_latency_us)
    : window_us_(window_us), max_latency_us_(max_latency_us) {
  if (expected.empty()) throw std::invalid_argument("FrameAssembler: modules must be >= 1");
  if (window_us < 0 || max_latency_us < window_us)
    throw std::invalid_argument("FrameAssembler: need 0 <= window <= max latency");
  modules_.resize(expected.size());
  for (size_t k = 0; k < expected.size(); ++k) modules_[k].expected = expected[k];
}

FrameAssembler::FrameAssembler(int modules, bool screen_a_expected, bool screen_b_expected,
                               int64_t window_us, int64_t max_latency_us)
    : FrameAssembler(std::vector<FrameComponents>(static_cast<size_t>(std::max(modules, 0)),
                                                  {screen_a_expected, screen_b_expected, false}),
                     window_us, max_latency_us) {}

PartStatus FrameAssembler::Add(int module, int64_t utime, const Observation& part,
                               std::vector<Frame>* ready) {
  if (module < 0 || module >= static_cast<int>(modules_.size()))
    throw std::out_of_range("FrameAssembler: module " + std::to_string(module) + " out of range");
  unsigned components = part.range_m ? kRange : 0u;
  for (const auto& s : part.spots) components |= s.screen == Screen::kA ? kA : kB;
  if (components == 0) return PartStatus::kIgnored;

  Module& m = modules_[module];
  if (m.released_any && utime <= m.released_until + window_us_) return PartStatus::kLate;
  for (const Part& p : m.parts)
    if (p.utime == utime && (p.components & components) != 0) return PartStatus::kConflict;

  const auto key = [](const Part& p) { return std::make_tuple(p.utime, p.components); };
  Part added{utime, components, part};
  const auto pos = std::upper_bound(m.parts.begin(), m.parts.end(), added,
                                    [&](const Part& a, const Part& b) { return key(a) < key(b); });
  m.parts.insert(pos, std::move(added));
  m.newest_utime = std::max(m.newest_utime, utime);

  while (!m.parts.empty()) {
    size_t end = 1;  // the oldest cluster is parts [0, end)
    while (end < m.parts.size() && m.parts[end].utime - m.parts[end - 1].utime <= window_us_) ++end;
    const bool settled = m.newest_utime - m.parts[end - 1].utime > max_latency_us_ + window_us_;
    if (!settled && m.parts.size() <= kMaxPendingParts) break;
    ReleaseOldestCluster(module, ready);
  }
  return PartStatus::kPending;
}

void FrameAssembler::ReleaseOldestCluster(int module, std::vector<Frame>* ready) {
  Module& m = modules_[module];
  size_t n = 1;
  while (n < m.parts.size() && m.parts[n].utime - m.parts[n - 1].utime <= window_us_) ++n;

  // Groups of part indices (ascending), merged nearest first.
  struct Group {
    std::vector<size_t> parts;
    int64_t first = 0;
    int64_t last = 0;
    unsigned components = 0;
  };
  std::vector<Group> groups(n);
  for (size_t i = 0; i < n; ++i)
    groups[i] = {{i}, m.parts[i].utime, m.parts[i].utime, m.parts[i].components};
  for (;;) {
    size_t bi = 0, bj = 0;
    int64_t best_span = -1;
    std::vector<size_t> best_union, candidate;
    for (size_t i = 0; i < groups.size(); ++i) {
      for (size_t j = i + 1; j < groups.size(); ++j) {
        const Group& a = groups[i];
        const Group& b = groups[j];
        if ((a.components & b.components) != 0) continue;
        const int64_t span = std::max(a.last, b.last) - std::min(a.first, b.first);
        if (span > window_us_ || (best_span >= 0 && span > best_span)) continue;
        candidate.clear();
        std::merge(a.parts.begin(), a.parts.end(), b.parts.begin(), b.parts.end(),
                   std::back_inserter(candidate));
        // Ties in span go to the union of the earliest parts: a property of the parts alone,
        // since no two pending parts share a utime and a component.
        if (best_span < 0 || span < best_span || candidate < best_union) {
          best_span = span;
          best_union = candidate;
          bi = i;
          bj = j;
        }
      }
    }
    if (best_span < 0) break;
    Group& a = groups[bi];
    const Group& b = groups[bj];
    a.parts = best_union;
    a.first = std::min(a.first, b.first);
    a.last = std::max(a.last, b.last);
    a.components |= b.components;
    groups.erase(groups.begin() + static_cast<std::ptrdiff_t>(bj));
  }
  std::sort(groups.begin(), groups.end(), [](const Group& a, const Group& b) {
    return std::tie(a.first, a.parts) < std::tie(b.first, b.parts);
  });

  const unsigned expected = (m.expected.screen_a ? kA : 0u) | (m.expected.screen_b ? kB : 0u) |
                            (m.expected.range ? kRange : 0u);
  for (const Group& g : groups) {
    Frame f;
    f.utime = g.first;
    f.module = module;
    for (size_t i : g.parts) {
      const Observation& o = m.parts[i].observation;
      f.observation.spots.insert(f.observation.spots.end(), o.spots.begin(), o.spots.end());
      if (o.range_m) {
        f.observation.range_m = o.range_m;
        f.observation.range_sigma_m = o.range_sigma_m;
      }
    }
    f.complete = (g.components & expected) == expected;
    ready->push_back(std::move(f));
  }
  m.released_any = true;
  m.released_until = m.parts[n - 1].utime;
  m.parts.erase(m.parts.begin(), m.parts.begin() + static_cast<std::ptrdiff_t>(n));
}

void FrameAssembler::Flush(std::vector<Frame>* ready) {
  const auto begin = static_cast<std::ptrdiff_t>(ready->size());
  for (size_t k = 0; k < modules_.size(); ++k)
    while (!modules_[k].parts.empty()) ReleaseOldestCluster(static_cast<int>(k), ready);
  // Each module's frames are in utime order; interleave the modules by utime (stable: module
  // order at equal utimes), as they would have left with more input.
  std::stable_sort(ready->begin() + begin, ready->end(),
                   [](const Frame& a, const Frame& b) { return a.utime < b.utime; });
}

int FrameAssembler::pending() const {
  int n = 0;
  for (const auto& m : modules_) n += static_cast<int>(m.parts.size());
  return n;
}

}  // namespace civnav::displacement
