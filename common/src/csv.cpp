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
      table.columns = SplitFields(line);
      for (size_t j = 0; j < table.columns.size(); ++j) {
        if (table.columns[j].empty()) {
          throw Error(source + ":" + std::to_string(line_no) + ": header column " +
                      std::to_string(j + 1) + " has no name");
        }
        // A repeated name would make FindColumn pick one of two columns silently.
        for (size_t k = 0; k < j; ++k) {
          if (table.columns[k] == table.columns[j]) {
            throw Error(source + ":" + std::to_string(line_no) + ": header columns " +
                        std::to_string(k + 1) + " and " + std::to_string(j + 1) +
                        " are both named '" + table.columns[j] + "'");
          }
        }
      }
      have_header = true;
      continue;
    }
    const auto fields = SplitFields(line);
    if (fields.size() != table.columns.size()) {
      throw Error(source + ":" + std::to_string(line_no) + ": expected " +
                  std::to_string(table.columns.size()) + " fields, found " +
                  std::to_string(fields.size()));
    }
    std::vector<double> row(fields.size());
    for (size_t j = 0; j < fields.size(); ++j) {
      const std::string& f = fields[j];
      const auto where = [&] {
        return source + ":" + std::to_string(line_no) + ": column '" + table.columns[j] + "'";
      };
      if (f.empty()) {
        if (!options.allow_non_finite) throw Error(where() + " is empty");
        row[j] = std::nan("");
        continue;
      }
      // strtod accepts nan/inf spellings; from_chars for doubles is not in GCC 12's libstdc++
      // for every locale-free path we need, so strtod with an end-pointer check it is.
      errno = 0;
      char* end = nullptr;
      const double v = std::strtod(f.c_str(), &end);
      if (end != f.c_str() + f.size()) {
        throw Error(where() + ": '" + f + "' is not a number");
      }
      if (!std::isfinite(v) && !options.allow_non_finite) {
        throw Error(where() + " is not a finite number ('" + f + "')");
      }
      row[j] = v;
    }
    table.rows.push_back(std::move(row));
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
