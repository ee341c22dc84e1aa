// CSV tables with a header row: profiles, corners, beacons, per-step statistics.
//
// Writing: numbers in the shortest form that reads back to the same double (so a round trip is
// exact), non-finite ones as "nan", "inf", "-inf"; a string is quoted (with "" for a quote) only
// when it holds a comma, a quote or a line break. Lines end in "\n".
// Reading: RFC 4180 fields (quoted fields may hold commas, quotes and line breaks), "\n" or
// "\r\n" line ends, blank lines skipped; every row must have as many fields as the header.
#pragma once

#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

namespace civnav {

/// Writes a CSV file row by row. Throws std::runtime_error naming the path when the file cannot
/// be opened or written, and std::invalid_argument when a row's column count differs from the
/// header's.
class CsvWriter {
 public:
  /// Builds one row of mixed columns: `w.Begin().Int(utime).Str("converged").Real(x).End();`
  /// A builder that is dropped without End() writes nothing.
  class RowBuilder {
   public:
    RowBuilder& Int(int64_t v);
    RowBuilder& Real(double v);
    RowBuilder& Str(const std::string& v);
    /// Writes the row; throws std::invalid_argument if the column count is wrong.
    void End();

   private:
    friend class CsvWriter;
    explicit RowBuilder(CsvWriter* w) : writer_(w) {}
    void Add(const std::string& field);
    CsvWriter* writer_;
    std::string line_;
    size_t columns_ = 0;
    bool ended_ = false;
  };

  CsvWriter(const std::string& path, const std::vector<std::string>& header);
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;
  ~CsvWriter();  ///< flushes and closes, never throws

  /// A row of numbers only.
  void Row(const std::vector<double>& values);
  RowBuilder Begin() { return RowBuilder(this); }

  /// Flushes to the file; throws std::runtime_error on a write error.
  void Flush();
  void flush() { Flush(); }  ///< same as Flush(), with the std::ostream spelling

  const std::string& path() const { return path_; }
  size_t columns() const { return columns_; }
  /// Data rows written so far (not counting the header).
  uint64_t rows() const { return rows_; }

  /// Formatting used for fields, exposed for tests and for callers building text by hand.
  static std::string FormatReal(double v);
  static std::string Escape(const std::string& field);

 private:
  void WriteLine(const std::string& line, size_t columns);
  std::string path_;
  std::ofstream out_;
  size_t columns_;
  uint64_t rows_ = 0;
};

/// Reads a CSV file with a header row. Throws std::runtime_error naming the path (and line) when
/// the file cannot be opened, has no header, a row has the wrong number of fields or a quote is
/// not closed.
class CsvReader {
 public:
  explicit CsvReader(const std::string& path);

  /// Reads the next data row into *fields; false at the end of the file.
  bool Next(std::vector<std::string>* fields);
  /// 1-based line number (in the file) where the last row read starts; the header's after
  /// construction.
  size_t line() const { return line_; }
  const std::vector<std::string>& header() const { return header_; }
  /// Index of a header column, -1 if absent.
  int Column(const std::string& name) const;
  const std::string& path() const { return path_; }

 private:
  bool ReadRecord(std::vector<std::string>* fields);
  std::string path_;
  std::ifstream in_;
  std::vector<std::string> header_;
  size_t line_ = 0;       // start line of the last record
  size_t next_line_ = 1;  // line number of the next physical line to read
};

}  // namespace civnav
