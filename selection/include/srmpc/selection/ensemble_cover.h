// Choosing constraint models from the Pareto fronts by the coverage of their prediction band
// (`srmpc ensemble select --fronts`, docs/robustness.md "Choosing the ensemble from the fronts").
//
// Every candidate member (one per output: a front member of H or of q_c) is run in k-step free
// runs over validation data from perturbed plants: from every row r of a validation series, the
// model starts from the measured history and feeds its own predictions back as its output lags
// for k steps (inputs from the data), through the NARX model runtime (narx::NarxModel). A sample
// is one (start row, step); it is covered by a set of members when the measured output lies in
// [min, max] of their predictions (bounds included). Samples whose measured (q_c, H) lie within
// near_limit_m of a band limit of the standard or the tight envelope form the
// constraint-relevant region, whose coverage is counted separately.
//
// The rule (per output; the two outputs are chosen independently because each model's
// regressors are its own output's lags and the inputs): start from the controller's nominal
// member; add, one at a time, the eligible candidate that raises coverage + near-limit coverage
// the most (ties: the lower complexity, then the earlier candidate), until both reach `target`,
// the set holds max_models members, or no candidate raises them. Eligible: complexity >=
// min_complexity, finite on every free run, k-step free-run NRMSE <= max_member_nrmse, and the
// member's prediction depends on the inputs (a row the moves cannot change constrains nothing).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "srmpc/narx/manifest.h"
#include "srmpc/narx/model.h"

namespace srmpc::selection {

struct FrontCoverOptions {
  int horizon = 8;             // k: steps of each free run (the MPC horizon), >= 1
  int max_models = 4;          // K: members per output including the nominal, >= 1
  double target = 0.95;        // coverage wanted overall and near the limits, in (0, 1]
  double near_limit_m = 15.0;  // constraint-relevant: |band margin| <= this [m], > 0
  // A candidate whose own k-step free-run NRMSE (100 RMSE / measured range) exceeds this [%]
  // is not eligible: a model far off everywhere widens the band without describing the plant.
  double max_member_nrmse = 10.0;
  int min_complexity = 3;  // smaller members are not eligible (as select-nominal), >= 1
  // Members whose expression reads no input regressor are not eligible: their rows constrain no
  // move (NarxModel::DependsOnInputs). false admits them (for tests on constant fixtures).
  bool require_inputs = true;

  bool IsValid(std::string* error) const;
};

// One validation series (one perturbed plant): the physical regressors of both outputs' data
// sets, row by row, and which rows are near an envelope limit.
struct CoverSeries {
  std::string source;  // folder, for messages
  struct Output {
    std::string name;                       // "H"
    std::vector<std::string> columns;       // regressor names of the data set
    std::vector<std::vector<double>> rows;  // physical regressor values per row
    std::vector<double> measured;           // physical target per row
  };
  std::vector<Output> outputs;  // in the manifest's output order
  std::vector<char> near;       // per row: constraint-relevant
};

// Reads a folder holding one data set per output (`srmpc narx` layout DIR/<output>/), all
// splits in time order (none of the rows was fitted on). Throws srmpc::Error naming the file
// when a data set is missing, the outputs' rows do not line up, or a split is not chronological.
CoverSeries ReadCoverSeries(const std::filesystem::path& dir,
                            const std::vector<std::string>& outputs,
                            const FrontCoverOptions& options);
// The folders given to --validation: a folder with one subfolder per output, or a folder of such
// folders (one level down, in name order).
std::vector<std::filesystem::path> FindCoverSeries(const std::filesystem::path& dir,
                                                   const std::vector<std::string>& outputs);

// A set of bits, one per sample.
using Bits = std::vector<std::uint64_t>;

// For one member: which samples it predicts at or below / at or above the measured value.
struct MemberSides {
  Bits below, above;
};
MemberSides Sides(const std::vector<double>& predicted, const std::vector<double>& measured);

struct Coverage {
  long samples = 0, covered = 0, near_samples = 0, near_covered = 0;
  double all() const { return samples ? static_cast<double>(covered) / samples : 0.0; }
  // Near-limit coverage; the overall one when no sample is near a limit.
  double near() const {
    return near_samples ? static_cast<double>(near_covered) / near_samples : all();
  }
};
// Coverage of the band of `members` (indices into `sides`) over `samples` samples.
Coverage BandCoverage(const std::vector<MemberSides>& sides, const std::vector<int>& members,
                      const Bits& near, long samples);

struct CoverPick {
  int candidate = 0;  // index into the candidates
  Coverage coverage;  // of the set up to and including this pick
};
// The greedy rule of the file comment over precomputed sides; `eligible[i]` false excludes
// candidate i (the nominal is always taken). Returns the picks in order, nominal first.
std::vector<CoverPick> GreedyCover(const std::vector<MemberSides>& sides,
                                   const std::vector<int>& complexity,
                                   const std::vector<char>& eligible, int nominal, const Bits& near,
                                   long samples, const FrontCoverOptions& options);

// The k-step free-run predictions of one model over one series output, sample order: start row
// r = 0 .. rows - k, then step j = 0 .. k - 1 (row r + j). Non-finite values stay as they are.
std::vector<double> KStepFreeRun(const narx::NarxModel& model, const CoverSeries::Output& series,
                                 int k);

struct CoverCandidate {
  std::filesystem::path front;  // the front file
  int complexity = 0;
  std::string output;
  double nrmse = 0;  // k-step free-run NRMSE over all series [%] (inf: not finite)
  bool eligible = false;
  bool nominal = false;
  // The member reads an input regressor; with FrontCoverOptions::require_inputs one that does
  // not is never eligible (its rows would constrain no move: NarxModel::DependsOnInputs).
  bool depends_on_inputs = true;
};

struct OutputCover {
  std::string output;
  std::vector<CoverCandidate> candidates;
  std::vector<CoverPick> picks;  // nominal first
  bool target_met = false;
};

struct FrontCoverResult {
  std::vector<OutputCover> outputs;  // in the manifest's output order
  long samples = 0, near_samples = 0;
  int series = 0;
};

// Candidates: every member of every front file in `front_files` (the fronts of any output of
// `base`), plus the nominal members of `base`'s controllers.RNMPC_SZ nominal pair. Free runs
// over the series run in parallel (srmpc::ParallelFor over candidates); the result does not
// depend on the thread count. Throws srmpc::Error for invalid options, a front that predicts
// no manifest output, or a model regressor missing from a data set.
FrontCoverResult SelectFromFronts(const narx::ModelsManifest& base,
                                  const std::vector<std::filesystem::path>& front_files,
                                  const std::vector<CoverSeries>& series,
                                  const FrontCoverOptions& options);

// `base` with the selection added, for a manifest written to `out_file`: pairs "selected_<i>"
// (i = 1 .. max picks - 1; pair i takes each output's pick i, or its nominal when that output
// has fewer picks), controllers.RNMPC_SEL = {nominal: RNMPC_SZ's nominal, constraints: the
// nominal and the selected pairs} and, when `base` has RNMPC_MZ zones,
// controllers.RNMPC_SEL_MZ = {zones: RNMPC_MZ's, constraints: the selected pairs} (RNMPC_MZ's
// zone-scheduled nominal with the selected pairs as extra constraint models); every front path
// relative to out_file's folder.
narx::ModelsManifest WithSelectedEnsemble(const narx::ModelsManifest& base,
                                          const FrontCoverResult& result,
                                          const std::filesystem::path& out_file);

// The manifest controllers entry WithSelectedEnsemble writes.
inline constexpr const char* kSelectedEntry = "RNMPC_SEL";
inline constexpr const char* kSelectedZonesEntry = "RNMPC_SEL_MZ";

}  // namespace srmpc::selection
