// Readers of the result files of beacon-slam and the tag filter, for civnav-eval and the benches:
//   beacons.csv  header `id,x,y,` then optional columns, among them `sxx,sxy,syy` (metres squared);
//                an unplaced beacon has x, y "nan" (read as such: ScoreMap counts it missing)
//   path.tum     TUM trajectory `t x y z qx qy qz qw` (t in seconds on the input's clock), blank
//                lines and `#` lines skipped; theta = 2 atan2(qz, qw)
//   tags.csv     header `utime,tag,x,y,sxx,sxy,syy` then optional columns; a `method` column
//                (beacon-slam: `pf` for the tag filter, `toa` for trilateration) is returned too
// Each throws std::runtime_error "FILE:LINE: reason" for a line that does not parse (a missing or
// non-numeric field, a wrong header), and naming the file when it cannot be read.
#pragma once

#include <string>
#include <vector>

#include "civnav/eval/planar.h"

namespace civnav::eval {

std::vector<PlanarEstimate> ReadBeaconsCsv(const std::string& path);  ///< id, x, y, covariance
std::vector<PlanarEstimate> ReadTumPath(const std::string& path);     ///< utime, x, y, theta; id -1
/// utime, id = tag, x, y, cov; `methods` (optional): each row's `method` field, "" without one.
std::vector<PlanarEstimate> ReadTagsCsv(const std::string& path,
                                        std::vector<std::string>* methods = nullptr);

}  // namespace civnav::eval
