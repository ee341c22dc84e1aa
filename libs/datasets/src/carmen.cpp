#include "civnav/datasets/carmen.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace civnav::datasets {

bool CarmenLaser::HasReturn(int beam) const {
  const double r = ranges_m[static_cast<size_t>(beam)];
  return std::isfinite(r) && r > 0 && r <= max_range_m;
}

int CarmenLaser::Returns() const {
  int n = 0;
  for (size_t i = 0; i < ranges_m.size(); ++i) n += HasReturn(static_cast<int>(i)) ? 1 : 0;
  return n;
}

Pose2 CarmenLog::CorrectedLaserPose(size_t i) const {
  return Compose(vertices.at(i), lasers.at(i).LaserOffset());
}

namespace {

// The fields of one record, read left to right; every failure names the field.
class Fields {
 public:
  Fields(const std::string& line, std::string where) : where_(std::move(where)) {
    std::istringstream s(line);
    std::string t;
    while (s >> t) tokens_.push_back(t);
  }
  const std::string& tag() const { return tokens_[0]; }
  size_t size() const { return tokens_.size(); }

  const std::string& Token(const char* what) {
    if (next_ >= tokens_.size()) Fail(std::string("ends before ") + what);
    return tokens_[next_++];
  }
  double Real(const char* what) {
    const std::string& t = Token(what);
    const double v = ParseReal(t);
    if (!std::isfinite(v)) Fail(std::string(what) + " '" + t + "' is not a finite number");
    return v;
  }
  // A range: NaN where the text is not a finite number (no return), and its decimals.
  double Range(int* decimals) {
    const std::string& t = Token("a range");
    const size_t dot = t.find('.');
    if (dot != std::string::npos) {
      size_t d = 0;
      while (dot + 1 + d < t.size() && t[dot + 1 + d] >= '0' && t[dot + 1 + d] <= '9') ++d;
      *decimals = static_cast<int>(d);
    } else {
      *decimals = 0;
    }
    const double v = ParseReal(t);
    return std::isfinite(v) ? v : std::numeric_limits<double>::quiet_NaN();
  }
  int Count(const char* what, int max) {
    const std::string& t = Token(what);
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(t.c_str(), &end, 10);
    if (errno != 0 || end == t.c_str() || *end != '\0' || v < 0 || v > max)
      Fail(std::string(what) + " '" + t + "' is not an integer in [0, " + std::to_string(max) +
           "]");
    return static_cast<int>(v);
  }
  Pose2 Pose(const char* what) {
    Pose2 p;
    p.x_m = Real(what);
    p.y_m = Real(what);
    p.theta_rad = Real(what);
    return p;
  }
  void End() {
    if (next_ != tokens_.size())
      Fail(std::to_string(tokens_.size() - next_) + " fields more than the record has");
  }
  [[noreturn]] void Fail(const std::string& why) const {
    throw std::runtime_error(where_ + ": " + tag() + ": " + why);
  }

 private:
  static double ParseReal(const std::string& t) {
    char* end = nullptr;
    const double v = std::strtod(t.c_str(), &end);
    if (end == t.c_str() || *end != '\0') return std::numeric_limits<double>::quiet_NaN();
    return v;
  }

  std::vector<std::string> tokens_;
  size_t next_ = 1;
  std::string where_;
};

constexpr int kMaxBeams = 100000;
constexpr int kMaxVertexId = 100000000;  // ids index laser records

void ReadRanges(Fields* f, int n, CarmenLaser* l) {
  l->ranges_m.resize(static_cast<size_t>(n));
  int decimals = 0;
  for (int i = 0; i < n; ++i) {
    int d = 0;
    l->ranges_m[static_cast<size_t>(i)] = f->Range(&d);
    decimals = std::max(decimals, d);
  }
  l->range_quantum_m = std::pow(10.0, -decimals);
}

CarmenLaser ReadRobotLaser1(Fields* f) {
  CarmenLaser l;
  l.kind = CarmenLaser::Kind::kRobotLaser1;
  f->Token("laser_type");
  l.start_angle_rad = f->Real("start_angle");
  f->Real("field_of_view");
  l.angular_resolution_rad = f->Real("angular_resolution");
  l.max_range_m = f->Real("maximum_range");
  if (!(l.max_range_m > 0)) f->Fail("maximum_range must be > 0");
  f->Real("accuracy");
  f->Token("remission_mode");
  ReadRanges(f, f->Count("num_readings", kMaxBeams), &l);
  const int remissions = f->Count("num_remissions", kMaxBeams);
  for (int i = 0; i < remissions; ++i) f->Token("a remission");
  l.laser = f->Pose("laser pose");
  l.robot = f->Pose("robot pose");
  for (const char* what : {"tv", "rv", "forward_safety_dist", "side_safety_dist", "turn_axis"})
    f->Real(what);
  l.timestamp_s = f->Real("timestamp");
  l.host = f->Token("host");
  l.logger_timestamp_s = f->Real("logger_timestamp");
  f->End();
  return l;
}

CarmenLaser ReadFlaser(Fields* f, const CarmenOptions& o) {
  CarmenLaser l;
  l.kind = CarmenLaser::Kind::kFlaser;
  const int n = f->Count("num_readings", kMaxBeams);
  ReadRanges(f, n, &l);
  l.start_angle_rad = -M_PI / 2;
  l.angular_resolution_rad = n < 2 ? 0 : (n % 2 == 1 ? M_PI / (n - 1) : M_PI / n);
  l.max_range_m = o.flaser_max_range_m;
  l.laser = f->Pose("laser pose");
  l.robot = f->Pose("robot pose");
  l.timestamp_s = f->Real("timestamp");
  l.host = f->Token("host");
  l.logger_timestamp_s = f->Real("logger_timestamp");
  f->End();
  return l;
}

}  // namespace

CarmenLog ReadCarmenLog(const std::string& path, const CarmenOptions& options) {
  if (!(options.flaser_max_range_m > 0))
    throw std::invalid_argument("ReadCarmenLog: flaser_max_range_m must be > 0");
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open '" + path + "': " + std::strerror(errno));
  CarmenLog log;
  std::vector<int> vertex_line;
  std::string text;
  int line = 0;
  while (std::getline(in, text)) {
    ++line;
    const std::string where = path + ":" + std::to_string(line);
    Fields f(text, where);
    if (f.size() == 0 || f.tag()[0] == '#') {
      ++log.other_records;
      continue;
    }
    if (f.tag() == "ROBOTLASER1" || f.tag() == "FLASER") {
      const bool rl = f.tag() == "ROBOTLASER1";
      CarmenLaser l = rl ? ReadRobotLaser1(&f) : ReadFlaser(&f, options);
      l.line = line;
      ++(rl ? log.robotlaser1 : log.flaser);
      log.lasers.push_back(std::move(l));
    } else if (f.tag() == "VERTEX2") {
      const int id = f.Count("id", kMaxVertexId);
      const Pose2 v = f.Pose("pose");
      f.End();
      if (static_cast<size_t>(id) >= log.vertices.size()) {
        log.vertices.resize(static_cast<size_t>(id) + 1);
        log.has_vertex.resize(static_cast<size_t>(id) + 1, false);
        vertex_line.resize(static_cast<size_t>(id) + 1, 0);
      }
      if (log.has_vertex[static_cast<size_t>(id)])
        f.Fail("id " + std::to_string(id) + " repeats the VERTEX2 of line " +
               std::to_string(vertex_line[static_cast<size_t>(id)]));
      log.vertices[static_cast<size_t>(id)] = v;
      log.has_vertex[static_cast<size_t>(id)] = true;
      vertex_line[static_cast<size_t>(id)] = line;
      ++log.vertex2;
    } else {
      ++log.other_records;
    }
  }
  if (in.bad()) throw std::runtime_error("error reading '" + path + "'");
  if (log.vertices.size() > log.lasers.size())
    throw std::runtime_error(path + ":" + std::to_string(vertex_line.back()) + ": VERTEX2 id " +
                             std::to_string(log.vertices.size() - 1) + " has no laser record (" +
                             std::to_string(log.lasers.size()) + " in the log)");
  if (!log.vertices.empty()) {
    log.vertices.resize(log.lasers.size());
    log.has_vertex.resize(log.lasers.size(), false);
  }
  return log;
}

}  // namespace civnav::datasets
