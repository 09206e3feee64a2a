// Choosing the nominal single-zone pair by closed-loop test, as the paper does: candidate
// (H, q_c) member pairs from the single-zone fronts are each run as NMPC_SRM through a scenario
// (scenario 1 by default); among the runs with no envelope violation and no fallback, the best
// tracking wins. `srmpc select-nominal` runs this and can write the winner into the manifest.
#pragma once

#include <string>
#include <vector>

#include "srmpc/esp_model/model.h"
#include "srmpc/narx/manifest.h"
#include "srmpc/rnmpc/metrics.h"
#include "srmpc/rnmpc/nmpc.h"
#include "srmpc/rnmpc/scenario.h"
#include "srmpc/sr_engine/pareto.h"

namespace srmpc::selection {

struct SelectNominalOptions {
  // The manifest pair whose fronts supply the candidates (and that --write updates).
  std::string pair = "single_nominal";
  // Candidates per output: the pair's current member plus the members with the lowest
  // validation loss (training loss when the front has no validation split), at most this
  // many of those, >= 1.
  int per_output = 4;
  // ... and only members whose loss is at most this multiple of the front's best, >= 1.
  double max_loss_ratio = 10.0;
  // Members below this complexity are not candidates (a lone lag cannot steer), >= 1.
  int min_complexity = 3;

  bool IsValid(std::string* error) const;
};

struct NominalCandidate {
  int H_complexity = 0, qc_complexity = 0;
  rnmpc::RunMetrics metrics;
  // Tracking score: the IAE of each output over the run divided by the mean set-point
  // magnitude of that output, summed over both outputs [samples]; lower is better.
  double tracking = 0;
  bool admissible = false;  // no envelope violation, no fallback, the run completed
  std::string error;        // why the candidate could not run (empty if it ran)
};

struct SelectNominalResult {
  std::vector<NominalCandidate> candidates;  // in evaluation order
  int best = -1;  // index of the winner in candidates; -1 when none is admissible
};

// Runs every candidate pair through `spec`. Throws srmpc::Error for invalid options or a
// manifest without the pair; a candidate that fails to load or run is reported in its entry.
SelectNominalResult SelectNominal(const esp::Model& plant_model,
                                  const narx::ModelsManifest& manifest,
                                  const rnmpc::ScenarioSpec& spec,
                                  const SelectNominalOptions& options,
                                  const rnmpc::NmpcOptions& base = rnmpc::NmpcOptions());

// A member's validation loss, or its training loss when the front has no validation split: the
// loss every ranking of front members uses (select-nominal, manifest build, the bench).
double MemberLoss(const sr::FrontMember& member);

// Complexities of the candidate members of a front, lowest loss (validation, else training)
// first: complexity >= options.min_complexity, loss <= options.max_loss_ratio x the best such
// loss, at most `count` of them.
std::vector<int> RankedComplexities(const sr::ParetoFront& front,
                                    const SelectNominalOptions& options, int count);

// The manifest with `options.pair` selecting the winner's members by complexity.
narx::ModelsManifest WithNominal(const narx::ModelsManifest& manifest, const std::string& pair,
                                 const NominalCandidate& winner);

}  // namespace srmpc::selection
