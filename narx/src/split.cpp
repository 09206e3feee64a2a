#include "srmpc/narx/split.h"

#include <algorithm>
#include <cmath>

#include "srmpc/common/error.h"
#include "srmpc/common/random.h"
#include "srmpc/common/validation.h"

namespace srmpc::narx {

const char* ToString(SplitMethod method) {
  return method == SplitMethod::kChronological ? "chrono" : "stratified";
}

SplitMethod ParseSplitMethod(const std::string& name) {
  if (name == "chrono") return SplitMethod::kChronological;
  if (name == "stratified") return SplitMethod::kStratified;
  throw Error("unknown split '" + name + "' (expected chrono or stratified)");
}

SplitOptions SplitOptions::Defaults(SplitMethod method) {
  SplitOptions o;
  o.method = method;
  if (method == SplitMethod::kStratified) {
    o.train = 0.8;
    o.validation = 0.2;
    o.test = 0.0;
  }
  return o;
}

bool SplitOptions::IsValid(std::string* error) const {
  const std::pair<const char*, double> fractions[] = {
      {"train", train}, {"validation", validation}, {"test", test}};
  for (const auto& [name, f] : fractions) {
    if (!(f >= 0 && f <= 1))
      return Fail(error, std::string("split.") + name + ": must be in [0, 1]");
  }
  if (!(train > 0)) return Fail(error, "split.train: must be > 0");
  if (std::abs(train + validation + test - 1.0) > 1e-9) {
    return Fail(error, "split.train + validation + test: must be 1 (got " +
                           std::to_string(train + validation + test) + ")");
  }
  if (bins < 1) return Fail(error, "split.bins: must be >= 1");
  return true;
}

Split MakeSplit(const NarxTable& table, const std::vector<std::string>& strata_columns,
                const SplitOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw Error(error);
  const int n = static_cast<int>(table.values.rows());
  Split s;
  if (options.method == SplitMethod::kChronological) {
    const int n_train = static_cast<int>(std::floor(n * options.train));
    const int n_val = std::min(n - n_train, static_cast<int>(std::floor(n * options.validation)));
    for (int r = 0; r < n; ++r) {
      (r < n_train ? s.train : r < n_train + n_val ? s.validation : s.test).push_back(r);
    }
    if (s.train.empty())
      throw Error("split: the training split is empty (" + std::to_string(n) + " rows)");
    return s;
  }

  // Stratum of each row: mixed-radix index over the binned stratification columns.
  std::vector<int> cols;
  for (const auto& name : strata_columns) {
    const int j = table.ColumnIndex(name);
    if (j < 0) throw Error("split: no column '" + name + "' to stratify on");
    cols.push_back(j);
  }
  s.stratum.assign(n, 0);
  int radix = 1;
  for (const int j : cols) {
    const double lo = table.values.col(j).minCoeff(), hi = table.values.col(j).maxCoeff();
    const double width = (hi - lo) / options.bins;
    for (int r = 0; r < n; ++r) {
      int b = width > 0 ? static_cast<int>((table.values(r, j) - lo) / width) : 0;
      b = std::clamp(b, 0, options.bins - 1);
      s.stratum[r] += radix * b;
    }
    radix *= options.bins;
  }
  s.num_strata = radix;
  std::vector<std::vector<int>> members(radix);
  for (int r = 0; r < n; ++r) members[s.stratum[r]].push_back(r);
  Rng rng(options.seed);
  for (auto& m : members) {
    rng.Shuffle(&m);
    const int size = static_cast<int>(m.size());
    const int n_train = static_cast<int>(std::lround(size * options.train));
    const int n_val =
        std::min(size - n_train, static_cast<int>(std::lround(size * options.validation)));
    for (int i = 0; i < size; ++i) {
      (i < n_train ? s.train : i < n_train + n_val ? s.validation : s.test).push_back(m[i]);
    }
  }
  std::sort(s.train.begin(), s.train.end());
  std::sort(s.validation.begin(), s.validation.end());
  std::sort(s.test.begin(), s.test.end());
  if (s.train.empty())
    throw Error("split: the training split is empty (" + std::to_string(n) + " rows)");
  return s;
}

}  // namespace srmpc::narx
