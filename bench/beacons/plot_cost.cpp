// Plots the cost per range update against the number of beacons (docs/beacons.md).
// Usage: civnav_beacons_plot OUT.png BEACONS CPU_US [BEACONS CPU_US ...] [-- BEACONS CPU_US ...]
// (each "--" starts the series of another run).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include "civnav/plot/plot.h"

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: %s OUT.png BEACONS CPU_US [BEACONS CPU_US ...] [-- ...]\n",
                 argv[0]);
    return 2;
  }
  std::vector<civnav::plot::Series> runs(1);
  double ymax = 0.0;
  for (int i = 2; i < argc; ++i) {
    if (std::string(argv[i]) == "--") {
      runs.emplace_back();
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "%s: a beacon count without its time\n", argv[0]);
      return 2;
    }
    runs.back().x.push_back(std::log10(std::atof(argv[i])));
    runs.back().y.push_back(std::atof(argv[i + 1]));
    ymax = std::max(ymax, runs.back().y.back());
    ++i;
  }
  civnav::plot::Axes a;
  a.title = "beacon-slam: cost per range update against map size";
  a.xlabel = "log10(beacons in the map)";
  a.ylabel = "CPU us per update";
  a.ylim = std::make_pair(0.0, 1.3 * ymax);
  for (size_t r = 0; r < runs.size(); ++r) {
    runs[r].label = "run " + std::to_string(r + 1) + ": median of 5, 100 particles";
    runs[r].style = civnav::plot::Style::kLinePoints;
    a.series.push_back(runs[r]);
  }
  try {
    civnav::plot::SavePng(a, argv[1]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
