// Pairs the parts of a module's frames: the spots of its two screens and its distance reading.
//
// Cameras on different hosts may report screen A and screen B in separate messages, in any order
// and late; a distance meter may report on its own. One message is one part (its screens and its
// range travel together). The pairing rule, per module:
//   - Parts whose utimes are chained by gaps of at most `window_us` form a cluster. A cluster is
//     settled once the module's newest utime is more than `max_latency_us + window_us` past its
//     last part: no part that arrives within the latency (its utime at most `max_latency_us`
//     behind the module's newest when it arrives) can still join it.
//   - In a settled cluster, parts are merged nearest in time first: repeatedly, of all pairs of
//     groups that share no component (screen A, screen B, range) and whose union spans at most
//     `window_us`, the pair with the smallest span is merged (ties: the union's earliest parts).
//     With A(0 ms), A(15 ms), B(14 ms) and a 20 ms window, B joins A(15); A(0) stays partial.
//   - Each group is a frame, with the smallest utime of its parts and its parts' spots in
//     (utime, component) order. Frames leave oldest first. A frame is complete when it holds
//     every component the module expects (a screen that some laser hits, the range if the module
//     has a distance meter); the solver solves a partial one with what it determines.
// The released frames are therefore a function of the parts alone, identical for every arrival
// order of parts that arrive within the latency. The price: every frame waits
// `max_latency_us + window_us` of the module's own clock (Flush releases the rest at the end).
// A part that can no longer be used is refused with a reason, never dropped silently: kLate when
// its utime is at most `window_us` past the last part already released for the module (it would
// have joined a released frame, or is older than one: the EKF cannot go back in time), kConflict
// when a pending part has the same utime and a component in common. Empty parts (no spot, no
// range) are ignored: a camera that saw nothing adds nothing. A module that keeps more than
// kMaxPendingParts parts pending (parts closer than the window, without end) has its oldest
// cluster settled by force.
#pragma once

#include <cstdint>
#include <deque>
#include <limits>
#include <vector>

#include "civnav/displacement/kinematics.h"

namespace civnav::displacement {

struct Frame {
  int64_t utime = 0;
  int module = 0;
  Observation observation;
  bool complete = false;  ///< every component the module expects was seen
};

/// What a module's frames are made of.
struct FrameComponents {
  bool screen_a = false;  ///< some laser of station B hits screen A
  bool screen_b = false;  ///< some laser of station A hits screen B
  bool range = false;     ///< the module carries a distance meter
};

/// The outcome of FrameAssembler::Add for the part it was given.
enum class PartStatus {
  kPending,   ///< kept; it leaves in a frame later
  kIgnored,   ///< empty: nothing to pair
  kLate,      ///< its frame was already released (or it is older than a released frame)
  kConflict,  ///< a pending part has the same utime and a component in common
};
const char* ToString(PartStatus s);

class FrameAssembler {
 public:
  static constexpr size_t kMaxPendingParts = 256;  ///< per module

  /// One entry per module.
  FrameAssembler(std::vector<FrameComponents> expected, int64_t window_us, int64_t max_latency_us);
  /// Every module alike, without a distance meter.
  FrameAssembler(int modules, bool screen_a_expected, bool screen_b_expected, int64_t window_us,
                 int64_t max_latency_us);

  /// Adds one message's part; appends the frames it settles to *ready, oldest first.
  PartStatus Add(int module, int64_t utime, const Observation& part, std::vector<Frame>* ready);
  /// Releases every pending frame (end of input), in utime order over all modules.
  void Flush(std::vector<Frame>* ready);
  /// Parts waiting, over all modules.
  int pending() const;

 private:
  enum Component : unsigned { kA = 1, kB = 2, kRange = 4 };
  struct Part {
    int64_t utime = 0;
    unsigned components = 0;
    Observation observation;
  };
  struct Module {
    FrameComponents expected;
    std::deque<Part> parts;  // by (utime, components)
    int64_t newest_utime = std::numeric_limits<int64_t>::min();
    bool released_any = false;
    int64_t released_until = 0;  // the last released part's utime
  };
  // Settles the oldest cluster of m: its parts, grouped nearest first, leave as frames.
  void ReleaseOldestCluster(int module, std::vector<Frame>* ready);

  std::vector<Module> modules_;
  int64_t window_us_;
  int64_t max_latency_us_;
};

}  // namespace civnav::displacement
