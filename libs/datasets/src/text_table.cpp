#include "civnav/datasets/text_table.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace civnav::datasets {

std::string Issue::ToString() const { return file + ":" + std::to_string(line) + ": " + reason; }

void ForEachTextRow(const std::string& path, std::vector<Issue>* issues,
                    const std::function<std::string(const std::vector<std::string>&)>& on_fields) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open '" + path + "': " + std::strerror(errno));
  std::string line;
  int number = 0;
  std::vector<std::string> fields;
  while (std::getline(in, line)) {
    ++number;
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    fields.clear();
    std::istringstream ss(line);
    std::string f;
    while (ss >> f) fields.push_back(f);
    const std::string why = on_fields(fields);
    if (!why.empty() && issues) issues->push_back({path, number, why});
  }
  if (in.bad()) throw std::runtime_error("error reading '" + path + "'");
}

bool ParseFiniteReal(const std::string& s, double* v) {
  char* end = nullptr;
  errno = 0;
  *v = std::strtod(s.c_str(), &end);
  return !s.empty() && errno == 0 && end == s.c_str() + s.size() && std::isfinite(*v);
}

bool ParseIntegral(const std::string& s, int* v) {
  double d = 0;
  if (!ParseFiniteReal(s, &d) || d != std::floor(d) || std::fabs(d) > 2147483647.0) return false;
  *v = static_cast<int>(d);
  return true;
}

std::string ParseRealFields(const std::vector<std::string>& fields, size_t n, const char* what,
                            double* out) {
  if (fields.size() != n) {
    return "expected " + std::to_string(n) + " fields (" + what + "), got " +
           std::to_string(fields.size());
  }
  for (size_t i = 0; i < n; ++i) {
    if (!ParseFiniteReal(fields[i], &out[i])) {
      return "field " + std::to_string(i + 1) + " '" + fields[i] + "' is not a finite number";
    }
  }
  return "";
}

}  // namespace civnav::datasets
