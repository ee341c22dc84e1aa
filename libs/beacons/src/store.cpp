#include "civnav/beacons/store.h"

#include <algorithm>
#include <stdexcept>

namespace civnav::beacons {

struct Store::Inner {
  uint32_t owner = 0;
  std::array<uint32_t, 1u << kInnerBits> child{};
};
struct Store::Leaf {
  uint32_t owner = 0;
  std::array<Beacon, 1u << kLeafBits> item{};
};
struct Store::Chunk {
  uint32_t prev = 0;     ///< the previous (full) chunk
  uint32_t claimed = 0;  ///< slots written so far by any path through this chunk
  std::array<Pose2, kChunkPoses> pose{};
};

// Fixed-size nodes in blocks that never move; index 0 is null. Slots are recycled through a free
// list; `used` and `mark` hold one byte per slot.
template <class T>
class Store::Pool {
 public:
  static constexpr uint32_t kBlockBits = 10;
  static constexpr uint32_t kBlock = 1u << kBlockBits;

  uint32_t Allocate() {
    uint32_t i;
    if (!free_.empty()) {
      i = free_.back();
      free_.pop_back();
    } else {
      if (next_ == UINT32_MAX) throw std::length_error("beacons::Store: pool exhausted");
      i = next_++;
      if ((i >> kBlockBits) >= blocks_.size()) {
        blocks_.push_back(std::make_unique<T[]>(kBlock));
        used.resize(blocks_.size() * kBlock, 0);
        mark.resize(blocks_.size() * kBlock, 0);
      }
    }
    used[i] = 1;
    ++allocated_;
    ++since_collect;
    return i;
  }
  T& operator[](uint32_t i) { return blocks_[i >> kBlockBits][i & (kBlock - 1)]; }
  const T& operator[](uint32_t i) const { return blocks_[i >> kBlockBits][i & (kBlock - 1)]; }
  size_t allocated() const { return allocated_; }
  size_t bytes() const { return blocks_.size() * kBlock * (sizeof(T) + 2); }
  /// Frees every used slot that is not marked; clears the marks.
  void Sweep() {
    for (uint32_t i = 1; i < next_; ++i) {
      if (used[i] && !mark[i]) {
        used[i] = 0;
        free_.push_back(i);
        --allocated_;
      }
      mark[i] = 0;
    }
    since_collect = 0;
  }
  void ClearMarks() { std::fill(mark.begin(), mark.end(), 0); }

  std::vector<uint8_t> used;
  mutable std::vector<uint8_t> mark;
  size_t since_collect = 0;

 private:
  std::vector<std::unique_ptr<T[]>> blocks_;
  std::vector<uint32_t> free_;
  uint32_t next_ = 1;
  size_t allocated_ = 0;
};

Store::Store()
    : inner_(std::make_unique<Pool<Inner>>()),
      leaves_(std::make_unique<Pool<Leaf>>()),
      chunks_(std::make_unique<Pool<Chunk>>()) {}

Store::~Store() = default;

namespace {
constexpr uint64_t Capacity(int depth) {
  return uint64_t{1} << (Store::kLeafBits + Store::kInnerBits * depth);
}
}  // namespace

const Beacon* Store::Get(const MapRoot& root, uint32_t index) const {
  if (root.node == 0 || index >= Capacity(root.depth)) return nullptr;
  uint32_t n = root.node;
  for (int level = root.depth; level > 0; --level) {
    const int shift = kLeafBits + kInnerBits * (level - 1);
    n = (*inner_)[n].child[(index >> shift) & ((1u << kInnerBits) - 1)];
    if (n == 0) return nullptr;
  }
  const Beacon& b = (*leaves_)[n].item[index & ((1u << kLeafBits) - 1)];
  return b.present ? &b : nullptr;
}

void Store::GetMany(const std::vector<MapRoot>& roots, uint32_t index,
                    std::vector<const Beacon*>& out) const {
  const size_t n = roots.size();
  std::vector<uint32_t> node(n);
  std::vector<int> level(n);
  int top = 0;
  for (size_t i = 0; i < n; ++i) {
    const bool fits = roots[i].node != 0 && index < Capacity(roots[i].depth);
    node[i] = fits ? roots[i].node : 0;
    level[i] = roots[i].depth;
    top = std::max(top, level[i]);
  }
  for (int l = top; l > 0; --l) {  // one level of every map per pass: independent loads
    for (size_t i = 0; i < n; ++i) {
      if (level[i] != l || node[i] == 0) continue;
      const int shift = kLeafBits + kInnerBits * (l - 1);
      node[i] = (*inner_)[node[i]].child[(index >> shift) & ((1u << kInnerBits) - 1)];
      level[i] = l - 1;
    }
  }
  out.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const Beacon* b =
        node[i] == 0 ? nullptr : &(*leaves_)[node[i]].item[index & ((1u << kLeafBits) - 1)];
    out[i] = b != nullptr && b->present ? b : nullptr;
  }
}

void Store::Set(MapRoot& root, uint32_t index, const Beacon& b, uint32_t token) {
  // Grow the trie until it can hold `index`: the old root becomes child 0 of a new root.
  while (index >= Capacity(root.depth)) {
    if (root.node != 0) {
      const uint32_t n = inner_->Allocate();
      (*inner_)[n] = Inner{};
      (*inner_)[n].owner = token;
      (*inner_)[n].child[0] = root.node;
      root.node = n;
    }
    ++root.depth;
  }
  uint32_t* slot = &root.node;  // pool blocks never move, so slot stays valid
  for (int level = root.depth; level > 0; --level) {
    uint32_t n = *slot;
    if (n == 0) {
      n = inner_->Allocate();
      (*inner_)[n] = Inner{};
      (*inner_)[n].owner = token;
    } else if ((*inner_)[n].owner != token) {
      const uint32_t copy = inner_->Allocate();
      (*inner_)[copy] = (*inner_)[n];
      (*inner_)[copy].owner = token;
      n = copy;
    }
    *slot = n;
    const int shift = kLeafBits + kInnerBits * (level - 1);
    slot = &(*inner_)[n].child[(index >> shift) & ((1u << kInnerBits) - 1)];
  }
  uint32_t n = *slot;
  if (n == 0) {
    n = leaves_->Allocate();
    (*leaves_)[n] = Leaf{};
    (*leaves_)[n].owner = token;
  } else if ((*leaves_)[n].owner != token) {
    const uint32_t copy = leaves_->Allocate();
    (*leaves_)[copy] = (*leaves_)[n];
    (*leaves_)[copy].owner = token;
    n = copy;
  }
  *slot = n;
  Beacon& dst = (*leaves_)[n].item[index & ((1u << kLeafBits) - 1)];
  dst = b;
  dst.present = true;
}

void Store::Append(PathRef& path, const Pose2& pose) {
  Pool<Chunk>& pool = *chunks_;
  if (path.chunk != 0 && path.used < kChunkPoses) {
    Chunk& c = pool[path.chunk];
    if (c.claimed == path.used) {  // the next slot is free: claim it in place
      c.pose[c.claimed++] = pose;
      ++path.used;
      ++path.size;
      return;
    }
    // Another path through this chunk claimed the slot: copy our prefix.
    const uint32_t n = pool.Allocate();
    Chunk& copy = pool[n];
    const Chunk& src = pool[path.chunk];
    copy.prev = src.prev;
    std::copy(src.pose.begin(), src.pose.begin() + path.used, copy.pose.begin());
    copy.claimed = path.used;
    copy.pose[copy.claimed++] = pose;
    path.chunk = n;
    ++path.used;
    ++path.size;
    return;
  }
  const uint32_t n = pool.Allocate();
  Chunk& c = pool[n];
  c.prev = path.chunk;  // full (or none)
  c.claimed = 1;
  c.pose[0] = pose;
  path.chunk = n;
  path.used = 1;
  ++path.size;
}

const Pose2& Store::Back(const PathRef& path) const {
  if (path.chunk == 0 || path.used == 0) throw std::logic_error("beacons::Store::Back: empty path");
  return (*chunks_)[path.chunk].pose[path.used - 1];
}

std::vector<Pose2> Store::Poses(const PathRef& path) const {
  std::vector<Pose2> out(path.size);
  size_t end = out.size();
  uint32_t c = path.chunk;
  uint32_t used = path.used;
  while (c != 0 && end > 0) {
    const Chunk& ch = (*chunks_)[c];
    const size_t n = std::min<size_t>(used, end);
    std::copy(ch.pose.begin() + (used - n), ch.pose.begin() + used, out.begin() + (end - n));
    end -= n;
    c = ch.prev;
    used = kChunkPoses;
  }
  return out;
}

void Store::Mark(const std::vector<MapRoot>& maps, const std::vector<PathRef>& paths) const {
  std::vector<std::pair<uint32_t, int>> stack;  // (inner node, level)
  for (const MapRoot& r : maps) {
    if (r.node == 0) continue;
    if (r.depth == 0) {
      leaves_->mark[r.node] = 1;
      continue;
    }
    stack.emplace_back(r.node, r.depth);
    while (!stack.empty()) {
      const auto [n, level] = stack.back();
      stack.pop_back();
      if (inner_->mark[n]) continue;
      inner_->mark[n] = 1;
      for (uint32_t c : (*inner_)[n].child) {
        if (c == 0) continue;
        if (level == 1) {
          leaves_->mark[c] = 1;
        } else if (!inner_->mark[c]) {
          stack.emplace_back(c, level - 1);
        }
      }
    }
  }
  for (const PathRef& p : paths) {
    for (uint32_t c = p.chunk; c != 0 && !chunks_->mark[c]; c = (*chunks_)[c].prev) {
      chunks_->mark[c] = 1;
    }
  }
}

void Store::Collect(const std::vector<MapRoot>& maps, const std::vector<PathRef>& paths) {
  Mark(maps, paths);
  inner_->Sweep();
  leaves_->Sweep();
  chunks_->Sweep();
  live_after_collect_ = inner_->allocated() + leaves_->allocated() + chunks_->allocated();
}

bool Store::CollectDue() const {
  const size_t since = inner_->since_collect + leaves_->since_collect + chunks_->since_collect;
  return since > std::max<size_t>(live_after_collect_, 4096);
}

Store::Counts Store::Allocated() const {
  Counts c;
  c.inner = inner_->allocated();
  c.leaves = leaves_->allocated();
  c.chunks = chunks_->allocated();
  c.bytes = inner_->bytes() + leaves_->bytes() + chunks_->bytes();
  return c;
}

Store::Counts Store::Reachable(const std::vector<MapRoot>& maps,
                               const std::vector<PathRef>& paths) const {
  Mark(maps, paths);
  Counts c;
  c.inner = static_cast<size_t>(std::count(inner_->mark.begin(), inner_->mark.end(), 1));
  c.leaves = static_cast<size_t>(std::count(leaves_->mark.begin(), leaves_->mark.end(), 1));
  c.chunks = static_cast<size_t>(std::count(chunks_->mark.begin(), chunks_->mark.end(), 1));
  c.bytes = c.inner * sizeof(Inner) + c.leaves * sizeof(Leaf) + c.chunks * sizeof(Chunk);
  inner_->ClearMarks();
  leaves_->ClearMarks();
  chunks_->ClearMarks();
  return c;
}

}  // namespace civnav::beacons
