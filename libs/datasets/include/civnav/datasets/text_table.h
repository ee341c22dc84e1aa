// Whitespace-separated text tables (the CMU range-only files, MRPT's ground-truth files): lines
// of blank- or tab-separated fields, blank lines and lines starting with `#` skipped, and every
// line that does not parse recorded with its file and line number.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace civnav::datasets {

/// A line that was skipped, with why.
struct Issue {
  std::string file;
  int line = 0;
  std::string reason;

  /// "FILE:LINE: REASON".
  std::string ToString() const;
};

/// Calls `on_fields(fields)` for every line of `path` that is neither blank nor a comment;
/// `on_fields` returns "" when it used the line, otherwise the reason it skipped it, which is
/// appended to `issues`. Throws std::runtime_error naming the file when it cannot be read.
void ForEachTextRow(const std::string& path, std::vector<Issue>* issues,
                    const std::function<std::string(const std::vector<std::string>&)>& on_fields);

/// The whole text as a finite number.
bool ParseFiniteReal(const std::string& s, double* v);

/// An integer, also when written as a number ("5.0000000000000000e+000").
bool ParseIntegral(const std::string& s, int* v);

/// Parses exactly `n` finite numbers into `out`; returns "" or the reason (naming `what`, the
/// expected columns).
std::string ParseRealFields(const std::vector<std::string>& fields, size_t n, const char* what,
                            double* out);

}  // namespace civnav::datasets
