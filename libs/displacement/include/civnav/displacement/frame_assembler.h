// Pairs the spots of a module's two screens into frames.
//
// Cameras on different hosts may report screen A and screen B in separate messages, in any order
// and late. Each module keeps its pending frames in utime order. A part joins the pending frame
// within `window_us` (|utime difference| <= window) that lacks its screens; otherwise it opens a
// new one. A frame is complete when it holds every screen the geometry has lasers for. Frames are
// released oldest first: the oldest is released when it is complete, or — partial, the solver
// solves what it determines — once the module's newest utime is more than `max_latency_us` past
// it, and at Flush. A frame carries the smallest utime of its parts, so the result depends on the
// utimes only, not on which host's message arrived first. Empty parts (no spot, no range) are
// ignored: a camera that saw nothing adds nothing.
#pragma once

#include <cstdint>
#include <deque>
#include <vector>

#include "civnav/displacement/kinematics.h"

namespace civnav::displacement {

struct Frame {
  int64_t utime = 0;
  int module = 0;
  Observation observation;
  bool complete = false;  ///< every screen with lasers aimed at it was seen
};

class FrameAssembler {
 public:
  /// `screen_a_expected` / `screen_b_expected`: whether any laser hits that screen.
  FrameAssembler(int modules, bool screen_a_expected, bool screen_b_expected, int64_t window_us,
                 int64_t max_latency_us);

  /// Adds one message's part of a frame; appends the frames it releases to *ready, in order.
  void Add(int module, int64_t utime, const Observation& part, std::vector<Frame>* ready);
  /// Releases every pending frame (end of input), oldest first per module.
  void Flush(std::vector<Frame>* ready);
  int pending() const;

 private:
  struct Pending {
    bool has_a = false;
    bool has_b = false;
    Frame frame;
  };
  struct Module {
    std::deque<Pending> frames;  // by utime
    int64_t newest_utime = 0;
  };
  bool Complete(const Pending& p) const;

  std::vector<Module> modules_;
  bool expect_a_;
  bool expect_b_;
  int64_t window_us_;
  int64_t max_latency_us_;
};

}  // namespace civnav::displacement
