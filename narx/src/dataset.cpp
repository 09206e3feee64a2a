#include "srmpc/narx/dataset.h"

#include "srmpc/common/error.h"

namespace srmpc::narx {

bool DatasetOptions::IsValid(std::string* error) const {
  return narx.IsValid(error) && split.IsValid(error);
}

std::vector<Dataset> BuildDatasets(const TimeSeries& series, const DatasetOptions& options,
                                   const nlohmann::json& source) {
  std::string error;
  if (!options.IsValid(&error)) throw Error(error);
  series.Validate();
  std::vector<std::string> strata = options.strata_columns;
  if (strata.empty()) {
    for (const auto& u : series.inputs) strata.push_back(u.name + "_t0");
  }
  std::vector<Dataset> out;
  for (size_t i = 0; i < series.outputs.size(); ++i) {
    Dataset d;
    d.options = options;
    // At least one row per split fraction that is non-zero keeps every split usable.
    d.table = BuildNarxTable(series, static_cast<int>(i), options.narx, 3);
    d.split = MakeSplit(d.table, strata, options.split);
    d.scaler = Scaler::Fit(options.scaling, d.table, d.split.train);
    for (const auto* group : {&series.outputs, &series.inputs}) {
      for (const auto& v : *group) {
        SeriesVariable meta = v;
        meta.values.clear();
        d.variables.push_back(std::move(meta));
      }
    }
    for (const auto& y : series.outputs) d.output_names.push_back(y.name);
    d.sample_time_s = series.sample_time_s;
    d.input_timing = series.input_timing;
    d.source = source;
    out.push_back(std::move(d));
  }
  return out;
}

}  // namespace srmpc::narx
