// Train / validation / test partitions of a NARX table.
//   chronological: contiguous blocks in time order (default 50/25/25, the paper's
//     20,000/10,000/10,000): no row of a later split precedes a row of an earlier one.
//   stratified: rows are binned into input strata (equal-width bins of each stratification
//     column over its observed range, bins^columns strata), shuffled (seeded) inside each
//     stratum, and each stratum is cut by the fractions (default 80/20/0, the paper's
//     methodology), so every split keeps the input distribution. Rows keep time order inside
//     each split.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "srmpc/narx/narx_builder.h"

namespace srmpc::narx {

enum class SplitMethod { kChronological, kStratified };

const char* ToString(SplitMethod method);               // "chrono" / "stratified"
SplitMethod ParseSplitMethod(const std::string& name);  // throws srmpc::Error

struct SplitOptions {
  SplitMethod method = SplitMethod::kChronological;
  // Fractions of the rows, each in [0, 1], summing to 1 (within 1e-9), train > 0.
  double train = 0.5;
  double validation = 0.25;
  double test = 0.25;
  // Stratified only: bins per stratification column (>= 1) and the shuffle seed.
  int bins = 4;
  std::uint64_t seed = 1;

  // Defaults of a method: chrono 0.5/0.25/0.25, stratified 0.8/0.2/0.
  static SplitOptions Defaults(SplitMethod method);
  bool IsValid(std::string* error) const;
};

struct Split {
  std::vector<int> train, validation, test;  // row indices, ascending
  std::vector<int> stratum;                  // per row (stratified), empty for chrono
  int num_strata = 0;
};

// Chronological sizes: train = floor(n train), validation = floor(n validation), test = rest.
// Stratified: per stratum of size m, train = round(m train), validation = round(m validation)
// (capped), test = rest. `strata_columns` are column names of `table` (e.g. f_t0, zc_t0); they
// are ignored by the chronological split. Throws srmpc::Error for invalid options or columns.
Split MakeSplit(const NarxTable& table, const std::vector<std::string>& strata_columns,
                const SplitOptions& options);

}  // namespace srmpc::narx
