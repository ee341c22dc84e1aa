// civnav_score_tags LOG RESULTS_DIR: beacon-slam's tags.csv against the log's GT_TAG_POSES
// (tag_score.h), printed per method.
// civnav_score_tags --truth-map LOG OUT.csv [SIGMA_M]: the log's GT_BEACONS as a beacons.csv, the
// "saved map" of localization-only evaluations (default sigma 0.1 m).
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "tag_score.h"

int main(int argc, char** argv) {
  if (argc >= 4 && std::string(argv[1]) == "--truth-map") {
    try {
      const size_t n =
          civnav::bench::WriteTruthMap(argv[2], argv[3], argc > 4 ? std::atof(argv[4]) : 0.1);
      std::printf("%zu beacons of GT_BEACONS -> %s\n", n, argv[3]);
      return n > 0 ? 0 : 1;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s\n", e.what());
      return 1;
    }
  }
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s LOG.lcmlog RESULTS_DIR\n", argv[0]);
    return 2;
  }
  try {
    const civnav::bench::TagScores s = civnav::bench::ScoreTags(argv[1], argv[2]);
    if (s.map_fitted) {
      std::printf("map SE(2) fit to GT_BEACONS: rotation %.4f rad, translation (%.3f, %.3f) m\n",
                  s.map_fit.theta, s.map_fit.tx, s.map_fit.ty);
    }
    for (const auto& [name, t] : {std::make_pair("pf", s.pf), std::make_pair("toa", s.toa)}) {
      std::printf(
          "%-3s: %zu of %zu true poses estimated; RMSE %.3f m (max %.3f) truth frame, %.3f m "
          "(max %.3f) after the map's SE(2) fit\n",
          name, t.matched, t.truth, t.rms, t.max, t.rms_map_se2, t.max_map_se2);
    }
    size_t rows = 0;
    const double ate = civnav::bench::PathAteTruthFrame(argv[1], argv[2], &rows);
    std::printf("robot path: %zu rows, ATE %.3f m truth frame (GT_POSE, nearest in time)\n", rows,
                ate);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
