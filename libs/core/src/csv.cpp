#include "civnav/core/csv.h"

#include <charconv>
#include <cmath>
#include <stdexcept>

namespace civnav {

// ---------------------------------------------------------------------------------------------
std::string CsvWriter::FormatReal(double v) {
  if (std::isnan(v)) {
    return "nan";
  }
  if (std::isinf(v)) {
    return v > 0 ? "inf" : "-inf";
  }
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);  // shortest round-trip form
  return std::string(buf, r.ptr);
}

std::string CsvWriter::Escape(const std::string& field) {
  if (field.find_first_of(",\"\r\n") == std::string::npos) {
    return field;
  }
  std::string out = "\"";
  for (char c : field) {
    if (c == '"') {
      out += '"';
    }
    out += c;
  }
  out += '"';
  return out;
}

CsvWriter::CsvWriter(const std::string& path, const std::vector<std::string>& header)
    : path_(path),
      out_(path, std::ios::out | std::ios::trunc | std::ios::binary),
      columns_(header.size()) {
  if (!out_.is_open()) {
    throw std::runtime_error("cannot open " + path + " for writing");
  }
  if (header.empty()) {
    throw std::invalid_argument(path + ": CSV header has no columns");
  }
  std::string line;
  for (size_t i = 0; i < header.size(); ++i) {
    line += (i ? "," : "") + Escape(header[i]);
  }
  out_ << line << '\n';
  if (!out_) {
    throw std::runtime_error("cannot write to " + path);
  }
}

CsvWriter::~CsvWriter() {
  if (out_.is_open()) {
    out_.flush();
  }
}

void CsvWriter::WriteLine(const std::string& line, size_t columns) {
  if (columns != columns_) {
    throw std::invalid_argument(path_ + ": row " + std::to_string(rows_ + 1) + " has " +
                                std::to_string(columns) + " columns, the header has " +
                                std::to_string(columns_));
  }
  out_ << line << '\n';
  if (!out_) {
    throw std::runtime_error("cannot write to " + path_);
  }
  ++rows_;
}

void CsvWriter::Row(const std::vector<double>& values) {
  std::string line;
  for (size_t i = 0; i < values.size(); ++i) {
    line += (i ? "," : "") + FormatReal(values[i]);
  }
  WriteLine(line, values.size());
}

void CsvWriter::Flush() {
  out_.flush();
  if (!out_) {
    throw std::runtime_error("cannot write to " + path_);
  }
}

void CsvWriter::RowBuilder::Add(const std::string& field) {
  if (columns_ > 0) {
    line_ += ',';
  }
  line_ += field;
  ++columns_;
}

CsvWriter::RowBuilder& CsvWriter::RowBuilder::Int(int64_t v) {
  Add(std::to_string(v));
  return *this;
}

CsvWriter::RowBuilder& CsvWriter::RowBuilder::Real(double v) {
  Add(FormatReal(v));
  return *this;
}

CsvWriter::RowBuilder& CsvWriter::RowBuilder::Str(const std::string& v) {
  Add(Escape(v));
  return *this;
}

void CsvWriter::RowBuilder::End() {
  if (ended_) {
    throw std::logic_error(writer_->path_ + ": RowBuilder::End called twice");
  }
  ended_ = true;
  writer_->WriteLine(line_, columns_);
}

// ---------------------------------------------------------------------------------------------
CsvReader::CsvReader(const std::string& path) : path_(path), in_(path, std::ios::binary) {
  if (!in_.is_open()) {
    throw std::runtime_error("cannot open " + path + " for reading");
  }
  if (!ReadRecord(&header_)) {
    throw std::runtime_error(path + ": empty file, no header row");
  }
}

int CsvReader::Column(const std::string& name) const {
  for (size_t i = 0; i < header_.size(); ++i) {
    if (header_[i] == name) {
      return static_cast<int>(i);
    }
  }
  return -1;
}

bool CsvReader::Next(std::vector<std::string>* fields) {
  if (!ReadRecord(fields)) {
    return false;
  }
  if (fields->size() != header_.size()) {
    throw std::runtime_error(path_ + ":" + std::to_string(line_) + ": " +
                             std::to_string(fields->size()) + " fields, the header has " +
                             std::to_string(header_.size()));
  }
  return true;
}

bool CsvReader::ReadRecord(std::vector<std::string>* fields) {
  fields->clear();
  std::string line;
  // Skip blank lines.
  for (;;) {
    if (!std::getline(in_, line)) {
      return false;
    }
    if (!line.empty() && line.back() == '\r') {
      line.pop_back();
    }
    line_ = next_line_++;
    if (!line.empty()) {
      break;
    }
  }
  std::string field;
  size_t i = 0;
  for (;;) {
    field.clear();
    if (i < line.size() && line[i] == '"') {
      ++i;
      for (;;) {
        if (i >= line.size()) {
          // The quoted field goes on over a line break.
          std::string more;
          if (!std::getline(in_, more)) {
            throw std::runtime_error(path_ + ":" + std::to_string(line_) +
                                     ": quoted field is not closed");
          }
          ++next_line_;
          if (!more.empty() && more.back() == '\r') {
            more.pop_back();
          }
          field += '\n';
          line = more;
          i = 0;
          continue;
        }
        if (line[i] == '"') {
          if (i + 1 < line.size() && line[i + 1] == '"') {
            field += '"';
            i += 2;
            continue;
          }
          ++i;
          break;
        }
        field += line[i++];
      }
      if (i < line.size() && line[i] != ',') {
        throw std::runtime_error(path_ + ":" + std::to_string(next_line_ - 1) +
                                 ": unexpected character after a closing quote");
      }
    } else {
      const size_t comma = line.find(',', i);
      const size_t end = comma == std::string::npos ? line.size() : comma;
      field = line.substr(i, end - i);
      i = end;
    }
    fields->push_back(field);
    if (i >= line.size()) {
      break;
    }
    ++i;  // the comma
  }
  return true;
}

}  // namespace civnav
