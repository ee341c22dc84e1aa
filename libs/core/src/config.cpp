#include "civnav/core/config.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <system_error>
#include <utility>

#include <mrpt/config/CConfigFileMemory.h>

namespace civnav {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string Trim(const std::string& s) {
  const char* ws = " \t\r\n\f\v";
  const size_t b = s.find_first_not_of(ws);
  if (b == std::string::npos) {
    return "";
  }
  const size_t e = s.find_last_not_of(ws);
  return s.substr(b, e - b + 1);
}

std::string Lower(std::string s) {
  for (char& c : s) {
    if (c >= 'A' && c <= 'Z') {
      c = static_cast<char>(c - 'A' + 'a');
    }
  }
  return s;
}

bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

// A `#` or `;` that begins the value or follows whitespace starts a comment, and so does a `//`
// that follows whitespace (MRPT's own rule, applied again in case MRPT changes).
std::string StripComment(const std::string& v) {
  for (size_t i = 0; i < v.size(); ++i) {
    const bool after_space = i == 0 || IsSpace(v[i - 1]);
    if ((v[i] == '#' || v[i] == ';') && after_space) {
      return Trim(v.substr(0, i));
    }
    if (v[i] == '/' && i > 0 && IsSpace(v[i - 1]) && i + 1 < v.size() && v[i + 1] == '/') {
      return Trim(v.substr(0, i));
    }
  }
  return Trim(v);
}

std::string Quote(const std::string& s) { return "\"" + s + "\""; }

std::string FormatDouble(double x) {
  if (std::isinf(x)) {
    return x > 0 ? "inf" : "-inf";
  }
  if (std::isnan(x)) {
    return "nan";
  }
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof(buf), x);
  return std::string(buf, r.ptr);
}

// MRPT's exceptions span several lines ("==== MRPT exception ====\nMessage: ..."); keep the
// message line only.
std::string OneLine(const std::string& what) {
  const size_t m = what.find("Message:");
  std::string s = m == std::string::npos ? what : what.substr(m + 8);
  const size_t nl = s.find('\n');
  if (nl != std::string::npos) {
    s = s.substr(0, nl);
  }
  return Trim(s);
}

enum class NumberError { kNone, kSyntax, kNotFinite, kRange };

NumberError ParseDoubleStrict(const std::string& token, double* out) {
  std::string t = token;
  if (!t.empty() && t[0] == '+') {
    t.erase(0, 1);
    if (!t.empty() && t[0] == '-') {
      return NumberError::kSyntax;
    }
  }
  if (t.empty() || t[0] == '+' || IsSpace(t[0])) {
    return NumberError::kSyntax;
  }
  // from_chars has no hexadecimal in general format, and is locale-independent.
  double v = 0;
  const char* end = t.data() + t.size();
  const auto r = std::from_chars(t.data(), end, v, std::chars_format::general);
  if (r.ec == std::errc::result_out_of_range && r.ptr == end) {
    return NumberError::kRange;
  }
  if (r.ec != std::errc() || r.ptr != end) {
    return NumberError::kSyntax;
  }
  if (!std::isfinite(v)) {
    return NumberError::kNotFinite;
  }
  *out = v;
  return NumberError::kNone;
}

std::string FormatDoubles(const std::vector<double>& v) {
  std::string s;
  for (double x : v) {
    s += (s.empty() ? "" : " ") + FormatDouble(x);
  }
  return s;
}

std::string NumberMessage(NumberError e, const std::string& token) {
  switch (e) {
    case NumberError::kSyntax:
      return Quote(token) + " is not a number";
    case NumberError::kNotFinite:
      return Quote(token) + " is not a finite number";
    case NumberError::kRange:
      return Quote(token) + " is out of the range of a double";
    case NumberError::kNone:
      break;
  }
  return "";
}

std::string IntRange(int64_t min, int64_t max) {
  std::string s = min == std::numeric_limits<int64_t>::min() ? "(-inf" : "[" + std::to_string(min);
  s += ", ";
  s += max == std::numeric_limits<int64_t>::max() ? "inf)" : std::to_string(max) + "]";
  return s;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
ConfigError::ConfigError(std::string file, std::string section, std::string key, std::string what)
    : std::runtime_error([&] {
        std::string m = file + ": ";
        if (!section.empty()) {
          m += "[" + section + "]" + (key.empty() ? ": " : " ");
        }
        if (!key.empty()) {
          m += key + ": ";
        }
        return m + what;
      }()),
      file_(std::move(file)),
      section_(std::move(section)),
      key_(std::move(key)),
      detail_(std::move(what)) {}

// ---------------------------------------------------------------------------------------------
Bounds Bounds::Positive() { return Bounds{0.0, kInf, true, false}; }
Bounds Bounds::NonNegative() { return Bounds{0.0, kInf, false, false}; }
Bounds Bounds::Between(double a, double b) { return Bounds{a, b, false, false}; }
Bounds Bounds::Open(double a, double b) { return Bounds{a, b, true, true}; }

bool Bounds::Contains(double x) const {
  if (min_exclusive ? !(x > min) : !(x >= min)) {
    return false;
  }
  if (max_exclusive ? !(x < max) : !(x <= max)) {
    return false;
  }
  return true;
}

std::string Bounds::ToString() const {
  const bool lo_open = min_exclusive || std::isinf(min);
  const bool hi_open = max_exclusive || std::isinf(max);
  return std::string(lo_open ? "(" : "[") + FormatDouble(min) + ", " + FormatDouble(max) +
         (hi_open ? ")" : "]");
}

// ---------------------------------------------------------------------------------------------
struct Config::Impl {
  struct Entry {
    std::string key;  // as spelled
    size_t section;   // index into sections
    int line;         // 0 for a key that only an override set
    bool used = false;
    bool overridden = false;
    std::string override_value;
    std::string override_origin;
  };
  struct Section {
    std::string name;  // as first spelled
    int line;          // first header line, 0 for the top-level section ""
    bool known = false;
    std::vector<size_t> entries;
  };
  struct Item {  // a section header or a key, in file order
    bool is_section;
    size_t index;
  };

  std::string name;
  mrpt::config::CConfigFileMemory ini;
  std::vector<Section> sections;                                      // [0] is ""
  std::map<std::string, size_t> section_index;                        // lower-case name
  std::vector<Entry> entries;                                         // file order
  std::map<std::pair<std::string, std::string>, size_t> entry_index;  // lower-case names
  std::vector<Item> items;
  mutable std::mutex mu;
  std::set<std::string> optional;  // lower-case names
  std::vector<ResolvedKey> resolved;
  struct Referenced {
    std::string section, key;
    std::unique_ptr<Config> config;
  };
  std::vector<Referenced> referenced;
  std::map<std::pair<std::string, std::string>, size_t> resolved_index;  // lower-case names

  // An error about an overridden key names the override's origin instead of the file.
  [[noreturn]] void Fail(const std::string& section, const std::string& key,
                         const std::string& what) const {
    const auto e = entry_index.find({Lower(section), Lower(key)});
    if (e != entry_index.end() && entries[e->second].overridden) {
      throw ConfigError(entries[e->second].override_origin, section, key, what);
    }
    throw ConfigError(name, section, key, what);
  }

  // Records the first resolution of a key (mu held).
  void Record(const std::string& section, const std::string& key, const std::string& value,
              const std::string& origin, const std::string& replaced) {
    const auto [it, inserted] =
        resolved_index.emplace(std::make_pair(Lower(section), Lower(key)), resolved.size());
    if (inserted) {
      resolved.push_back(ResolvedKey{section, key, value, origin, replaced});
    }
  }

  // A getter fell back to its default (the key is absent).
  void Default(const std::string& section, const std::string& key, const std::string& value) {
    std::lock_guard<std::mutex> lock(mu);
    Record(section, key, value, "default", "");
  }
  [[noreturn]] void FailLine(int line, const std::string& what) const {
    throw ConfigError(name, "", "", "line " + std::to_string(line) + ": " + what);
  }

  void Scan(const std::string& text);
  void CrossCheck();

  // The value (comment stripped, trimmed) or false if absent; marks the key used and the
  // section known.
  bool Raw(const std::string& section, const std::string& key, std::string* value) {
    std::lock_guard<std::mutex> lock(mu);
    const std::string ls = Lower(section);
    const auto s = section_index.find(ls);
    if (s != section_index.end()) {
      sections[s->second].known = true;
    }
    const auto e = entry_index.find({ls, Lower(key)});
    if (e == entry_index.end()) {
      return false;
    }
    Entry& entry = entries[e->second];
    entry.used = true;
    const std::string& sec = sections[entry.section].name;
    const std::string line = entry.line > 0 ? "line " + std::to_string(entry.line) : "";
    if (entry.overridden) {
      *value = Trim(entry.override_value);
      Record(sec, entry.key, *value, entry.override_origin, line);
    } else {
      *value = StripComment(ini.read_string(section, key, ""));
      Record(sec, entry.key, *value, line, "");
    }
    return true;
  }

  std::string Required(const std::string& section, const std::string& key) {
    std::string v;
    if (!Raw(section, key, &v)) {
      Fail(section, key, "missing required key");
    }
    return v;
  }

  double ParseDouble(const std::string& section, const std::string& key, const std::string& v,
                     const Bounds& b) const {
    if (v.empty()) {
      Fail(section, key, "empty value (expected a number)");
    }
    double x = 0;
    const NumberError e = ParseDoubleStrict(v, &x);
    if (e != NumberError::kNone) {
      Fail(section, key, NumberMessage(e, v));
    }
    if (!b.Contains(x)) {
      Fail(section, key, v + " is out of range " + b.ToString());
    }
    return x;
  }

  int64_t ParseInt(const std::string& section, const std::string& key, const std::string& v,
                   int64_t min, int64_t max) const {
    if (v.empty()) {
      Fail(section, key, "empty value (expected an integer)");
    }
    std::string t = v;
    if (t[0] == '+') {
      t.erase(0, 1);
      if (!t.empty() && t[0] == '-') {
        t.clear();
      }
    }
    if (t.empty() || t[0] == '+') {
      Fail(section, key, Quote(v) + " is not an integer");
    }
    int64_t x = 0;
    const char* end = t.data() + t.size();
    const auto r = std::from_chars(t.data(), end, x, 10);
    if (r.ec == std::errc::result_out_of_range && r.ptr == end) {
      Fail(section, key, Quote(v) + " is out of the range of a 64-bit integer");
    }
    if (r.ec != std::errc() || r.ptr != end) {
      Fail(section, key, Quote(v) + " is not an integer");
    }
    if (x < min || x > max) {
      Fail(section, key, v + " is out of range " + IntRange(min, max));
    }
    return x;
  }

  bool ParseBool(const std::string& section, const std::string& key, const std::string& v) const {
    const std::string l = Lower(v);
    if (l == "true" || l == "yes" || l == "1") {
      return true;
    }
    if (l == "false" || l == "no" || l == "0") {
      return false;
    }
    if (v.empty()) {
      Fail(section, key, "empty value (expected true/false/yes/no/1/0)");
    }
    Fail(section, key, Quote(v) + " is not a boolean (expected true/false/yes/no/1/0)");
  }

  std::string ParseChoice(const std::string& section, const std::string& key, const std::string& v,
                          const std::vector<std::string>& allowed) const {
    if (allowed.empty()) {
      throw std::invalid_argument("Config::GetChoice: no allowed values");
    }
    for (const auto& a : allowed) {
      if (v == a) {
        return a;
      }
    }
    std::string list;
    for (const auto& a : allowed) {
      list += (list.empty() ? "" : ", ") + a;
    }
    if (v.empty()) {
      Fail(section, key, "empty value (expected one of: " + list + ")");
    }
    Fail(section, key, Quote(v) + " is not one of: " + list);
  }

  std::vector<double> ParseDoubles(const std::string& section, const std::string& key,
                                   const std::string& v, size_t count, const Bounds& b) const {
    // Tokens are separated by runs of whitespace holding at most one comma; no leading or
    // trailing comma.
    std::vector<std::string> tokens;
    size_t i = 0;
    bool pending_comma = false;
    while (i < v.size()) {
      size_t commas = 0;
      while (i < v.size() && (IsSpace(v[i]) || v[i] == ',')) {
        if (v[i] == ',') {
          ++commas;
        }
        ++i;
      }
      if (commas > 1) {
        Fail(section, key, "empty element (two commas in a row)");
      }
      if (commas == 1 && tokens.empty()) {
        Fail(section, key, "empty element (leading comma)");
      }
      pending_comma = commas == 1;
      if (i >= v.size()) {
        break;
      }
      const size_t start = i;
      while (i < v.size() && !IsSpace(v[i]) && v[i] != ',') {
        ++i;
      }
      tokens.push_back(v.substr(start, i - start));
      pending_comma = false;
    }
    if (pending_comma) {
      Fail(section, key, "empty element (trailing comma)");
    }
    if (count == 0 && tokens.empty()) {
      Fail(section, key, "expected one or more numbers, got 0");
    }
    if (count != 0 && tokens.size() != count) {
      Fail(section, key,
           "expected " + std::to_string(count) + (count == 1 ? " number" : " numbers") + ", got " +
               std::to_string(tokens.size()));
    }
    std::vector<double> out;
    out.reserve(tokens.size());
    for (size_t k = 0; k < tokens.size(); ++k) {
      const std::string prefix = "element " + std::to_string(k + 1) + ": ";
      double x = 0;
      const NumberError e = ParseDoubleStrict(tokens[k], &x);
      if (e != NumberError::kNone) {
        Fail(section, key, prefix + NumberMessage(e, tokens[k]));
      }
      if (!b.Contains(x)) {
        Fail(section, key, prefix + tokens[k] + " is out of range " + b.ToString());
      }
      out.push_back(x);
    }
    return out;
  }
};

// Our own pass over the text, mirroring MRPT's INI grammar, for what MRPT does not tell: the line
// of every key, repeated keys (MRPT keeps the last silently) and lines it ignores silently.
void Config::Impl::Scan(const std::string& text_in) {
  std::string text = text_in;
  if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) {
    text.erase(0, 3);
  }

  sections.push_back(Section{"", 0, false, {}});
  section_index[""] = 0;
  size_t current = 0;

  size_t pos = 0;
  int line_no = 0;
  while (pos < text.size()) {
    // One logical line: physical lines joined while they end in a backslash (as MRPT does).
    std::string line;
    const int first_line = line_no + 1;
    for (;;) {
      size_t nl = text.find('\n', pos);
      if (nl == std::string::npos) {
        nl = text.size();
      }
      std::string phys = text.substr(pos, nl - pos);
      pos = nl + 1;
      ++line_no;
      if (!phys.empty() && phys.back() == '\r') {
        phys.pop_back();
      }
      if (!phys.empty() && phys.back() == '\\' && pos < text.size()) {
        phys.pop_back();
        line += phys;
        continue;
      }
      line += phys;
      break;
    }

    const std::string t = Trim(line);
    if (t.empty() || t[0] == ';' || t[0] == '#') {
      continue;
    }
    if (t.compare(0, 7, "@define") == 0) {
      continue;  // MRPT preprocessor variable
    }
    if (t[0] == '[') {
      const size_t close = t.find(']');
      if (close == std::string::npos) {
        FailLine(first_line, "unterminated section header " + t);
      }
      const std::string rest = Trim(t.substr(close + 1));
      if (!rest.empty() && rest[0] != ';' && rest[0] != '#') {
        FailLine(first_line, "unexpected text after section header: " + Quote(rest));
      }
      const std::string sec = Trim(t.substr(1, close - 1));
      if (sec.empty()) {
        FailLine(first_line, "empty section name");
      }
      const auto [it, inserted] = section_index.emplace(Lower(sec), sections.size());
      if (inserted) {
        sections.push_back(Section{sec, first_line, false, {}});
      }
      current = it->second;
      items.push_back(Item{true, current});
      continue;
    }
    const size_t eq = t.find('=');
    if (eq == std::string::npos) {
      FailLine(first_line, "expected \"key = value\" or \"[section]\", got " + Quote(t) +
                               (current == 0 ? "" : " in [" + sections[current].name + "]"));
    }
    const std::string key = Trim(t.substr(0, eq));
    if (key.empty()) {
      FailLine(first_line, "missing key name before \"=\"");
    }
    const auto [it, inserted] = entry_index.emplace(
        std::make_pair(Lower(sections[current].name), Lower(key)), entries.size());
    if (!inserted) {
      Fail(sections[current].name, key,
           "repeated key (lines " + std::to_string(entries[it->second].line) + " and " +
               std::to_string(first_line) + ")");
    }
    entries.push_back(Entry{key, current, first_line, false, false, "", ""});
    sections[current].entries.push_back(it->second);
    items.push_back(Item{false, it->second});
  }
}

// The scan and MRPT must agree on the set of keys; if not, the file uses syntax this layer does
// not understand, and guessing would defeat its purpose.
void Config::Impl::CrossCheck() {
  std::vector<std::string> secs;
  ini.getAllSections(secs);
  for (const auto& s : secs) {
    std::vector<std::string> keys;
    ini.getAllKeys(s, keys);
    for (const auto& k : keys) {
      if (entry_index.count({Lower(s), Lower(k)}) == 0) {
        Fail(s, k, "key read by MRPT but not by civnav's line scan (unsupported syntax)");
      }
    }
  }
  for (const auto& e : entries) {
    const std::string& s = sections[e.section].name;
    std::vector<std::string> keys;
    ini.getAllKeys(s, keys);
    bool found = false;
    for (const auto& k : keys) {
      found = found || Lower(k) == Lower(e.key);
    }
    if (!found) {
      Fail(s, e.key,
           "line " + std::to_string(e.line) + ": key not read by MRPT (unsupported syntax)");
    }
  }
}

// ---------------------------------------------------------------------------------------------
Config::Config(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Config::Config(Config&&) noexcept = default;
Config& Config::operator=(Config&&) noexcept = default;
Config::~Config() = default;

Config Config::FromFile(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    throw ConfigError(path, "", "", std::string("cannot open file: ") + std::strerror(errno));
  }
  std::string text;
  char buf[65536];
  for (;;) {
    const size_t n = std::fread(buf, 1, sizeof(buf), f);
    text.append(buf, n);
    if (n < sizeof(buf)) {
      break;
    }
  }
  const bool failed = std::ferror(f) != 0;
  const int err = errno;
  std::fclose(f);
  if (failed) {
    throw ConfigError(path, "", "", std::string("cannot read file: ") + std::strerror(err));
  }
  return FromString(text, path);
}

Config Config::FromString(const std::string& text, const std::string& name) {
  auto impl = std::make_unique<Impl>();
  impl->name = name;
  impl->Scan(text);
  try {
    impl->ini.setContent(text);
  } catch (const std::exception& e) {
    throw ConfigError(name, "", "", OneLine(e.what()));
  }
  impl->CrossCheck();
  return Config(std::move(impl));
}

const std::string& Config::name() const { return impl_->name; }

std::vector<std::string> Config::Sections() const {
  std::vector<std::string> out;
  for (size_t i = 1; i < impl_->sections.size(); ++i) {
    out.push_back(impl_->sections[i].name);
  }
  return out;
}

bool Config::HasSection(const std::string& section) const {
  const auto it = impl_->section_index.find(Lower(section));
  if (it == impl_->section_index.end()) {
    return false;
  }
  return it->second != 0 || !impl_->sections[0].entries.empty();
}

std::vector<std::string> Config::Keys(const std::string& section) const {
  std::vector<std::string> out;
  const auto it = impl_->section_index.find(Lower(section));
  if (it == impl_->section_index.end()) {
    return out;
  }
  for (size_t e : impl_->sections[it->second].entries) {
    out.push_back(impl_->entries[e].key);
  }
  return out;
}

bool Config::Has(const std::string& section, const std::string& key) const {
  return impl_->entry_index.count({Lower(section), Lower(key)}) != 0;
}

int Config::Line(const std::string& section, const std::string& key) const {
  const auto it = impl_->entry_index.find({Lower(section), Lower(key)});
  return it == impl_->entry_index.end() ? 0 : impl_->entries[it->second].line;
}

double Config::GetDouble(const std::string& section, const std::string& key,
                         const Bounds& b) const {
  return impl_->ParseDouble(section, key, impl_->Required(section, key), b);
}

double Config::GetDoubleOr(const std::string& section, const std::string& key, double fallback,
                           const Bounds& b) const {
  std::string v;
  if (!impl_->Raw(section, key, &v)) {
    impl_->Default(section, key, FormatDouble(fallback));
    return fallback;
  }
  return impl_->ParseDouble(section, key, v, b);
}

int64_t Config::GetInt(const std::string& section, const std::string& key, int64_t min,
                       int64_t max) const {
  return impl_->ParseInt(section, key, impl_->Required(section, key), min, max);
}

int64_t Config::GetIntOr(const std::string& section, const std::string& key, int64_t fallback,
                         int64_t min, int64_t max) const {
  std::string v;
  if (!impl_->Raw(section, key, &v)) {
    impl_->Default(section, key, std::to_string(fallback));
    return fallback;
  }
  return impl_->ParseInt(section, key, v, min, max);
}

bool Config::GetBool(const std::string& section, const std::string& key) const {
  return impl_->ParseBool(section, key, impl_->Required(section, key));
}

bool Config::GetBoolOr(const std::string& section, const std::string& key, bool fallback) const {
  std::string v;
  if (!impl_->Raw(section, key, &v)) {
    impl_->Default(section, key, fallback ? "true" : "false");
    return fallback;
  }
  return impl_->ParseBool(section, key, v);
}

std::string Config::GetString(const std::string& section, const std::string& key) const {
  std::string v = impl_->Required(section, key);
  if (v.empty()) {
    Fail(section, key, "empty value");
  }
  return v;
}

std::string Config::GetStringOr(const std::string& section, const std::string& key,
                                const std::string& fallback) const {
  std::string v;
  if (!impl_->Raw(section, key, &v)) {
    impl_->Default(section, key, fallback);
    return fallback;
  }
  if (v.empty()) {
    Fail(section, key, "empty value");
  }
  return v;
}

std::string Config::GetChoice(const std::string& section, const std::string& key,
                              const std::vector<std::string>& allowed) const {
  return impl_->ParseChoice(section, key, impl_->Required(section, key), allowed);
}

std::string Config::GetChoiceOr(const std::string& section, const std::string& key,
                                const std::string& fallback,
                                const std::vector<std::string>& allowed) const {
  std::string v;
  if (!impl_->Raw(section, key, &v)) {
    impl_->Default(section, key, fallback);
    return fallback;
  }
  return impl_->ParseChoice(section, key, v, allowed);
}

std::vector<double> Config::GetDoubles(const std::string& section, const std::string& key,
                                       size_t count, const Bounds& b) const {
  return impl_->ParseDoubles(section, key, impl_->Required(section, key), count, b);
}

std::vector<double> Config::GetDoublesOr(const std::string& section, const std::string& key,
                                         const std::vector<double>& fallback, size_t count,
                                         const Bounds& b) const {
  std::string v;
  if (!impl_->Raw(section, key, &v)) {
    impl_->Default(section, key, FormatDoubles(fallback));
    return fallback;
  }
  return impl_->ParseDoubles(section, key, v, count, b);
}

void Config::Fail(const std::string& section, const std::string& key,
                  const std::string& what) const {
  impl_->Fail(section, key, what);
}

void Config::DeclareOptionalSection(const std::string& section) const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->optional.insert(Lower(section));
}

void Config::Override(const std::string& section, const std::string& key, const std::string& value,
                      const std::string& origin) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  Impl& m = *impl_;
  const std::string ls = Lower(section);
  auto s = m.section_index.find(ls);
  if (s == m.section_index.end()) {
    s = m.section_index.emplace(ls, m.sections.size()).first;
    m.sections.push_back(Impl::Section{section, 0, false, {}});
  }
  auto e = m.entry_index.find({ls, Lower(key)});
  if (e == m.entry_index.end()) {
    e = m.entry_index.emplace(std::make_pair(ls, Lower(key)), m.entries.size()).first;
    m.entries.push_back(Impl::Entry{key, s->second, 0, false, false, "", ""});
    m.sections[s->second].entries.push_back(e->second);
    m.items.push_back(Impl::Item{false, e->second});
  }
  Impl::Entry& entry = m.entries[e->second];
  entry.overridden = true;
  entry.override_value = value;
  entry.override_origin = origin;
}

const Config& Config::LoadReferenced(const std::string& section, const std::string& key) const {
  std::filesystem::path path = GetString(section, key);
  if (path.is_relative()) {
    path = std::filesystem::path(impl_->name).parent_path() / path;
  }
  auto child = std::make_unique<Config>(FromFile(path.string()));
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->referenced.push_back(Impl::Referenced{section, key, std::move(child)});
  return *impl_->referenced.back().config;
}

std::vector<Config::Reference> Config::Referenced() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  std::vector<Reference> out;
  for (const auto& r : impl_->referenced) {
    out.push_back(Reference{r.section, r.key, r.config.get()});
  }
  return out;
}

std::vector<Config::ResolvedKey> Config::Resolved() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->resolved;
}

void Config::CheckAllUsed() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  const Impl& m = *impl_;
  for (const auto& item : m.items) {
    if (item.is_section) {
      const auto& s = m.sections[item.index];
      if (!s.known && m.optional.count(Lower(s.name)) == 0) {
        m.Fail(s.name, "", "unknown section");
      }
      continue;
    }
    const auto& e = m.entries[item.index];
    const auto& s = m.sections[e.section];
    if (e.overridden && !e.used) {
      throw ConfigError(e.override_origin, s.name, e.key,
                        "set on the command line but never read by the program");
    }
    if (e.used || m.optional.count(Lower(s.name)) != 0) {
      continue;
    }
    if (e.key.compare(0, 2, "//") == 0) {
      m.Fail(s.name, e.key,
             "unknown key (\"//\" does not start a comment line; use \";\" or \"#\")");
    }
    m.Fail(s.name, e.key, "unknown key (typo?)");
  }
}

}  // namespace civnav
