#include "srmpc/common/csv.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "srmpc/common/errno_text.h"
#include "srmpc/common/error.h"

namespace srmpc {
namespace {

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> SplitFields(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) fields.push_back(Trim(field));
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

}  // namespace

int CsvTable::FindColumn(const std::string& name) const {
  for (size_t j = 0; j < columns.size(); ++j) {
    if (columns[j] == name) return static_cast<int>(j);
  }
  return -1;
}

int CsvTable::RequireColumn(const std::string& name) const {
  const int j = FindColumn(name);
  if (j < 0) {
    std::string have;
    for (const auto& c : columns) have += (have.empty() ? "" : ",") + c;
    throw Error(source + ": missing column '" + name + "' (the header has: " + have + ")");
  }
  return j;
}

void CsvTable::RequireFinite() const {
  for (size_t i = 0; i < rows.size(); ++i) {
    for (size_t j = 0; j < rows[i].size(); ++j) {
      if (!std::isfinite(rows[i][j])) {
        throw Error(source + ":" + std::to_string(line_numbers[i]) + ": column '" + columns[j] +
                    "' is not a finite number");
      }
    }
  }
}

namespace {

// "<source>:<line>" for the messages of one line.
std::string Where(const std::string& source, int line_no) {
  return source + ":" + std::to_string(line_no);
}

// The header's column names; every name non-empty and unique (a repeated name would make
// FindColumn pick one of two columns silently).
std::vector<std::string> ParseHeader(const std::string& line, const std::string& where) {
  std::vector<std::string> columns = SplitFields(line);
  for (size_t j = 0; j < columns.size(); ++j) {
    if (columns[j].empty()) {
      throw Error(where + ": header column " + std::to_string(j + 1) + " has no name");
    }
    for (size_t k = 0; k < j; ++k) {
      if (columns[k] != columns[j]) continue;
      throw Error(where + ": header columns " + std::to_string(k + 1) + " and " +
                  std::to_string(j + 1) + " are both named '" + columns[j] + "'");
    }
  }
  return columns;
}

// One field of `column` as a number; `where` ("<source>:<line>") and the column name the field
// in the messages (built only on an error: this runs for every field of large files). An empty
// field is NaN when non-finite values are allowed.
double ParseField(const std::string& f, const std::string& where, const std::string& column,
                  const CsvReadOptions& options) {
  const auto field_name = [&] { return where + ": column '" + column + "'"; };
  if (f.empty()) {
    if (!options.allow_non_finite) throw Error(field_name() + " is empty");
    return std::nan("");
  }
  // strtod accepts nan/inf spellings; from_chars for doubles is not in GCC 12's libstdc++
  // for every locale-free path we need, so strtod with an end-pointer check it is.
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(f.c_str(), &end);
  if (end != f.c_str() + f.size()) throw Error(field_name() + ": '" + f + "' is not a number");
  if (!std::isfinite(v) && !options.allow_non_finite) {
    throw Error(field_name() + " is not a finite number ('" + f + "')");
  }
  return v;
}

// One data line as a row of columns.size() numbers.
std::vector<double> ParseRow(const std::string& line, const std::string& where,
                             const std::vector<std::string>& columns,
                             const CsvReadOptions& options) {
  const auto fields = SplitFields(line);
  if (fields.size() != columns.size()) {
    throw Error(where + ": expected " + std::to_string(columns.size()) + " fields, found " +
                std::to_string(fields.size()));
  }
  std::vector<double> row(fields.size());
  for (size_t j = 0; j < fields.size(); ++j) {
    row[j] = ParseField(fields[j], where, columns[j], options);
  }
  return row;
}

}  // namespace

CsvTable ParseCsv(const std::string& text, const std::string& source,
                  const CsvReadOptions& options) {
  CsvTable table;
  table.source = source;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (Trim(line).empty()) continue;
    if (!have_header) {
      if (!line.empty() && line.front() == '#') continue;  // leading comment lines
      table.columns = ParseHeader(line, Where(source, line_no));
      have_header = true;
      continue;
    }
    table.rows.push_back(ParseRow(line, Where(source, line_no), table.columns, options));
    table.line_numbers.push_back(line_no);
  }
  if (!have_header) throw Error(source + ": empty file (no header row)");
  return table;
}

CsvTable ReadCsv(const std::filesystem::path& path, const CsvReadOptions& options) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw Error("cannot read '" + path.string() + "': it is a directory");
  }
  errno = 0;
  std::ifstream in(path);
  if (!in) {
    const int e = errno;
    throw Error("cannot read '" + path.string() + "': " + ErrnoText(e, "open failed"));
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return ParseCsv(buffer.str(), path.string(), options);
}

}  // namespace srmpc
