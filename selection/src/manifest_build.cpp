#include "srmpc/selection/manifest_build.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "srmpc/common/error.h"
#include "srmpc/common/validation.h"
#include "srmpc/narx/dataset_io.h"
#include "srmpc/narx/extrapolation.h"
#include "srmpc/narx/model.h"
#include "srmpc/narx/validation.h"
#include "srmpc/selection/select_nominal.h"

namespace srmpc::selection {
namespace fs = std::filesystem;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Validation free-run NRMSE of each member of one front, computed once per member.
class FreeRunCache {
 public:
  FreeRunCache(const sr::ParetoFront& front, const fs::path& front_file, const fs::path& dataset)
      : front_(front),
        file_(front_file.string()),
        data_(narx::ReadDataset(dataset)),
        nrmse_(front.members.size(), std::numeric_limits<double>::quiet_NaN()) {}
  double operator()(int i) {
    if (std::isnan(nrmse_[i])) {
      const narx::NarxModel model = narx::NarxModel::FromFront(front_, i, file_);
      narx::ValidationOptions o;
      o.split = "validation";
      const double v = narx::ValidateModel(model, data_, o).free_run_nrmse;
      nrmse_[i] = std::isfinite(v) ? v : kInf;
    }
    return nrmse_[i];
  }
  const narx::LoadedDataset& data() const { return data_; }

 private:
  const sr::ParetoFront& front_;
  std::string file_;
  narx::LoadedDataset data_;
  std::vector<double> nrmse_;
};

int IndexOfComplexity(const sr::ParetoFront& front, int complexity) {
  for (int i = 0; i < static_cast<int>(front.members.size()); ++i) {
    if (front.members[i].complexity == complexity) return i;
  }
  return -1;
}

}  // namespace

bool ManifestBuildOptions::IsValid(std::string* error) const {
  if (!(nominal_loss_ratio >= 1))
    return Fail(error, "manifest_build.nominal_loss_ratio: must be >= 1");
  if (alternates < 0) return Fail(error, "manifest_build.alternates: must be >= 0");
  if (alternate_min_complexity < 1)
    return Fail(error, "manifest_build.alternate_min_complexity: must be >= 1");
  if (!(alternate_loss_ratio >= 1))
    return Fail(error, "manifest_build.alternate_loss_ratio: must be >= 1");
  if (!(alternate_max_nrmse > 0))
    return Fail(error, "manifest_build.alternate_max_nrmse: must be > 0");
  if (zone_rule != "extrapolation" && zone_rule != "free-run")
    return Fail(error, "manifest_build.zone_rule: must be \"extrapolation\" or \"free-run\"");
  if (zone_horizon < 1) return Fail(error, "manifest_build.zone_horizon: must be >= 1");
  // The rule's own message names its field (extrapolation_rule.<field>).
  if (!extrapolation.IsValid(error)) return false;
  return true;
}

// The leftmost-longest matches of \(?-?[0-9][0-9.e+-]*\)?, scanned by hand: std::regex trips a
// false -Wmaybe-uninitialized in GCC 12's libstdc++ under the sanitizer build. A match needs a
// digit after the optional "(" and "-", so trying the position without them cannot succeed.
std::string Skeleton(const std::string& infix) {
  const auto digit = [](char c) { return c >= '0' && c <= '9'; };
  const auto in_number = [&](char c) {
    return digit(c) || c == '.' || c == 'e' || c == '+' || c == '-';
  };
  std::string out;
  std::size_t i = 0;
  const std::size_t n = infix.size();
  while (i < n) {
    std::size_t j = i;
    if (j < n && infix[j] == '(') ++j;
    if (j < n && infix[j] == '-') ++j;
    if (j < n && digit(infix[j])) {
      ++j;
      while (j < n && in_number(infix[j])) ++j;
      if (j < n && infix[j] == ')') ++j;
      out += 'c';
      i = j;
    } else {
      out += infix[i++];
    }
  }
  return out;
}

int NominalMember(const sr::ParetoFront& front, const std::function<double(int)>& nrmse,
                  const ManifestBuildOptions& options) {
  double lowest = kInf;
  for (const auto& m : front.members) lowest = std::min(lowest, MemberLoss(m));
  int best = -1;
  double best_nrmse = kInf;
  for (int i = 0; i < static_cast<int>(front.members.size()); ++i) {
    const sr::FrontMember& m = front.members[i];
    if (!(MemberLoss(m) <= options.nominal_loss_ratio * lowest)) continue;
    const double e = nrmse(i);
    if (best < 0 || e < best_nrmse ||
        (e == best_nrmse && m.complexity < front.members[best].complexity)) {
      best = i;
      best_nrmse = e;
    }
  }
  if (best < 0) throw Error("manifest build: a front without members");
  return best;
}

std::vector<int> AlternateMembers(const sr::ParetoFront& front, int nominal,
                                  const std::function<double(int)>& nrmse,
                                  const ManifestBuildOptions& options, const std::string& source,
                                  std::vector<std::string>* warnings) {
  // All members of complexity >= the minimum, lowest validation loss first (the ranking of
  // select-nominal and the bench, with no loss limit).
  SelectNominalOptions rank;
  rank.min_complexity = options.alternate_min_complexity;
  rank.max_loss_ratio = kInf;
  const std::vector<int> ranked =
      RankedComplexities(front, rank, static_cast<int>(front.members.size()));
  std::vector<int> chosen = {nominal};
  const std::size_t wanted = static_cast<std::size_t>(options.alternates) + 1;
  const double nominal_loss = MemberLoss(front.members[nominal]);
  const std::pair<double, double> passes[] = {
      {options.alternate_loss_ratio, options.alternate_max_nrmse}, {kInf, kInf}};
  for (const auto& [loss_limit, nrmse_limit] : passes) {
    for (int c : ranked) {
      const int i = IndexOfComplexity(front, c);
      if (chosen.size() == wanted || MemberLoss(front.members[i]) > loss_limit * nominal_loss)
        break;
      if (nrmse(i) > nrmse_limit) continue;
      const std::string skeleton = Skeleton(sr::ToInfix(front.members[i].expr, front.features));
      const bool differs = std::all_of(chosen.begin(), chosen.end(), [&](int x) {
        return skeleton != Skeleton(sr::ToInfix(front.members[x].expr, front.features)) &&
               front.members[x].complexity != c;
      });
      if (differs) chosen.push_back(i);
    }
    if (chosen.size() == wanted) break;
    if (warnings) {
      warnings->push_back(source + ": fewer than " + std::to_string(options.alternates) +
                          " alternates within the loss and free-run limits; taking the next best");
    }
  }
  if (chosen.size() < wanted) {
    throw Error(source + ": fewer than " + std::to_string(options.alternates) +
                " alternates of complexity >= " + std::to_string(options.alternate_min_complexity));
  }
  return {chosen.begin() + 1, chosen.end()};
}

int ExtrapolatingZoneMember(const sr::ParetoFront& front, const std::string& front_file,
                            const narx::LoadedDataset& zone_dataset,
                            const narx::LoadedDataset& envelope_dataset,
                            const ManifestBuildOptions& options) {
  std::vector<narx::ZoneMemberFigures> figures;
  for (int i = 0; i < static_cast<int>(front.members.size()); ++i) {
    const narx::NarxModel model = narx::NarxModel::FromFront(front, i, front_file);
    figures.push_back(
        narx::MeasureZoneMember(model, zone_dataset, envelope_dataset, options.zone_horizon));
  }
  return narx::SelectExtrapolatingMember(figures, options.extrapolation);
}

namespace {

// The member of one front that becomes its pair's model: the nominal rule, or for a zone front
// under zone_rule "extrapolation" the extrapolation rule (falling back to the nominal rule).
// `envelope` is the single-zone data set of the front's output (null for the nominal rule).
int PairMember(const sr::ParetoFront& front, const fs::path& file,
               const narx::LoadedDataset* envelope, FreeRunCache& nrmse,
               const ManifestBuildOptions& options, std::vector<std::string>* warnings) {
  const auto fn = [&](int i) { return nrmse(i); };
  if (envelope == nullptr) return NominalMember(front, fn, options);
  const int pick = ExtrapolatingZoneMember(front, file.string(), nrmse.data(), *envelope, options);
  if (pick >= 0) return pick;
  warnings->push_back(file.string() +
                      ": no member is eligible for the extrapolation rule; the nominal rule "
                      "picks this zone's member");
  return NominalMember(front, fn, options);
}

}  // namespace

ManifestBuildResult BuildManifest(const fs::path& fronts_dir, const fs::path& datasets_dir,
                                  const fs::path& out_file, const ManifestBuildOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw Error("manifest build: " + error);
  const fs::path out_dir = fs::weakly_canonical(fs::absolute(out_file)).parent_path();
  ManifestBuildResult r;
  narx::ModelsManifest& m = r.manifest;
  m.base_dir = out_dir;
  m.source = out_file.string();
  m.inputs = {"f", "zc"};
  m.outputs = {"H", "qc"};
  const std::vector<std::string> campaigns = {"single", "zone1", "zone2", "zone3", "zone4"};
  std::map<std::string, std::vector<int>> alternates;    // output -> complexities
  std::map<std::string, narx::LoadedDataset> envelopes;  // output -> single-zone data set
  for (std::size_t ci = 0; ci < campaigns.size(); ++ci) {
    narx::ManifestPair pair;
    pair.zone = static_cast<int>(ci);
    for (const std::string& out : m.outputs) {
      const fs::path file = fronts_dir / (campaigns[ci] + "_" + out + ".json");
      const sr::ParetoFront front = sr::ReadFront(file);
      FreeRunCache nrmse(front, file, datasets_dir / campaigns[ci] / out);
      const auto fn = [&](int i) { return nrmse(i); };
      // The extrapolation rule judges a zone member on the single-zone data, the one campaign
      // that spans the envelope: read once per output, on the first zone that needs it.
      const bool by_extrapolation = ci > 0 && options.zone_rule == "extrapolation";
      if (by_extrapolation && !envelopes.count(out))
        envelopes.emplace(out, narx::ReadDataset(datasets_dir / "single" / out));
      const int nominal = PairMember(front, file, by_extrapolation ? &envelopes.at(out) : nullptr,
                                     nrmse, options, &r.warnings);
      const std::string rel =
          fs::weakly_canonical(fs::absolute(file)).lexically_proximate(out_dir).generic_string();
      pair.models[out] = {rel, sr::MemberSelection::Complexity(front.members[nominal].complexity)};
      if (ci == 0) {
        for (int i : AlternateMembers(front, nominal, fn, options, file.string(), &r.warnings)) {
          alternates[out].push_back(front.members[i].complexity);
        }
      }
    }
    m.pairs[ci == 0 ? "single_nominal" : campaigns[ci]] = pair;
  }
  narx::ManifestController srm, sz, mz;
  srm.nominal = sz.nominal = "single_nominal";
  srm.constraints = sz.constraints = {"single_nominal"};
  for (int a = 0; a < options.alternates; ++a) {
    narx::ManifestPair pair = m.pairs.at("single_nominal");
    for (const std::string& out : m.outputs)
      pair.models[out].select = sr::MemberSelection::Complexity(alternates[out][a]);
    const std::string name = "single_alt" + std::to_string(a + 1);
    m.pairs[name] = pair;
    sz.constraints.push_back(name);
  }
  for (int z = 1; z <= 4; ++z) mz.zones[z] = "zone" + std::to_string(z);
  m.controllers = {{"NMPC_SRM", srm}, {"RNMPC_SZ", sz}, {"RNMPC_MZ", mz}};
  return r;
}

}  // namespace srmpc::selection
