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
