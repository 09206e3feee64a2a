// A strict reader for numeric CSV files with a header row. Every error names the file, the
// line (1-based, counting the header) and the column, so that a user can fix the input.
#pragma once

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "srmpc/common/error.h"
#include "srmpc/common/format.h"  // FormatNumber, used by every CSV writer

namespace srmpc {

struct CsvTable {
  std::string source;                     // file name, used in error messages
  std::vector<std::string> columns;       // header names, in file order
  std::vector<std::vector<double>> rows;  // rows[i][j]: data row i (file line i + 2), column j
  std::vector<int> line_numbers;          // file line of each data row (blank lines are skipped)

  // Index of a column, or -1.
  int FindColumn(const std::string& name) const;
  // Index of a column; throws srmpc::Error "FILE: missing column 'name'" when absent.
  int RequireColumn(const std::string& name) const;
  // Throws srmpc::Error naming file, line and column of the first NaN or Inf value.
  void RequireFinite() const;
};

struct CsvReadOptions {
  // Accept "nan", "inf" and empty fields (read as NaN) instead of failing at once. Callers that
  // accept them must check the values themselves (e.g. to reject NaN rows by row number).
  bool allow_non_finite = false;
};

// Reads a CSV file. Throws srmpc::Error when the file cannot be opened, a row has the wrong
// number of fields, or a field is not a number.
CsvTable ReadCsv(const std::filesystem::path& path, const CsvReadOptions& options = {});
// Same, from text already in memory; `source` names it in messages.
CsvTable ParseCsv(const std::string& text, const std::string& source,
                  const CsvReadOptions& options = {});

}  // namespace srmpc
