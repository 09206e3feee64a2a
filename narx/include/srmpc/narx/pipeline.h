// The two end-to-end paths of the data-curation stage, as library calls the CLI wraps:
//   campaigns -> files (srmpc datagen), and
//   campaign folders or a user's CSV -> NARX-MISO data sets -> files (srmpc narx).
// Each returns an OutputSet (output_set.h) so that nothing is written until everything has
// been computed and checked.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "srmpc/narx/campaign.h"
#include "srmpc/narx/dataset.h"
#include "srmpc/narx/output_set.h"
#include "srmpc/narx/series_csv.h"

namespace srmpc::narx {

// Files of finished campaigns: "<name>/campaign.csv" and "<name>/campaign.json" each. Throws
// srmpc::Error (with the campaign's message) if a campaign did not succeed.
OutputSet CampaignFiles(const std::vector<Campaign>& campaigns);

// The series of a campaign held in memory (same values as reading its campaign.csv back).
// `inputs`/`outputs` are campaign.csv column names (default f_Hz,zc / H_m,qc_m3h).
TimeSeries CampaignSeries(const Campaign& campaign, const std::vector<std::string>& inputs,
                          const std::vector<std::string>& outputs);

// Campaign folders under `dir`: `dir` itself when it holds campaign.json, else its immediate
// subfolders that do, sorted by name. Throws srmpc::Error when there are none.
std::vector<std::filesystem::path> FindCampaignDirs(const std::filesystem::path& dir);

// campaign.json of a campaign folder, read strictly (docs/formats.md, "campaign.json"): the
// schema name and an integer version 1..kCampaignSchemaVersion, "campaign" (a non-empty name;
// the folder's name when absent), "num_samples" (an integer >= 1), "sample_time_s" (finite,
// > 0), "file" (a plain file name in the folder, default campaign.csv), "time_column" (non-empty,
// default t_s), "input_timing" (from_sample | until_sample), "seed" (unsigned), "samples" (when
// present equal to num_samples), "status" (when present "success"), "box" and "generator"
// (objects when present). Errors name the file and the field.
struct CampaignMeta {
  std::string name, file, time_column, producer;
  double sample_time_s = 0;
  InputTiming input_timing = InputTiming::kFromSample;
  std::uint64_t seed = 0;
  std::int64_t num_samples = 0;
  nlohmann::json box, generator;  // {} when absent
};
CampaignMeta CampaignMetaFromJson(const nlohmann::json& j, const std::string& source,
                                  const std::string& default_name);
// The series of the campaign folder `dir` (campaign.json and its CSV, with the given columns);
// throws srmpc::Error when the CSV's row count differs from num_samples.
TimeSeries ReadCampaignSeries(const std::filesystem::path& dir, const CampaignMeta& meta,
                              const std::vector<std::string>& inputs,
                              const std::vector<std::string>& outputs);

struct NarxRunOptions {
  DatasetOptions dataset;
  std::vector<std::string> inputs = {"f_Hz", "zc"};
  std::vector<std::string> outputs = {"H_m", "qc_m3h"};
  int threads = 0;  // TBB workers for campaign folders (0 = default); results do not depend on it
};

// Data sets from campaign folders: "<output>/..." for a single campaign folder, or
// "<campaign>/<output>/..." when `dir` holds several. *summary gets sizes per data set.
OutputSet DatasetsFromCampaignDirs(const std::filesystem::path& dir, const NarxRunOptions& options,
                                   nlohmann::json* summary = nullptr);

// Data sets from a user's CSV: "<output>/..." per output. The CSV options' inputs/outputs are
// used (NarxRunOptions::inputs/outputs are ignored here).
OutputSet DatasetsFromCsv(const std::filesystem::path& csv, const SeriesCsvOptions& csv_options,
                          const DatasetOptions& options, nlohmann::json* summary = nullptr);

}  // namespace srmpc::narx
