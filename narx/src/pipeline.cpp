#include "srmpc/narx/pipeline.h"

#include <algorithm>
#include <limits>
#include <optional>

#include <tbb/task_arena.h>

#include "srmpc/common/error.h"
#include "srmpc/common/format.h"
#include "srmpc/common/json_io.h"
#include "srmpc/common/parallel.h"
#include "srmpc/narx/dataset_io.h"

namespace srmpc::narx {
namespace fs = std::filesystem;
namespace {

// Provenance copied from campaign.json into each data set's "source": an object member, {} when
// absent.
nlohmann::json ObjectOrEmpty(const JsonReader& in, const std::string& key) {
  const std::optional<JsonReader> o = in.OptionalObject(key);
  return o ? o->json() : nlohmann::json::object();
}

constexpr std::int64_t kMaxSamples =
    std::numeric_limits<int>::max();  // TimeSeries::size() is an int

double CampaignColumn(const CampaignSample& s, const std::string& column) {
  if (column == "t_s") return s.t_s;
  if (column == "f_Hz") return s.u.f_Hz;
  if (column == "zc") return s.u.zc;
  if (column == "pm_Pa") return s.d.pm_Pa;
  if (column == "pr_Pa") return s.d.pr_Pa;
  if (column == "H_m") return s.y.H_m;
  if (column == "qc_m3h") return s.y.qc_m3h;
  if (column == "p_in_Pa") return s.y.p_in_Pa;
  if (column == "p_c_Pa") return s.y.p_c_Pa;
  if (column == "h_m") return s.y.h_m;
  if (column == "q_m_m3s") return s.y.q_m_m3s;
  if (column == "p_bh_Pa") return s.y.p_bh_Pa;
  if (column == "H_true_m") return s.y_true.H_m;
  if (column == "qc_true_m3h") return s.y_true.qc_m3h;
  throw Error("campaign: no column '" + column + "'");
}

nlohmann::json SizesJson(const std::vector<Dataset>& sets) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& d : sets) {
    j[d.table.target] = {{"rows", d.table.values.rows()},
                         {"train", d.split.train.size()},
                         {"validation", d.split.validation.size()},
                         {"test", d.split.test.size()}};
  }
  return j;
}

}  // namespace

OutputSet CampaignFiles(const std::vector<Campaign>& campaigns) {
  OutputSet out;
  for (const auto& c : campaigns) {
    if (!c.summary.IsSolutionUsable()) throw Error(c.summary.message);
    out.Add(fs::path(c.options.name) / "campaign.csv", CampaignCsv(c));
    out.Add(fs::path(c.options.name) / "campaign.json", CampaignJson(c).dump(2) + "\n");
  }
  return out;
}

TimeSeries CampaignSeries(const Campaign& c, const std::vector<std::string>& inputs,
                          const std::vector<std::string>& outputs) {
  TimeSeries ts;
  ts.sample_time_s = c.options.sample_time_s;
  ts.input_timing = InputTiming::kFromSample;
  const auto load = [&](const std::string& column) {
    SeriesVariable v;
    v.source_column = column;
    std::tie(v.name, v.unit) = ShortNameAndUnit(column);
    v.values.reserve(c.samples.size());
    for (const auto& s : c.samples) v.values.push_back(CampaignColumn(s, column));
    return v;
  };
  for (const auto& o : outputs) ts.outputs.push_back(load(o));
  for (const auto& i : inputs) ts.inputs.push_back(load(i));
  return ts;
}

std::vector<fs::path> FindCampaignDirs(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw Error("campaign directory '" + dir.string() + "' does not exist");
  if (fs::exists(dir / "campaign.json")) return {dir};
  std::vector<fs::path> dirs;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.is_directory() && fs::exists(e.path() / "campaign.json")) dirs.push_back(e.path());
  }
  std::sort(dirs.begin(), dirs.end());
  if (dirs.empty()) {
    throw Error("'" + dir.string() +
                "' holds no campaign (no campaign.json in it or in its subfolders); run srmpc "
                "datagen first");
  }
  return dirs;
}

namespace {

// A plain file name inside the campaign folder.
std::string CampaignFile(const JsonReader& in) {
  const std::string name = in.String("file", "campaign.csv");
  const fs::path p(name);
  if (name.empty() || p.is_absolute() || p.filename() != p || name == "." || name == "..") {
    in.Fail("file", "must be a file name inside the campaign folder (got \"" + name + "\")");
  }
  return name;
}

InputTiming CampaignInputTiming(const JsonReader& in) {
  const std::string timing = in.String("input_timing", "from_sample");
  if (timing == "from_sample") return InputTiming::kFromSample;
  if (timing == "until_sample") return InputTiming::kUntilSample;
  in.Fail("input_timing", "must be \"from_sample\" or \"until_sample\" (got \"" + timing + "\")");
}

}  // namespace

CampaignMeta CampaignMetaFromJson(const nlohmann::json& j, const std::string& source,
                                  const std::string& default_name) {
  CheckSchema(j, kCampaignSchema, kCampaignSchemaVersion, source);
  const JsonReader in(j, source);
  CampaignMeta m;
  m.name = in.String("campaign", default_name);
  if (m.name.empty()) in.Fail("campaign", "empty name");
  m.num_samples = in.Integer("num_samples", 1, kMaxSamples);
  m.sample_time_s = in.FiniteNumber("sample_time_s");
  if (!(m.sample_time_s > 0)) {
    in.Fail("sample_time_s", "must be > 0 (got " + FormatNumber(m.sample_time_s) + ")");
  }
  m.file = CampaignFile(in);
  m.time_column = in.String("time_column", "t_s");
  if (m.time_column.empty()) in.Fail("time_column", "empty name");
  m.input_timing = CampaignInputTiming(in);
  m.seed = in.Unsigned("seed", 0);
  m.producer = in.String("producer", "");
  m.box = ObjectOrEmpty(in, "box");
  m.generator = ObjectOrEmpty(in, "generator");
  if (in.Has("samples") && in.Integer("samples") != m.num_samples) {
    in.Fail("samples", std::to_string(in.Integer("samples")) +
                           " recorded samples but num_samples " + "is " +
                           std::to_string(m.num_samples));
  }
  if (in.Has("status") && in.String("status") != ToString(CampaignStatus::kSuccess)) {
    in.Fail("status", "\"" + in.String("status") + "\": only a successful campaign is data");
  }
  return m;
}

TimeSeries ReadCampaignSeries(const fs::path& dir, const CampaignMeta& meta,
                              const std::vector<std::string>& inputs,
                              const std::vector<std::string>& outputs) {
  SeriesCsvOptions csv;
  csv.inputs = inputs;
  csv.outputs = outputs;
  csv.time_column = meta.time_column;
  csv.sample_time_s = meta.sample_time_s;
  csv.input_timing = meta.input_timing;
  const TimeSeries ts = ReadSeriesCsv(dir / meta.file, csv);
  if (ts.size() != meta.num_samples) {
    throw Error((dir / meta.file).string() + ": " + std::to_string(ts.size()) + " rows, but " +
                (dir / "campaign.json").string() + ": num_samples is " +
                std::to_string(meta.num_samples));
  }
  return ts;
}

OutputSet DatasetsFromCampaignDirs(const fs::path& dir, const NarxRunOptions& options,
                                   nlohmann::json* summary) {
  const std::vector<fs::path> dirs = FindCampaignDirs(dir);
  const bool nested = !(dirs.size() == 1 && dirs.front() == dir);
  std::vector<std::vector<Dataset>> sets(dirs.size());
  std::vector<std::string> names(dirs.size());
  std::vector<std::string> errors(dirs.size());
  const auto body = [&] {
    ParallelFor(size_t{0}, dirs.size(), [&](size_t i) {
      try {
        const fs::path meta_path = dirs[i] / "campaign.json";
        const CampaignMeta meta = CampaignMetaFromJson(ReadJsonFile(meta_path), meta_path.string(),
                                                       dirs[i].filename().string());
        names[i] = meta.name;
        const TimeSeries ts = ReadCampaignSeries(dirs[i], meta, options.inputs, options.outputs);
        nlohmann::json source = {{"kind", "campaign"},
                                 {"campaign", names[i]},
                                 {"campaign_dir", dirs[i].filename().string()},
                                 {"seed", meta.seed},
                                 {"box", meta.box},
                                 {"num_samples", meta.num_samples},
                                 {"generator", meta.generator},
                                 {"campaign_producer", meta.producer}};
        sets[i] = BuildDatasets(ts, options.dataset, source);
      } catch (const std::exception& e) {
        errors[i] = e.what();
      }
    });
  };
  if (options.threads > 0) {
    tbb::task_arena arena(options.threads);
    arena.execute(body);
  } else {
    body();
  }
  for (const auto& e : errors) {
    if (!e.empty()) throw Error(e);  // the first failing folder, in name order
  }
  OutputSet out;
  nlohmann::json sum = nlohmann::json::object();
  for (size_t i = 0; i < dirs.size(); ++i) {
    const fs::path prefix = nested ? fs::path(dirs[i].filename()) : fs::path();
    for (const auto& d : sets[i]) AddDatasetFiles(d, prefix, &out);
    sum[names[i]] = SizesJson(sets[i]);
  }
  if (summary) *summary = sum;
  return out;
}

OutputSet DatasetsFromCsv(const fs::path& csv, const SeriesCsvOptions& csv_options,
                          const DatasetOptions& options, nlohmann::json* summary) {
  const TimeSeries ts = ReadSeriesCsv(csv, csv_options);
  const nlohmann::json source = {{"kind", "csv"},
                                 {"file", csv.filename().string()},
                                 {"time_column", csv_options.time_column},
                                 {"rows", ts.size()}};
  const std::vector<Dataset> sets = BuildDatasets(ts, options, source);
  OutputSet out;
  for (const auto& d : sets) AddDatasetFiles(d, fs::path(), &out);
  if (summary) *summary = SizesJson(sets);
  return out;
}

}  // namespace srmpc::narx
