// `srmpc manifest build`: the models manifest from the ten Pareto fronts (single, zone1..zone4;
// H and q_c) and their data sets, by the rules of docs/rnmpc.md ("Building the manifest"). Every
// member is judged on its data set's validation split (the test split stays for validation
// proper), through the NARX model runtime (narx::ValidateModel's free run):
//   nominal of a front: among its members whose validation loss is within nominal_loss_ratio x
//     the lowest, the lowest validation free-run NRMSE; ties go to the lower complexity;
//   RNMPC_SZ's extra constraint pairs ("single_alt1", "single_alt2"): per single-zone front, the
//     lowest validation losses among members of complexity >= alternate_min_complexity whose
//     validation loss is at most alternate_loss_ratio x the nominal's and whose free-run NRMSE
//     is at most alternate_max_nrmse, with a structure (Skeleton) and a complexity different
//     from the nominal's and from each other's; without enough such members the two limits are
//     dropped (a warning);
//   the pair of each zone (zone_rule "extrapolation", the default): the member
//     narx::SelectExtrapolatingMember picks from every member's in-zone validation figures and
//     its zone_horizon-step prediction error on the single-zone campaign's validation split (the
//     whole envelope, where RNMPC_MZ evaluates every zone model); a front with no eligible
//     member falls back to the nominal rule above (a warning). zone_rule "free-run" uses the
//     nominal rule for the zones too.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "srmpc/narx/extrapolation.h"
#include "srmpc/narx/manifest.h"
#include "srmpc/sr_engine/pareto.h"

namespace srmpc::selection {

struct ManifestBuildOptions {
  double nominal_loss_ratio = 1.5;    // >= 1
  int alternates = 2;                 // extra single-zone pairs for RNMPC_SZ, >= 0
  int alternate_min_complexity = 7;   // >= 1
  double alternate_loss_ratio = 5.0;  // x the nominal's validation loss, >= 1
  double alternate_max_nrmse = 5.0;   // validation free-run NRMSE [%], > 0
  // How a zone front's member is picked: "extrapolation" or "free-run" (see above).
  std::string zone_rule = "extrapolation";
  int zone_horizon = 8;  // steps of the envelope predictions (the controllers' Np), >= 1
  narx::ExtrapolationRule extrapolation;

  bool IsValid(std::string* error) const;
};

// The infix with every number replaced by "c" (the regular expression \(?-?[0-9][0-9.e+-]*\)?):
// members with the same skeleton differ only in their constants.
std::string Skeleton(const std::string& infix);

// Index of the nominal member; `nrmse(i)` is member i's validation free-run NRMSE.
int NominalMember(const sr::ParetoFront& front, const std::function<double(int)>& nrmse,
                  const ManifestBuildOptions& options);
// Indices of the alternates (options.alternates of them), best first. Appends a message to
// *warnings when the limits had to be dropped; throws srmpc::Error naming `source` when even
// then there are too few.
std::vector<int> AlternateMembers(const sr::ParetoFront& front, int nominal,
                                  const std::function<double(int)>& nrmse,
                                  const ManifestBuildOptions& options, const std::string& source,
                                  std::vector<std::string>* warnings);

// Index of the member of a zone front the extrapolation rule picks (figures measured on
// zone_dataset's and envelope_dataset's validation splits), or -1 when none is eligible.
int ExtrapolatingZoneMember(const sr::ParetoFront& front, const std::string& front_file,
                            const narx::LoadedDataset& zone_dataset,
                            const narx::LoadedDataset& envelope_dataset,
                            const ManifestBuildOptions& options);

struct ManifestBuildResult {
  narx::ModelsManifest manifest;
  std::vector<std::string> warnings;
};

// Reads fronts_dir/<campaign>_<output>.json and datasets_dir/<campaign>/<output>/ for the five
// campaigns and H, q_c; the manifest's front paths are relative to out_file's folder.
ManifestBuildResult BuildManifest(const std::filesystem::path& fronts_dir,
                                  const std::filesystem::path& datasets_dir,
                                  const std::filesystem::path& out_file,
                                  const ManifestBuildOptions& options = {});

}  // namespace srmpc::selection
