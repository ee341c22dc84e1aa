#include "importer.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "civnav/runtime/program.h"

namespace civnav::import {

std::string Args::Get(const std::string& name, const std::string& fallback) const {
  const auto it = options.find(name);
  return it == options.end() ? fallback : it->second;
}

Args ParseArgs(const std::vector<std::string>& args, const std::vector<std::string>& with_value) {
  Args out;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a.size() > 2 && a.compare(0, 2, "--") == 0) {
      if (std::find(with_value.begin(), with_value.end(), a) == with_value.end()) {
        throw StartupError("unknown option '" + a + "'");
      }
      if (i + 1 >= args.size()) throw StartupError("option '" + a + "' needs a value");
      if (!out.options.emplace(a, args[i + 1]).second) {
        throw StartupError("option '" + a + "' given twice");
      }
      ++i;
    } else {
      out.positional.push_back(a);
    }
  }
  return out;
}

bool ParseInt(const std::string& s, long long* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  *v = std::strtoll(s.c_str(), &end, 10);
  return errno == 0 && end == s.c_str() + s.size();
}

bool ParseReal(const std::string& s, double* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  *v = std::strtod(s.c_str(), &end);
  return errno == 0 && end == s.c_str() + s.size() && std::isfinite(*v);
}

Output::Output(const std::string& target) {
  std::string path = target;
  std::string mode = "w";
  bool file_url = false;
  try {
    file_url = runtime::ParseFileOutputUrl(target, &path, &mode);
  } catch (const std::exception& e) {
    throw StartupError("cannot open output '" + target + "': " + e.what());
  }
  if (!file_url && target.find("://") != std::string::npos) {
    lcm_ = std::make_unique<lcm::LCM>(target);
    if (!lcm_->good()) throw StartupError("cannot open output LCM URL '" + target + "'");
  } else {
    log_ = std::make_unique<lcm::LogFile>(path, mode);
    if (!log_->good()) throw StartupError("cannot write output log file '" + path + "'");
  }
}

void Output::WriteEvent(const std::string& channel, int64_t utime) {
  lcm::LogEvent ev{};
  ev.timestamp = utime;
  ev.channel = channel;
  ev.datalen = static_cast<int32_t>(buffer_.size());
  ev.data = buffer_.data();
  if (log_->writeEvent(&ev) != 0) throw std::runtime_error("log write failed");
}

}  // namespace civnav::import
