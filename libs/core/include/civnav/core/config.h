// Strict INI configuration for every civnav program and library.
//
// The file syntax is MRPT's (mrpt::config::CConfigFileMemory underneath: `[section]`, `key =
// value`, whole-line `;`/`#` comments, `\` line continuation, `@define`, `${var}`, `$eval{}`,
// `$env{}`; section and key names are case-insensitive). On top of it this layer is strict:
//   - values are parsed completely ("5x" is not an integer, "nan" is not a finite number);
//   - a key repeated within a section is an error naming both lines;
//   - a line that is neither a comment, a section header nor `key = value` is an error;
//   - CheckAllUsed() turns every key never read, and every section never asked for, into an error.
// A trailing comment in a value starts at a `#` or `;` that begins the value or follows whitespace
// (`rcond = 0.5  # why` reads "0.5"; `a#b` stays "a#b"); MRPT also cuts a `//` that follows
// whitespace. Quotes are not special: a value is the text between `=` and the comment, trimmed.
//
// Every error is a ConfigError whose message is one line:
//   <file>: [<section>] <key>: <what>
// e.g. `solver.ini: [solver] max_iterations: "5x" is not an integer`.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace civnav {

/// A configuration error; what() is `<file>: [<section>] <key>: <what>` (the parts that are empty
/// are left out: `<file>: [<section>]: <what>`, `<file>: <what>`).
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string file, std::string section, std::string key, std::string what);
  const std::string& file() const { return file_; }
  const std::string& section() const { return section_; }
  const std::string& key() const { return key_; }
  /// The `<what>` part alone.
  const std::string& detail() const { return detail_; }

 private:
  std::string file_;
  std::string section_;
  std::string key_;
  std::string detail_;
};

/// An interval a number must lie in; infinite ends are always open. The default accepts any
/// finite number.
struct Bounds {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;
  bool max_exclusive = false;

  static Bounds Positive();                   ///< (0, inf)
  static Bounds NonNegative();                ///< [0, inf)
  static Bounds Between(double a, double b);  ///< [a, b]
  static Bounds Open(double a, double b);     ///< (a, b)

  bool Contains(double x) const;
  /// The interval as shown in messages: "(0, 1)", "[0, inf)", "(-inf, inf)".
  std::string ToString() const;
};

/// A parsed INI file that parses each value strictly and remembers which keys were read, so that a
/// program can reject typos (CheckAllUsed) once it has read everything it needs.
///
/// All getters are const and may be called through a const reference; the bookkeeping of used
/// keys is internal (and guarded by a mutex, so concurrent reads are safe). Getters without `Or`
/// throw "missing required key" when the key is absent; the `Or` variants return the fallback
/// (unchecked) when it is absent, but a key that is present is always parsed strictly.
/// A getter marks its key used and its section known, whether the key is present or not.
///
/// Every key a getter resolved is recorded with the value in effect and where it came from (a
/// file line, the getter's default, or an override such as a program option), so that a program
/// can write the configuration it actually ran with (Resolved()).
class Config {
 public:
  /// Reads and parses a file; errors name `path` as given. Throws ConfigError.
  static Config FromFile(const std::string& path);
  /// Parses `text`; errors name `name`. Throws ConfigError.
  static Config FromString(const std::string& text, const std::string& name = "<string>");

  Config(Config&&) noexcept;
  Config& operator=(Config&&) noexcept;
  Config(const Config&) = delete;
  Config& operator=(const Config&) = delete;
  ~Config();

  /// The file path (FromFile) or name (FromString) used in messages.
  const std::string& name() const;

  /// The bracketed sections, in file order, spelled as first written. Keys before the first
  /// section header belong to the section "" (not listed here).
  std::vector<std::string> Sections() const;
  bool HasSection(const std::string& section) const;
  /// The keys of a section in file order, as spelled in the file (empty if the section is absent).
  std::vector<std::string> Keys(const std::string& section) const;
  bool Has(const std::string& section, const std::string& key) const;
  /// The 1-based line of a key in the file, 0 if absent. Marks nothing.
  int Line(const std::string& section, const std::string& key) const;

  double GetDouble(const std::string& section, const std::string& key, const Bounds& b = {}) const;
  double GetDoubleOr(const std::string& section, const std::string& key, double fallback,
                     const Bounds& b = {}) const;

  int64_t GetInt(const std::string& section, const std::string& key,
                 int64_t min = std::numeric_limits<int64_t>::min(),
                 int64_t max = std::numeric_limits<int64_t>::max()) const;
  int64_t GetIntOr(const std::string& section, const std::string& key, int64_t fallback,
                   int64_t min = std::numeric_limits<int64_t>::min(),
                   int64_t max = std::numeric_limits<int64_t>::max()) const;

  /// true/false, yes/no, 1/0, case-insensitive.
  bool GetBool(const std::string& section, const std::string& key) const;
  bool GetBoolOr(const std::string& section, const std::string& key, bool fallback) const;

  /// A non-empty string (trimmed).
  std::string GetString(const std::string& section, const std::string& key) const;
  std::string GetStringOr(const std::string& section, const std::string& key,
                          const std::string& fallback) const;

  /// One of `allowed` (exact, case-sensitive match); the error lists the allowed values.
  std::string GetChoice(const std::string& section, const std::string& key,
                        const std::vector<std::string>& allowed) const;
  std::string GetChoiceOr(const std::string& section, const std::string& key,
                          const std::string& fallback,
                          const std::vector<std::string>& allowed) const;

  /// Numbers separated by whitespace and/or single commas ("1 2 3", "1, 2, 3"). `count` is the
  /// required number of them; 0 means one or more. Each must be finite and within `b`.
  std::vector<double> GetDoubles(const std::string& section, const std::string& key, size_t count,
                                 const Bounds& b = {}) const;
  std::vector<double> GetDoublesOr(const std::string& section, const std::string& key,
                                   const std::vector<double>& fallback, size_t count,
                                   const Bounds& b = {}) const;

  /// Throws ConfigError in the same format, for checks across keys done by callers
  /// (e.g. impossible geometry).
  [[noreturn]] void Fail(const std::string& section, const std::string& key,
                         const std::string& what) const;

  /// A section that may be absent or only partly read: CheckAllUsed ignores it entirely.
  void DeclareOptionalSection(const std::string& section) const;

  /// Sets `[section] key` from outside the file, e.g. a program option (`--seed 7` overriding
  /// `[scenario] seed`): getters parse `value` (strictly, as if it were in the file) in place of
  /// the file's value, errors about the key name `origin` instead of the file, and the key need
  /// not be in the file. An override that no getter reads is a CheckAllUsed error naming `origin`.
  void Override(const std::string& section, const std::string& key, const std::string& value,
                const std::string& origin);

  /// A key as a getter resolved it.
  struct ResolvedKey {
    std::string section;   ///< as spelled in the file, else as asked for
    std::string key;       ///< likewise
    std::string value;     ///< the value in effect, as text (a default formatted: "0.5", "true")
    std::string origin;    ///< "line 12", "default", or an override's origin ("--seed")
    std::string replaced;  ///< for an override of a key also in the file: "line 12", else empty
  };
  /// Every key resolved so far (present or defaulted), in the order first resolved.
  std::vector<ResolvedKey> Resolved() const;

  /// Loads the configuration file that `[section] key` names (a required key; a relative path is
  /// taken from this file's folder) and keeps it with this one, so that its resolved keys are
  /// part of what this configuration resolved (Referenced()). Each call loads the file anew.
  /// Throws ConfigError (naming the other file for its own errors).
  const Config& LoadReferenced(const std::string& section, const std::string& key) const;
  /// A configuration loaded through LoadReferenced, and the key that named it.
  struct Reference {
    std::string section;
    std::string key;
    const Config* config;
  };
  std::vector<Reference> Referenced() const;

  /// Throws for the first (in file order) section never asked for and not optional
  /// ("[name]: unknown section"), or key never read ("unknown key (typo?)").
  void CheckAllUsed() const;

 private:
  struct Impl;
  explicit Config(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace civnav
