// A saved beacon map for localization-only runs and the tag filter: the files beacon-slam writes,
// `beacons.csv` (columns id, x, y, sxx, sxy, syy by name; rows without a finite position, i.e.
// beacons still gathering, are skipped) or `beacons.mrpt` (a serialized mrpt::maps::CBeaconMap of
// Gaussian beacons; its z is ignored, the map is planar). The format is chosen by the extension
// (.csv, anything else MRPT).
#pragma once

#include <string>
#include <vector>

#include "civnav/beacons/tags.h"

namespace civnav::beacons {

/// Reads a saved map. Covariances are floored to sigma_floor_m^2 on the diagonal (a survey with
/// zero covariance stays usable). Throws std::runtime_error naming the file (and line) on a read
/// or parse error, a duplicate ID, or an empty map.
std::vector<KnownBeacon> LoadBeaconMap(const std::string& path, double sigma_floor_m);

}  // namespace civnav::beacons
