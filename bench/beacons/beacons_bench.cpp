// Cost of one range update with 100 particles against the number of beacons in the map (random
// IDs, all in every particle's map, MRPT's systematic resampling at N_eff < 0.5): the copy-on-write
// map keeps it nearly flat. Each timed iteration is one range to a random beacon; every fifth
// also carries one odometry step (so particles differ and resampling happens).
#include <benchmark/benchmark.h>

#include "world.h"

namespace civnav::beacons::bench {
namespace {

void BM_RangeUpdate(benchmark::State& state) {
  const auto n = static_cast<size_t>(state.range(0));
  World world(n, 7);
  BeaconSlam slam(Settings(100));
  for (const auto& b : world.beacons) {
    slam.AddKnownBeacon(b.id, BeaconHypothesis{b.x, b.y, 0.04, 0.0, 0.04, 0.0});
  }
  for (int i = 0; i < 200; ++i) world.Step(slam);  // spread the particles
  uint64_t k = 0;
  const uint64_t resamplings0 = slam.counters().resamplings;
  for (auto _ : state) {
    if (++k % 5 == 0) world.Step(slam);
    const RangeReading r = world.Range(world.Pick());
    benchmark::DoNotOptimize(slam.Ranges(0, {r}));
  }
  state.counters["resamplings_per_update"] =
      static_cast<double>(slam.counters().resamplings - resamplings0) / static_cast<double>(k);
  state.counters["beacons"] = static_cast<double>(n);
  state.SetItemsProcessed(static_cast<int64_t>(k));
}
BENCHMARK(BM_RangeUpdate)
    ->Arg(100)
    ->Arg(1000)
    ->Arg(10000)
    ->Arg(100000)
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace civnav::beacons::bench

BENCHMARK_MAIN();
