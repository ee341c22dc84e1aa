// Shared, copy-on-write storage of every particle's beacon map and path (range-only FastSLAM).
//
// A particle holds two small handles: a MapRoot (the root of a persistent array of Beacon, a trie
// with 32-way inner nodes over leaves of 4 beacons, keyed by the beacon's dense index) and a
// PathRef (the tail of a persistent list of 32-pose chunks). Copying a particle copies the two
// handles, so resampling copies nothing big. Writing a beacon copies the nodes on its root-to-leaf
// path (depth + 1 nodes: 2 up to 128 beacons, 3 up to 4,096, 4 up to 131,072, 5 up to 4.2 M) unless
// the writing particle owns them (nodes carry the owner token of the particle that made them;
// tokens are renewed after each resampling, so a node owned by a token is seen by one particle
// only). Appending a pose claims the next free slot of the tail chunk in place when no one has
// claimed it; otherwise the chunk's prefix (at most 31 poses) is copied.
//
// Nodes live in pools owned by the Store and are addressed by 32-bit indices, so a node copy is a
// plain copy of its bytes and touches no other node (no reference counts). Memory is reclaimed by
// Collect(), a mark-and-sweep from the handles of every live particle, which the owner of the
// particles calls (CollectIfDue() runs it once allocation since the last collection exceeds the
// live node count, so its cost per update is amortised O(1)).
//
// Not thread-safe: one Store serves one filter on one thread.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace civnav::beacons {

/// One beacon's 2D Kalman filter in one particle (map frame, metres).
struct Beacon {
  double x = 0.0, y = 0.0;                 ///< mean
  double sxx = 0.0, sxy = 0.0, syy = 0.0;  ///< covariance
  uint32_t updates = 0;                    ///< range updates applied
  uint8_t hypothesis = 0;                  ///< which trilateration hypothesis seeded it (0 or 1)
  bool present = false;                    ///< false: not in this particle's map
};

/// A robot pose in the map frame: world_T_robot = T(x, y) R(theta).
struct Pose2 {
  double x = 0.0, y = 0.0, theta = 0.0;
};

/// Root of one particle's beacon map. `depth` is the number of inner levels above the leaves.
struct MapRoot {
  uint32_t node = 0;  ///< 0: empty map
  uint8_t depth = 0;
};

/// Tail of one particle's path.
struct PathRef {
  uint32_t chunk = 0;  ///< 0: empty path
  uint32_t used = 0;   ///< poses of `chunk` that belong to this path
  uint64_t size = 0;   ///< poses in the whole path
};

class Store {
 public:
  static constexpr int kLeafBits = 2;   ///< 4 beacons per leaf (a leaf copy is 4 cache lines)
  static constexpr int kInnerBits = 5;  ///< 32 children per inner node
  static constexpr uint32_t kChunkPoses = 32;
  /// Largest beacon index + 1 (a trie of depth 6 holds 2^32).
  static constexpr uint64_t kMaxBeacons = uint64_t{1} << 32;

  Store();
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  /// A token no node carries yet: the owner token of a particle until the next resampling.
  uint32_t NewToken() { return ++last_token_; }

  /// The beacon at `index`, or nullptr when the particle has none there.
  const Beacon* Get(const MapRoot& root, uint32_t index) const;
  /// Get() for many maps at once, level by level, so that the memory loads of different maps
  /// overlap: out[i] = Get(roots[i], index).
  void GetMany(const std::vector<MapRoot>& roots, uint32_t index,
               std::vector<const Beacon*>& out) const;
  /// Writes `b` at `index` in the map of the particle with owner token `token`, copying the nodes
  /// on the way that the token does not own. Other particles' maps never change.
  void Set(MapRoot& root, uint32_t index, const Beacon& b, uint32_t token);

  /// Appends a pose to a path (O(1); copies at most kChunkPoses - 1 poses).
  void Append(PathRef& path, const Pose2& pose);
  /// The newest pose (the path must not be empty).
  const Pose2& Back(const PathRef& path) const;
  /// The whole path, oldest first.
  std::vector<Pose2> Poses(const PathRef& path) const;

  /// Frees every node not reachable from `maps` and `paths` (the handles of all live particles;
  /// any handle left out is invalid afterwards).
  void Collect(const std::vector<MapRoot>& maps, const std::vector<PathRef>& paths);
  /// Whether enough has been allocated since the last Collect for the next one to pay off.
  bool CollectDue() const;

  struct Counts {
    size_t inner = 0, leaves = 0, chunks = 0;
    size_t bytes = 0;  ///< pool memory reserved, free slots included
    size_t Nodes() const { return inner + leaves + chunks; }
  };
  /// Nodes currently allocated (live and not yet collected).
  Counts Allocated() const;
  /// Distinct nodes reachable from the given handles (shared nodes counted once).
  Counts Reachable(const std::vector<MapRoot>& maps, const std::vector<PathRef>& paths) const;

 private:
  struct Inner;
  struct Leaf;
  struct Chunk;
  template <class T>
  class Pool;

  std::unique_ptr<Pool<Inner>> inner_;
  std::unique_ptr<Pool<Leaf>> leaves_;
  std::unique_ptr<Pool<Chunk>> chunks_;
  uint32_t last_token_ = 0;
  size_t live_after_collect_ = 0;

  void Mark(const std::vector<MapRoot>& maps, const std::vector<PathRef>& paths) const;
};

}  // namespace civnav::beacons
