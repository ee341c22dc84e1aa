// civnav-import: converts other tools' files into civnav messages (no config needed).
//
//   civnav-import FORMAT ARGS... --out URL|PATH [options]
//
// Each format lives in its own file (spots.cpp, ...) and is listed once in the table below; what
// they share (the output, argument parsing, the exit-status rule) is in importer.h. `--out` is a
// plain path or a `file://x.lcmlog?mode=w` URL, written as an LCM log whose event timestamps are
// the messages' utimes (so lcm-logplayer replays it at its own pace), or any other LCM URL
// (`udpm://...`), published to. Exit status: 0 done, 2 usage or start-up error, 1 failure while
// importing.
#include <iostream>
#include <string>
#include <vector>

#include "civnav/runtime/program.h"
#include "importer.h"

namespace civnav::import {

const std::vector<Importer>& Importers() {
  static const std::vector<Importer> table = {
      {"spots",
       "civnav-import spots FILE.csv --out URL|PATH [--channel NAME]\n"
       "  CSV with header utime,module,screen,laser,u_m,v_m[,sigma_m] -> laser_spots_t\n"
       "  (default channel CIVNAV_SPOTS)\n",
       ImportSpots},
      {"carmen",
       "civnav-import carmen LOG --out URL|PATH [--channel NAME] [--truth-channel NAME]\n"
       "                     [--flaser-max-range M]\n"
       "  CARMEN log (ROBOTLASER1, FLASER; VERTEX2 corrected poses) -> one range_profile_t per\n"
       "  laser record (default channel CIVNAV_RANGE_PROFILES, laser frame, beam index in column)\n"
       "  and the corrected laser poses as pose2d_t (default GT_LASER_POSE); FLASER max range\n"
       "  80 m unless given\n",
       ImportCarmen},
      {"images",
       "civnav-import images FOLDER_OR_FILES_OR_VIDEO... --out URL|PATH [--fps F]\n"
       "                     [--start-utime U] [--source NAME] [--channel NAME]\n"
       "                     [--decode true|false]\n"
       "  a folder (naturally sorted), image files (in the order given) or a video -> image_t,\n"
       "  utime = U + i*1e6/F (defaults 0 and 10 Hz), source NAME (default camera), each image's\n"
       "  file name in file_name; JPEG/PNG as they are (raw with --decode true), others raw\n"
       "  GRAY8/BGR8\n"
       "  (default channel CIVNAV_STRIPE_IMAGES)\n",
       ImportImages},
      {"plaza",
       "civnav-import plaza FOLDER --out URL|PATH [--initial-pose x,y,theta]\n"
       "                    [--degrade-odometry SEED]\n"
       "  CMU range-only data set (*_DR.txt, *_TD.txt, optional *_GT.txt, *_TL.txt) ->\n"
       "  odometry_t on CIVNAV_ODOMETRY, beacon_ranges_t on CIVNAV_BEACON_RANGES, ground truth\n"
       "  pose2d_t on GT_POSE and beacon_map_t on GT_BEACONS; odometry starts at the first\n"
       "  ground-truth pose unless --initial-pose is given; --degrade-odometry SEED degrades the\n"
       "  odometry (noise and a drifting heading bias, docs/beacons.md)\n",
       ImportPlaza},
      {"rawlog",
       "civnav-import rawlog FILE --out URL|PATH [--ground-truth FILE] [--initial-pose x,y,theta]\n"
       "                     [--degrade-odometry SEED]\n"
       "  MRPT rawlog -> odometry_t on CIVNAV_ODOMETRY (CActionRobotMovement2D or\n"
       "  CObservationOdometry), beacon_ranges_t on CIVNAV_BEACON_RANGES\n"
       "  (CObservationBeaconRanges), range_profile_t on CIVNAV_RANGE_PROFILES\n"
       "  (CObservation2DRangeScan: x = -r sin(a), z = r cos(a), beam index in column); the robot\n"
       "  starts at (0,0,0); zero or repeated stamps are restamped; --ground-truth: MRPT's\n"
       "  `id x y z` beacon file -> beacon_map_t on GT_BEACONS\n",
       ImportRawlog},
  };
  return table;
}

}  // namespace civnav::import

int main(int argc, char** argv) {
  using civnav::import::Importers;
  std::string usage = "Usage:\n";
  std::string known;
  for (const auto& imp : Importers()) {
    usage += std::string("  ") + imp.usage;
    known += (known.empty() ? "" : ", ") + std::string(imp.name);
  }
  usage +=
      "  --out is an LCM URL (file://x.lcmlog?mode=w, udpm://...) or a plain path (an LCM log)\n";
  if (argc >= 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
    std::cout << usage;
    return 0;
  }
  if (argc >= 2 && std::string(argv[1]) == "--version") {
    std::cout << "civnav-import " << civnav::runtime::Version() << "\n";
    return 0;
  }
  if (argc < 3) {
    std::cerr << usage;
    return 2;
  }
  const std::string format = argv[1];
  const std::vector<std::string> args(argv + 2, argv + argc);
  for (const auto& imp : Importers()) {
    if (format != imp.name) continue;
    try {
      return imp.run(args);
    } catch (const civnav::import::StartupError& e) {
      std::cerr << "civnav-import " << format << ": " << e.what() << "\n" << usage;
      return 2;
    } catch (const std::exception& e) {
      std::cerr << "civnav-import " << format << ": " << e.what() << "\n";
      return 1;
    }
  }
  std::cerr << "civnav-import: unknown format '" << format << "' (known: " << known << ")\n";
  return 2;
}
