#include "civnav/beacons/map_file.h"

#include <cmath>
#include <set>
#include <stdexcept>

#include <mrpt/io/CFileInputStream.h>
#include <mrpt/maps/CBeaconMap.h>
#include <mrpt/serialization/CArchive.h>

#include "civnav/core/csv.h"

namespace civnav::beacons {

namespace {

std::vector<KnownBeacon> ReadCsv(const std::string& path) {
  CsvReader csv(path);
  const char* names[] = {"id", "x", "y", "sxx", "sxy", "syy"};
  int col[6];
  for (int k = 0; k < 6; ++k) {
    col[k] = csv.Column(names[k]);
    if (col[k] < 0) throw std::runtime_error(path + ": no column '" + names[k] + "'");
  }
  std::vector<KnownBeacon> out;
  std::vector<std::string> f;
  while (csv.Next(&f)) {
    double v[6];
    for (int k = 0; k < 6; ++k) {
      const size_t c = static_cast<size_t>(col[k]);
      size_t used = 0;
      try {
        if (c >= f.size()) throw std::invalid_argument("missing");
        v[k] = std::stod(f[c], &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || (c < f.size() && used != f[c].size())) {
        throw std::runtime_error(path + ":" + std::to_string(csv.line()) + ": column '" + names[k] +
                                 "' is not a number");
      }
    }
    if (!(std::isfinite(v[1]) && std::isfinite(v[2]))) continue;  // still gathering
    KnownBeacon b;
    b.id = static_cast<int32_t>(v[0]);
    if (static_cast<double>(b.id) != v[0]) {
      throw std::runtime_error(path + ":" + std::to_string(csv.line()) + ": id is not an integer");
    }
    b.x = v[1], b.y = v[2], b.sxx = v[3], b.sxy = v[4], b.syy = v[5];
    out.push_back(b);
  }
  return out;
}

std::vector<KnownBeacon> ReadMrpt(const std::string& path) {
  mrpt::maps::CBeaconMap map;
  try {
    mrpt::io::CFileInputStream f;
    if (!f.open(path)) throw std::runtime_error("cannot open");
    auto arch = mrpt::serialization::archiveFrom(f);
    arch >> map;
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": not a readable mrpt::maps::CBeaconMap (" +
                             std::string(e.what()).substr(0, 200) + ")");
  }
  std::vector<KnownBeacon> out;
  for (const mrpt::maps::CBeacon& b : map) {
    if (b.m_typePDF != mrpt::maps::CBeacon::pdfGauss) {
      throw std::runtime_error(path + ": beacon " + std::to_string(b.m_ID) +
                               " is not Gaussian (only pdfGauss beacons are read)");
    }
    KnownBeacon k;
    k.id = static_cast<int32_t>(b.m_ID);
    k.x = b.m_locationGauss.mean.x();
    k.y = b.m_locationGauss.mean.y();
    k.sxx = b.m_locationGauss.cov(0, 0);
    k.sxy = b.m_locationGauss.cov(0, 1);
    k.syy = b.m_locationGauss.cov(1, 1);
    out.push_back(k);
  }
  return out;
}

}  // namespace

std::vector<KnownBeacon> LoadBeaconMap(const std::string& path, double sigma_floor_m) {
  const bool csv = path.size() >= 4 && path.compare(path.size() - 4, 4, ".csv") == 0;
  std::vector<KnownBeacon> out = csv ? ReadCsv(path) : ReadMrpt(path);
  if (out.empty()) throw std::runtime_error(path + ": no beacon with a position");
  std::set<int32_t> ids;
  const double floor2 = sigma_floor_m * sigma_floor_m;
  for (KnownBeacon& b : out) {
    if (!ids.insert(b.id).second) {
      throw std::runtime_error(path + ": beacon " + std::to_string(b.id) + " twice");
    }
    if (!(std::isfinite(b.x) && std::isfinite(b.y) && std::isfinite(b.sxx) &&
          std::isfinite(b.sxy) && std::isfinite(b.syy) && b.sxx >= 0 && b.syy >= 0)) {
      throw std::runtime_error(path + ": beacon " + std::to_string(b.id) +
                               ": non-finite position or invalid covariance");
    }
    b.sxx = std::max(b.sxx, floor2);
    b.syy = std::max(b.syy, floor2);
    if (b.sxx * b.syy <= b.sxy * b.sxy) b.sxy = 0.0;
  }
  return out;
}

}  // namespace civnav::beacons
