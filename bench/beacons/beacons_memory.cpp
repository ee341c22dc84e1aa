// Resident memory of BeaconSlam with P particles (default 100) after U range updates (default
// 10,000) to random beacons among N (default 100,000) with random IDs, each beacon initialised in
// every particle (through the particle's pose, as trilaterated beacons are) when first ranged.
// Usage: civnav_beacons_memory [particles] [beacons] [updates]
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "world.h"

namespace {
long StatusKiB(const char* key) {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind(key, 0) == 0) return std::atol(line.c_str() + std::string(key).size());
  }
  return -1;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace civnav::beacons;
  const int particles = argc > 1 ? std::atoi(argv[1]) : 100;
  const size_t beacons = argc > 2 ? std::strtoul(argv[2], nullptr, 10) : 100000;
  const int updates = argc > 3 ? std::atoi(argv[3]) : 10000;
  bench::World world(beacons, 11);
  const long rss0 = StatusKiB("VmRSS:");
  BeaconSlam slam(bench::Settings(particles));
  std::unordered_set<int32_t> seen;
  for (int u = 0; u < updates; ++u) {
    if (u % 5 == 0) world.Step(slam);
    const auto& b = world.Pick();
    if (seen.insert(b.id).second) {
      // First ranged: seeded near its true place (the trilateration itself is not timed here).
      slam.SeedBeacon(b.id, BeaconHypothesis{b.x, b.y, 0.25, 0.0, 0.25, 0.0});
    }
    slam.Ranges(0, {world.Range(b)});
  }
  const Store::Counts all = slam.AllocatedNodes();
  const Store::Counts live = slam.SharedNodes();
  std::printf(
      "particles=%d beacon_ids=%zu updates=%d beacons_in_map=%zu resamplings=%llu\n"
      "rss_mib=%.1f peak_rss_mib=%.1f (before the filter: %.1f)\n"
      "store: allocated nodes %zu (pools %.1f MiB), reachable %zu (%.1f MiB)\n",
      particles, beacons, updates, seen.size(),
      static_cast<unsigned long long>(slam.counters().resamplings), StatusKiB("VmRSS:") / 1024.0,
      StatusKiB("VmHWM:") / 1024.0, rss0 / 1024.0, all.Nodes(), all.bytes / 1048576.0, live.Nodes(),
      live.bytes / 1048576.0);
  return 0;
}
