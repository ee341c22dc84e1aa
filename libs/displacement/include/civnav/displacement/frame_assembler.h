// Pairs the spots of a module's two screens into frames.
//
// Cameras on different hosts may report screen A and screen B in separate messages. A part that
// holds every screen the geometry has lasers for is a complete frame at once. Otherwise it waits
// for the other screen's part of the same module within `window_us` (|utime difference| <= window);
// it is released as a partial frame (the solver solves what it determines) when a part of the same
// module arrives later than the window, when another part of the same screen arrives, or at Flush.
// Released frames carry the utime of their first part. Deterministic: depends on utimes only.
#pragma once

#include <cstdint>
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
  FrameAssembler(int modules, bool screen_a_expected, bool screen_b_expected, int64_t window_us);

  /// Adds one message's part of a frame; appends the frames it releases to *ready, in order.
  void Add(int module, int64_t utime, const Observation& part, std::vector<Frame>* ready);
  /// Releases every pending part (end of input).
  void Flush(std::vector<Frame>* ready);
  int pending() const;

 private:
  struct Pending {
    bool active = false;
    bool has_a = false;
    bool has_b = false;
    Frame frame;
  };
  bool Complete(const Pending& p) const;
  void Release(Pending* p, std::vector<Frame>* ready);

  std::vector<Pending> pending_;
  bool expect_a_;
  bool expect_b_;
  int64_t window_us_;
};

}  // namespace civnav::displacement
