#include "srmpc/selection/ensemble_cover.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "srmpc/common/error.h"
#include "srmpc/common/json_reader.h"
#include "srmpc/common/parallel.h"
#include "srmpc/common/validation.h"
#include "srmpc/esp_model/envelope.h"
#include "srmpc/narx/dataset_io.h"
#include "srmpc/sr_engine/pareto.h"

namespace srmpc::selection {
namespace fs = std::filesystem;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::size_t Words(long samples) { return static_cast<std::size_t>((samples + 63) / 64); }

void Set(Bits* bits, long i) {
  (*bits)[static_cast<std::size_t>(i) / 64] |= std::uint64_t{1} << (i % 64);
}

// Covered samples of (below | extra_below) & (above | extra_above), overall and near a limit.
Coverage Count(const Bits& below, const Bits& above, const MemberSides* extra, const Bits& near,
               long samples, long near_samples) {
  Coverage c;
  c.samples = samples;
  c.near_samples = near_samples;
  for (std::size_t w = 0; w < below.size(); ++w) {
    const std::uint64_t cov =
        extra ? (below[w] | extra->below[w]) & (above[w] | extra->above[w]) : below[w] & above[w];
    c.covered += std::popcount(cov);
    c.near_covered += std::popcount(cov & near[w]);
  }
  return c;
}

long PopCount(const Bits& bits) {
  long n = 0;
  for (std::uint64_t w : bits) n += std::popcount(w);
  return n;
}

// The column whose "role" is "target" (columns[i].name of dataset.json).
std::string TargetColumn(const JsonReader& meta) {
  for (const JsonReader& c : meta.Array("columns").Elements()) {
    if (c.String("role", "") == "target") return c.String("name");
  }
  meta.Fail("columns", "has no entry with role \"target\"");
}

// The physical rows of one output's data set, all splits in time order.
CoverSeries::Output ReadOutput(const fs::path& dir, const std::string& output, long* first_sample) {
  const narx::LoadedDataset data = narx::ReadDataset(dir);
  narx::RequireChronologicalSplit(data, "the free runs of the ensemble cover");
  const JsonReader meta(data.meta, (dir / "dataset.json").string());
  CoverSeries::Output o;
  o.name = output;
  const std::string target = TargetColumn(meta);
  if (meta.String("target_output") != output) {
    meta.Fail("target_output",
              "must be \"" + output + "\" (got \"" + meta.String("target_output") + "\")");
  }
  *first_sample = narx::FirstTargetSample(data);
  const CsvTable* tables[] = {&data.train, &data.validation, &data.test};
  const CsvTable& first = *tables[0];
  std::vector<std::string> variables;
  int target_col = -1;
  for (std::size_t c = 0; c < first.columns.size(); ++c) {
    std::string variable;
    int lag = 0;
    if (!narx::ParseRegressorName(first.columns[c], &variable, &lag)) {
      throw Error(first.source + ": column '" + first.columns[c] + "' is not <variable>_t<lag>");
    }
    variables.push_back(variable);
    if (first.columns[c] == target)
      target_col = static_cast<int>(c);
    else
      o.columns.push_back(first.columns[c]);
  }
  if (target_col < 0) throw Error(first.source + ": missing target column '" + target + "'");
  for (const CsvTable* t : tables) {
    if (t->columns != first.columns)
      throw Error(t->source + ": columns differ from " + first.source);
    for (const auto& row : t->rows) {
      std::vector<double> x;
      for (std::size_t c = 0; c < row.size(); ++c) {
        const double v = data.scaled ? data.scaler.Unscale(variables[c], row[c]) : row[c];
        if (static_cast<int>(c) == target_col)
          o.measured.push_back(v);
        else
          x.push_back(v);
      }
      o.rows.push_back(std::move(x));
    }
  }
  return o;
}

}  // namespace

bool FrontCoverOptions::IsValid(std::string* error) const {
  if (horizon < 1) return Fail(error, "cover.horizon: must be >= 1");
  if (max_models < 1) return Fail(error, "cover.max_models: must be >= 1");
  if (!(target > 0 && target <= 1)) return Fail(error, "cover.target: must be in (0, 1]");
  if (!(near_limit_m > 0) || !std::isfinite(near_limit_m))
    return Fail(error, "cover.near_limit_m: must be a finite number > 0");
  if (!(max_member_nrmse > 0)) return Fail(error, "cover.max_member_nrmse: must be > 0");
  if (min_complexity < 1) return Fail(error, "cover.min_complexity: must be >= 1");
  return true;
}

CoverSeries ReadCoverSeries(const fs::path& dir, const std::vector<std::string>& outputs,
                            const FrontCoverOptions& options) {
  CoverSeries s;
  s.source = dir.string();
  long first_sample = 0;
  for (const std::string& out : outputs) {
    long first = 0;
    s.outputs.push_back(ReadOutput(dir / out, out, &first));
    if (s.outputs.size() == 1) first_sample = first;
    if (first != first_sample || s.outputs.back().rows.size() != s.outputs.front().rows.size()) {
      throw Error((dir / out / "dataset.json").string() + ": its rows do not line up with " +
                  (dir / outputs.front() / "dataset.json").string() +
                  " (first target sample or row count differs)");
    }
  }
  // Near-limit rows: the measured point within near_limit_m of a band limit of either envelope
  // (the campaigns draw both) of the nominal plant, whose band the controllers enforce.
  const auto h = std::find(outputs.begin(), outputs.end(), "H");
  const auto q = std::find(outputs.begin(), outputs.end(), "qc");
  const std::size_t n = s.outputs.empty() ? 0 : s.outputs.front().rows.size();
  s.near.assign(n, 0);
  if (h != outputs.end() && q != outputs.end()) {
    const esp::Model nominal;
    const esp::Envelope standard(nominal, esp::EnvelopeSpec::Standard());
    const esp::Envelope tight(nominal, esp::EnvelopeSpec::Tight());
    const auto& H = s.outputs[h - outputs.begin()].measured;
    const auto& Q = s.outputs[q - outputs.begin()].measured;
    for (std::size_t r = 0; r < n; ++r) {
      const double m = std::min(std::abs(standard.BandMargin(Q[r], H[r])),
                                std::abs(tight.BandMargin(Q[r], H[r])));
      s.near[r] = m <= options.near_limit_m;
    }
  }
  return s;
}

std::vector<fs::path> FindCoverSeries(const fs::path& dir,
                                      const std::vector<std::string>& outputs) {
  const auto holds = [&](const fs::path& d) {
    return std::all_of(outputs.begin(), outputs.end(), [&](const std::string& o) {
      return fs::is_regular_file(d / o / "dataset.json");
    });
  };
  if (holds(dir)) return {dir};
  std::vector<fs::path> found;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.is_directory() && holds(e.path())) found.push_back(e.path());
  }
  if (ec) throw Error(dir.string() + ": cannot list: " + ec.message());
  std::sort(found.begin(), found.end());
  if (found.empty()) {
    std::string names;
    for (const auto& o : outputs) names += (names.empty() ? "" : ", ") + o + "/dataset.json";
    throw Error(dir.string() + ": holds no validation data (" + names +
                ", or folders that hold them)");
  }
  return found;
}

MemberSides Sides(const std::vector<double>& predicted, const std::vector<double>& measured) {
  if (predicted.size() != measured.size())
    throw Error("Sides: predictions and measurements differ in length");
  const long n = static_cast<long>(measured.size());
  MemberSides s;
  s.below.assign(Words(n), 0);
  s.above.assign(Words(n), 0);
  for (long i = 0; i < n; ++i) {
    if (predicted[i] <= measured[i]) Set(&s.below, i);  // NaN: neither side
    if (predicted[i] >= measured[i]) Set(&s.above, i);
  }
  return s;
}

Coverage BandCoverage(const std::vector<MemberSides>& sides, const std::vector<int>& members,
                      const Bits& near, long samples) {
  Bits below(Words(samples), 0), above(Words(samples), 0);
  for (int m : members) {
    for (std::size_t w = 0; w < below.size(); ++w) {
      below[w] |= sides.at(m).below[w];
      above[w] |= sides.at(m).above[w];
    }
  }
  return Count(below, above, nullptr, near, samples, PopCount(near));
}

std::vector<CoverPick> GreedyCover(const std::vector<MemberSides>& sides,
                                   const std::vector<int>& complexity,
                                   const std::vector<char>& eligible, int nominal, const Bits& near,
                                   long samples, const FrontCoverOptions& options) {
  const long near_samples = PopCount(near);
  const int n = static_cast<int>(sides.size());
  Bits below = sides.at(nominal).below, above = sides.at(nominal).above;
  std::vector<char> taken(n, 0);
  taken[nominal] = 1;
  std::vector<CoverPick> picks = {
      {nominal, Count(below, above, nullptr, near, samples, near_samples)}};
  const auto met = [&](const Coverage& c) {
    return c.all() >= options.target && c.near() >= options.target;
  };
  while (static_cast<int>(picks.size()) < options.max_models && !met(picks.back().coverage)) {
    const Coverage& now = picks.back().coverage;
    double best_score = now.all() + now.near();
    int best = -1;
    Coverage best_cov;
    for (int i = 0; i < n; ++i) {
      if (taken[i] || !eligible[i]) continue;
      const Coverage c = Count(below, above, &sides[i], near, samples, near_samples);
      const double score = c.all() + c.near();
      if (score > best_score ||
          (best >= 0 && score == best_score && complexity[i] < complexity[best])) {
        best = i;
        best_score = score;
        best_cov = c;
      }
    }
    if (best < 0) break;  // no candidate widens the band where it matters
    taken[best] = 1;
    for (std::size_t w = 0; w < below.size(); ++w) {
      below[w] |= sides[best].below[w];
      above[w] |= sides[best].above[w];
    }
    picks.push_back({best, best_cov});
  }
  return picks;
}

std::vector<double> KStepFreeRun(const narx::NarxModel& model, const CoverSeries::Output& series,
                                 int k) {
  const int nr = model.num_regressors();
  std::vector<int> col(nr);
  for (int i = 0; i < nr; ++i) {
    const auto it =
        std::find(series.columns.begin(), series.columns.end(), model.regressors()[i].name);
    if (it == series.columns.end()) {
      throw Error(model.source() + ": regressor '" + model.regressors()[i].name +
                  "' is not a column of the " + series.name + " validation data");
    }
    col[i] = static_cast<int>(it - series.columns.begin());
  }
  const long rows = static_cast<long>(series.rows.size());
  std::vector<double> out;
  if (rows < k) return out;
  out.reserve(static_cast<std::size_t>((rows - k + 1) * k));
  std::vector<double> x(std::max(1, nr)), window(k);
  for (long r = 0; r + k <= rows; ++r) {
    for (int j = 0; j < k; ++j) {
      for (int i = 0; i < nr; ++i) {
        const narx::NarxRegressor& reg = model.regressors()[i];
        // Own output lags come from the run once it has produced them (as narx::ValidateModel).
        const bool own = reg.is_output && reg.variable == model.output() && j - reg.lag >= 0;
        x[i] = own ? window[j - reg.lag] : series.rows[r + j][col[i]];
      }
      window[j] = model.Evaluate(x.data());
      out.push_back(window[j]);
    }
  }
  return out;
}

namespace {

// The candidates of one output and their sides over all series.
struct OutputWork {
  std::string output;
  std::vector<CoverCandidate> candidates;
  std::vector<narx::NarxModel> models;
  std::vector<MemberSides> sides;
  std::vector<double> measured;  // all samples, series after series
  Bits near;
  double range = 0;
};

void Measure(OutputWork* w, const std::vector<CoverSeries>& series, int out_index,
             const FrontCoverOptions& o) {
  const int k = o.horizon;
  std::vector<char> near_flags;
  for (const CoverSeries& s : series) {
    const CoverSeries::Output& so = s.outputs[out_index];
    const long rows = static_cast<long>(so.rows.size());
    for (long r = 0; r + k <= rows; ++r) {
      for (int j = 0; j < k; ++j) {
        w->measured.push_back(so.measured[r + j]);
        near_flags.push_back(s.near[r + j]);
      }
    }
  }
  const long n = static_cast<long>(w->measured.size());
  if (n == 0)
    throw Error("ensemble select: the validation data have no " + std::to_string(k) +
                "-step window");
  w->near.assign(Words(n), 0);
  for (long i = 0; i < n; ++i) {
    if (near_flags[i]) Set(&w->near, i);
  }
  const auto [lo, hi] = std::minmax_element(w->measured.begin(), w->measured.end());
  w->range = *hi - *lo;
  w->sides.resize(w->models.size());
  ParallelFor(std::size_t{0}, w->models.size(), [&](std::size_t c) {
    std::vector<double> pred;
    for (const CoverSeries& s : series) {
      const std::vector<double> p = KStepFreeRun(w->models[c], s.outputs[out_index], k);
      pred.insert(pred.end(), p.begin(), p.end());
    }
    double se = 0;
    for (long i = 0; i < n; ++i) se += (pred[i] - w->measured[i]) * (pred[i] - w->measured[i]);
    CoverCandidate& cand = w->candidates[c];
    cand.nrmse = std::isfinite(se) && w->range > 0 ? 100.0 * std::sqrt(se / n) / w->range : kInf;
    cand.eligible = cand.nrmse <= o.max_member_nrmse && cand.complexity >= o.min_complexity &&
                    (cand.depends_on_inputs || !o.require_inputs);
    w->sides[c] = Sides(pred, w->measured);
  });
}

fs::path Canonical(const fs::path& p) { return fs::weakly_canonical(fs::absolute(p)); }

// The manifest's RNMPC_SZ nominal pair, where the selection starts.
const narx::ManifestPair& NominalPair(const narx::ModelsManifest& base) {
  const auto entry = base.controllers.find("RNMPC_SZ");
  if (entry == base.controllers.end() || entry->second.nominal.empty()) {
    throw Error(base.source +
                ": controllers.RNMPC_SZ.nominal is missing (the selection starts from it)");
  }
  return base.pairs.at(entry->second.nominal);
}

// Every member of a front file read for the first time (`seen` holds the canonical paths read so
// far) becomes a candidate of the output it predicts.
void AddFrontCandidates(const narx::ModelsManifest& base, const fs::path& file,
                        std::set<fs::path>* seen, std::vector<OutputWork>* work) {
  if (!seen->insert(Canonical(file)).second) return;
  const sr::ParetoFront front = sr::ReadFront(file);
  for (int i = 0; i < static_cast<int>(front.members.size()); ++i) {
    narx::NarxModel model = narx::NarxModel::FromFront(front, i, file.string());
    const auto it = std::find(base.outputs.begin(), base.outputs.end(), model.output());
    if (it == base.outputs.end()) {
      throw Error(file.string() + ": predicts '" + model.output() + "', not an output of " +
                  base.source);
    }
    OutputWork& w = (*work)[it - base.outputs.begin()];
    CoverCandidate c;
    c.front = file;
    c.complexity = front.members[i].complexity;
    c.output = model.output();
    c.depends_on_inputs = model.DependsOnInputs();
    w.candidates.push_back(c);
    w.models.push_back(std::move(model));
  }
}

// The candidates per output: the nominal pair's fronts first, then the given front files.
std::vector<OutputWork> CollectCandidates(const narx::ModelsManifest& base,
                                          const narx::ManifestPair& nominal_pair,
                                          const std::vector<fs::path>& front_files) {
  std::vector<OutputWork> work(base.outputs.size());
  for (std::size_t o = 0; o < base.outputs.size(); ++o) work[o].output = base.outputs[o];
  std::set<fs::path> seen;
  for (const std::string& out : base.outputs)
    AddFrontCandidates(base, base.ResolveFront(nominal_pair.models.at(out).front), &seen, &work);
  for (const fs::path& f : front_files) AddFrontCandidates(base, f, &seen, &work);
  return work;
}

// The index in w->candidates of the member the manifest's nominal pair selects (-1 if none).
int NominalCandidate(const narx::ModelsManifest& base, const narx::ManifestPair& nominal_pair,
                     const OutputWork& w) {
  const narx::ManifestModel& nm = nominal_pair.models.at(w.output);
  const fs::path nominal_file = Canonical(base.ResolveFront(nm.front));
  const sr::ParetoFront nf = sr::ReadFront(nominal_file);
  const int nominal_complexity = nf.members[sr::SelectMember(nf, nm.select, nm.front)].complexity;
  for (std::size_t c = 0; c < w.candidates.size(); ++c) {
    if (Canonical(w.candidates[c].front) == nominal_file &&
        w.candidates[c].complexity == nominal_complexity) {
      return static_cast<int>(c);
    }
  }
  return -1;
}

// Measures the candidates of one output and picks its cover, starting from the nominal member.
OutputCover CoverOutput(const narx::ModelsManifest& base, const narx::ManifestPair& nominal_pair,
                        const std::vector<CoverSeries>& series, int out_index,
                        const FrontCoverOptions& options, OutputWork* w) {
  Measure(w, series, out_index, options);
  const int nominal = NominalCandidate(base, nominal_pair, *w);
  std::vector<int> complexity;
  std::vector<char> eligible;
  for (const CoverCandidate& c : w->candidates) {
    complexity.push_back(c.complexity);
    eligible.push_back(c.eligible);
  }
  w->candidates[nominal].nominal = true;
  OutputCover oc;
  oc.output = w->output;
  oc.picks = GreedyCover(w->sides, complexity, eligible, nominal, w->near,
                         static_cast<long>(w->measured.size()), options);
  const Coverage& last = oc.picks.back().coverage;
  oc.target_met = last.all() >= options.target && last.near() >= options.target;
  oc.candidates = std::move(w->candidates);
  return oc;
}

}  // namespace

FrontCoverResult SelectFromFronts(const narx::ModelsManifest& base,
                                  const std::vector<fs::path>& front_files,
                                  const std::vector<CoverSeries>& series,
                                  const FrontCoverOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw Error("ensemble select: " + error);
  if (series.empty()) throw Error("ensemble select: no validation data");
  const narx::ManifestPair& nominal_pair = NominalPair(base);
  std::vector<OutputWork> work = CollectCandidates(base, nominal_pair, front_files);
  FrontCoverResult result;
  result.series = static_cast<int>(series.size());
  for (std::size_t o = 0; o < work.size(); ++o) {
    OutputCover oc =
        CoverOutput(base, nominal_pair, series, static_cast<int>(o), options, &work[o]);
    const Coverage& last = oc.picks.back().coverage;
    result.samples = last.samples;
    result.near_samples = last.near_samples;
    result.outputs.push_back(std::move(oc));
  }
  return result;
}

narx::ModelsManifest WithSelectedEnsemble(const narx::ModelsManifest& base,
                                          const FrontCoverResult& result,
                                          const fs::path& out_file) {
  const fs::path out_dir = Canonical(out_file).parent_path();
  const auto relative = [&](const fs::path& p) {
    return Canonical(p).lexically_proximate(out_dir).generic_string();
  };
  narx::ModelsManifest m = base;
  m.base_dir = out_dir;
  m.source = out_file.string();
  m.controllers.erase(kSelectedEntry);
  m.controllers.erase(kSelectedZonesEntry);
  for (auto it = m.pairs.begin(); it != m.pairs.end();) {
    it = it->first.rfind("selected_", 0) == 0 ? m.pairs.erase(it) : std::next(it);
  }
  for (const auto& [name, c] : m.controllers) {
    for (const auto& p : c.constraints) {
      if (!m.pairs.count(p))
        throw Error(base.source + ": controllers." + name + " uses pair '" + p +
                    "', which a new selection replaces");
    }
  }
  for (auto& [name, pair] : m.pairs) {
    for (auto& [out, model] : pair.models) model.front = relative(base.ResolveFront(model.front));
  }
  const std::string nominal = base.controllers.at("RNMPC_SZ").nominal;
  std::size_t n = 0;
  for (const auto& oc : result.outputs) n = std::max(n, oc.picks.size());
  narx::ManifestController sel;
  sel.nominal = nominal;
  sel.constraints = {nominal};
  for (std::size_t i = 1; i < n; ++i) {
    narx::ManifestPair pair = m.pairs.at(nominal);
    pair.zone = 0;
    for (const auto& oc : result.outputs) {
      if (i >= oc.picks.size()) continue;  // this output keeps its nominal member
      const CoverCandidate& c = oc.candidates[oc.picks[i].candidate];
      pair.models[oc.output] = {relative(c.front), sr::MemberSelection::Complexity(c.complexity)};
    }
    const std::string name = "selected_" + std::to_string(i);
    m.pairs[name] = pair;
    sel.constraints.push_back(name);
  }
  m.controllers[kSelectedEntry] = sel;
  // The same pairs as extra constraint models of the zone-scheduled controller.
  const auto mz = base.controllers.find("RNMPC_MZ");
  if (mz != base.controllers.end() && !mz->second.zones.empty()) {
    narx::ManifestController sel_mz;
    sel_mz.zones = mz->second.zones;
    sel_mz.constraints.assign(sel.constraints.begin() + 1, sel.constraints.end());
    if (sel_mz.constraints.empty()) sel_mz.constraints = {nominal};
    m.controllers[kSelectedZonesEntry] = sel_mz;
  }
  return m;
}

}  // namespace srmpc::selection
