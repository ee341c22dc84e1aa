#include "civnav/eval/result_files.h"

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "civnav/core/csv.h"

namespace civnav::eval {

namespace {

std::string Where(const std::string& path, size_t line) {
  return path + ":" + std::to_string(line) + ": ";
}

// A number ("nan", "inf" allowed: strtod reads them) filling the whole field.
double Real(const std::string& s, const std::string& what, const std::string& where) {
  const char* b = s.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(b, &end);
  if (s.empty() || end == b || *end != '\0' || errno == ERANGE) {
    throw std::runtime_error(where + what + " '" + s + "' is not a number");
  }
  return v;
}

int64_t Integer(const std::string& s, const std::string& what, const std::string& where) {
  const char* b = s.c_str();
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(b, &end, 10);
  if (s.empty() || end == b || *end != '\0' || errno == ERANGE) {
    throw std::runtime_error(where + what + " '" + s + "' is not an integer");
  }
  return v;
}

// The columns `names` must open the header, in that order.
void ExpectHeader(const CsvReader& csv, const std::vector<std::string>& names) {
  const auto& h = csv.header();
  std::string want, got;
  for (size_t i = 0; i < names.size(); ++i) want += (i ? "," : "") + names[i];
  for (size_t i = 0; i < h.size(); ++i) got += (i ? "," : "") + h[i];
  for (size_t i = 0; i < names.size(); ++i) {
    if (i >= h.size() || h[i] != names[i]) {
      throw std::runtime_error(Where(csv.path(), 1) + "header '" + got + "' does not start with '" +
                               want + "'");
    }
  }
}

}  // namespace

std::vector<PlanarEstimate> ReadBeaconsCsv(const std::string& path) {
  CsvReader csv(path);
  ExpectHeader(csv, {"id", "x", "y"});
  const int sxx = csv.Column("sxx"), sxy = csv.Column("sxy"), syy = csv.Column("syy");
  if ((sxx < 0) != (sxy < 0) || (sxx < 0) != (syy < 0)) {
    throw std::runtime_error(Where(path, 1) + "header has some of sxx, sxy, syy but not all");
  }
  std::vector<PlanarEstimate> out;
  std::vector<std::string> f;
  while (csv.Next(&f)) {
    const std::string at = Where(path, csv.line());
    PlanarEstimate e;
    const int64_t id = Integer(f[0], "id", at);
    if (id < INT32_MIN || id > INT32_MAX) throw std::runtime_error(at + "id out of range");
    e.id = static_cast<int32_t>(id);
    e.x = Real(f[1], "x", at);
    e.y = Real(f[2], "y", at);
    if (sxx >= 0) {
      e.sxx = Real(f[static_cast<size_t>(sxx)], "sxx", at);
      e.sxy = Real(f[static_cast<size_t>(sxy)], "sxy", at);
      e.syy = Real(f[static_cast<size_t>(syy)], "syy", at);
    }
    out.push_back(e);
  }
  return out;
}

std::vector<PlanarEstimate> ReadTumPath(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path + " for reading");
  std::vector<PlanarEstimate> out;
  std::string line;
  size_t n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream s(line);
    std::vector<std::string> f;
    for (std::string w; s >> w;) f.push_back(w);
    const std::string at = Where(path, n);
    if (f.size() != 8) {
      throw std::runtime_error(at + "expected 8 fields (t x y z qx qy qz qw), found " +
                               std::to_string(f.size()));
    }
    static const char* const kNames[8] = {"t", "x", "y", "z", "qx", "qy", "qz", "qw"};
    double v[8];
    for (int i = 0; i < 8; ++i) {
      v[i] = Real(f[static_cast<size_t>(i)], kNames[i], at);
      if (!std::isfinite(v[i])) throw std::runtime_error(at + kNames[i] + " is not finite");
    }
    PlanarEstimate e;
    e.utime = static_cast<int64_t>(std::llround(v[0] * 1e6));
    e.id = -1;
    e.x = v[1];
    e.y = v[2];
    e.theta = 2 * std::atan2(v[6], v[7]);
    e.theta = std::remainder(e.theta, 2 * M_PI);
    if (!out.empty() && e.utime < out.back().utime) {
      throw std::runtime_error(at + "time goes backwards");
    }
    out.push_back(e);
  }
  return out;
}

std::vector<PlanarEstimate> ReadTagsCsv(const std::string& path,
                                        std::vector<std::string>* methods) {
  CsvReader csv(path);
  ExpectHeader(csv, {"utime", "tag", "x", "y", "sxx", "sxy", "syy"});
  const int method = csv.Column("method");
  if (methods) methods->clear();
  std::vector<PlanarEstimate> out;
  std::vector<std::string> f;
  while (csv.Next(&f)) {
    const std::string at = Where(path, csv.line());
    PlanarEstimate e;
    e.utime = Integer(f[0], "utime", at);
    const int64_t tag = Integer(f[1], "tag", at);
    if (tag < INT32_MIN || tag > INT32_MAX) throw std::runtime_error(at + "tag out of range");
    e.id = static_cast<int32_t>(tag);
    e.x = Real(f[2], "x", at);
    e.y = Real(f[3], "y", at);
    e.sxx = Real(f[4], "sxx", at);
    e.sxy = Real(f[5], "sxy", at);
    e.syy = Real(f[6], "syy", at);
    out.push_back(e);
    if (methods) methods->push_back(method >= 0 ? f[static_cast<size_t>(method)] : "");
  }
  return out;
}

}  // namespace civnav::eval
