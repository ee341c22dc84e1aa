// The solver's and the EKF's consistency test and outlier handling, measured: a seeded
// Monte-Carlo (tests/displacement/outlier_montecarlo.h) on clean frames and on frames with one
// coordinate off by 10..50 mm, for the paper's layout and for 3+3 lasers. Prints a Markdown table
// (docs/displacement.md).
//
//   build/bench/displacement/civnav_outlier_montecarlo [clean_frames outlier_frames seed]
#include <cstdio>
#include <cstdlib>
#include <string>

#include "outlier_montecarlo.h"

namespace mc = civnav::displacement::montecarlo;

namespace {

void Row(const char* who, mc::Layout layout, const char* kind, const mc::Counts& c) {
  const double n = c.frames;
  const bool clean = std::string(kind).find("clean") != std::string::npos;
  const std::string flagged =
      clean ? std::to_string(100.0 * c.flagged / n).substr(0, 6) + "%" : "-";
  std::printf("| %s | %s | %s | %d | %s | %.2f%% | %.2f%% | %.2f%% | %.2f%% | %d | %d | %s |\n",
              who, mc::Name(layout), kind, c.frames, flagged.c_str(), 100.0 * c.usable / n,
              100.0 * c.resolved / n, 100.0 * c.unresolved / n, 100.0 * c.other / n, c.missed,
              c.wrong_spot,
              c.usable ? (std::to_string(c.bad) + "/" + std::to_string(c.usable) + " = " +
                          std::to_string(100.0 * c.bad / c.usable).substr(0, 5) + "%")
                             .c_str()
                       : "-");
}

}  // namespace

int main(int argc, char** argv) {
  const int clean = argc > 1 ? std::atoi(argv[1]) : 200000;
  const int outlier = argc > 2 ? std::atoi(argv[2]) : 20000;
  const unsigned seed = argc > 3 ? static_cast<unsigned>(std::atoi(argv[3])) : 2026u;
  std::printf(
      "gate_probability 0.999 (nominal false-alarm rate 0.1%%), noise uniform +-1 mm "
      "unless said, seed %u\n\n",
      seed);
  std::printf(
      "| estimator | layout | frames | n | flagged (false alarm) | usable | resolved | "
      "unresolved | other | missed | wrong spot | usable beyond 99.9%% bound |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (mc::Layout layout : {mc::Layout::kPaper, mc::Layout::kThreePerStation}) {
    Row("solver", layout, "clean", mc::RunSolver(layout, false, clean, seed));
    Row("solver", layout, "one outlier", mc::RunSolver(layout, true, outlier, seed + 1));
    Row("EKF", layout, "clean", mc::RunEkf(layout, false, clean / 4, seed + 2));
    Row("EKF", layout, "one outlier", mc::RunEkf(layout, true, outlier, seed + 3));
  }
  // Below the targets' range: outliers of 2..10 mm, partly hidden in the noise.
  for (mc::Layout layout : {mc::Layout::kPaper, mc::Layout::kThreePerStation}) {
    Row("solver", layout, "one outlier, 2-10 mm",
        mc::RunSolver(layout, true, outlier, seed + 6, mc::Noise::kUniform, 0.002, 0.010));
    Row("EKF", layout, "one outlier, 2-10 mm",
        mc::RunEkf(layout, true, outlier, seed + 7, mc::Noise::kUniform, 0.002, 0.010));
  }
  // The test's size: with Gaussian noise of the same sigma a clean frame is flagged with
  // probability 1 - gate_probability (uniform noise has lighter tails, hence fewer alarms).
  for (mc::Layout layout : {mc::Layout::kPaper, mc::Layout::kThreePerStation}) {
    Row("solver", layout, "clean, Gaussian noise",
        mc::RunSolver(layout, false, clean, seed + 4, mc::Noise::kGaussian));
    Row("EKF", layout, "clean, Gaussian noise",
        mc::RunEkf(layout, false, clean / 4, seed + 5, mc::Noise::kGaussian));
  }
  return 0;
}
