// Profiles per second through features::Extractor, one thread, on the constructed room of the
// tests: a 640-column structured-light profile (back wall at 2 m) and a 361-beam lidar scan; and
// on the real scans of the Intel lab (180 beams, every one of the 2,672 in turn, with the noise
// model of config/corners_lidar.ini) when CIVNAV_DATA_DIR/scans/intel-lab.log is present; each also
// with the shipped config's options (*Shipped).
#include <benchmark/benchmark.h>

#include <fstream>

#include "civnav/core/config.h"
#include "civnav/datasets/carmen.h"
#include "civnav/features/config_io.h"
#include "civnav/features/extractor.h"
#include "rooms.h"

namespace civnav::features {
namespace {

// Extracts the profiles in turn; items = profiles.
void Run(benchmark::State& state, Extractor* ex,
         const std::vector<std::vector<ProfilePoint>>& profiles) {
  size_t i = 0, corners = 0;
  for (auto _ : state) {
    const Features f = ex->Extract(profiles[i++ % profiles.size()]);
    corners += f.corners.size();
    benchmark::DoNotOptimize(corners);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["corners_per_profile"] = double(corners) / state.iterations();
}

// A shipped config's settings (config/NAME).
CornerSettings Shipped(const char* name) {
  return LoadCornerSettings(Config::FromFile(std::string(CIVNAV_SOURCE_DIR) + "/config/" + name));
}

// 16 seeded structured-light profiles of the room with its back wall at 2 m.
std::vector<std::vector<ProfilePoint>> StripeProfiles() {
  const double d = 2.0;
  const testing::Room room{0.45 * d, d, 0.5 * d, 0.1 * d};
  std::vector<std::vector<ProfilePoint>> profiles;
  for (uint32_t seed = 1; seed <= 16; ++seed)
    profiles.push_back(testing::StripeProfile(room, 0.1, seed));
  return profiles;
}

// 16 seeded 361-beam lidar scans of the room, with the noise `m`.
std::vector<std::vector<ProfilePoint>> LidarScans(const NoiseModel& m) {
  std::vector<std::vector<ProfilePoint>> scans;
  for (uint32_t seed = 1; seed <= 16; ++seed)
    scans.push_back(testing::LidarScan(testing::Room(), m, seed));
  return scans;
}

void BM_StructuredLight640(benchmark::State& state) {
  Extractor ex(ExtractorOptions(), NoiseModel::StructuredLight(0.1, Eigen::Vector2d::Zero()));
  Run(state, &ex, StripeProfiles());
}
BENCHMARK(BM_StructuredLight640);

// The same profiles with the options of config/corners_sl.ini as shipped.
void BM_StructuredLight640Shipped(benchmark::State& state) {
  const CornerSettings s = Shipped("corners_sl.ini");
  Extractor ex(s.options, s.noise);
  Run(state, &ex, StripeProfiles());
}
BENCHMARK(BM_StructuredLight640Shipped);

void BM_Lidar361(benchmark::State& state) {
  const NoiseModel m = NoiseModel::Lidar(0.01, 0, 0.01);
  Extractor ex(ExtractorOptions(), m);
  Run(state, &ex, LidarScans(m));
}
BENCHMARK(BM_Lidar361);

// The same scans with the options of config/corners_lidar.ini as shipped (the scans' noise).
void BM_Lidar361Shipped(benchmark::State& state) {
  const NoiseModel m = NoiseModel::Lidar(0.01, 0, 0.01);
  Extractor ex(Shipped("corners_lidar.ini").options, m);
  Run(state, &ex, LidarScans(m));
}
BENCHMARK(BM_Lidar361Shipped);

// `shipped`: the options and noise of config/corners_lidar.ini (else the library's default
// options with that noise).
void IntelLab180(benchmark::State& state, bool shipped) {
  const std::string path = std::string(CIVNAV_DATA_DIR) + "/scans/intel-lab.log";
  if (!std::ifstream(path)) {
    state.SkipWithError((path + " is absent").c_str());
    return;
  }
  std::vector<std::vector<ProfilePoint>> scans;
  for (const datasets::CarmenLaser& l : datasets::ReadCarmenLog(path).lasers) {
    std::vector<ProfilePoint> points;  // the returns, as civnav-import carmen publishes them
    for (int b = 0; b < static_cast<int>(l.ranges_m.size()); ++b)
      if (l.HasReturn(b)) points.push_back(LidarPoint(l.ranges_m[b], l.Angle(b), b));
    scans.push_back(points);
  }
  const CornerSettings s = Shipped("corners_lidar.ini");
  Extractor ex(shipped ? s.options : ExtractorOptions(), s.noise);
  Run(state, &ex, scans);
}
void BM_IntelLab180(benchmark::State& state) { IntelLab180(state, false); }
void BM_IntelLab180Shipped(benchmark::State& state) { IntelLab180(state, true); }
BENCHMARK(BM_IntelLab180);
BENCHMARK(BM_IntelLab180Shipped);

}  // namespace
}  // namespace civnav::features

BENCHMARK_MAIN();
