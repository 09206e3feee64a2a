#include "srmpc/selection/select_nominal.h"

#include <algorithm>
#include <cmath>

#include "srmpc/common/error.h"
#include "srmpc/common/validation.h"
#include "srmpc/rnmpc/closed_loop.h"
#include "srmpc/rnmpc/controllers.h"
#include "srmpc/sr_engine/pareto.h"

namespace srmpc::selection {

using rnmpc::ClosedLoopCallbacks;
using rnmpc::ClosedLoopResult;
using rnmpc::Controller;
using rnmpc::ControllerConfig;
using rnmpc::ControllerKind;
using rnmpc::NmpcOptions;
using rnmpc::RunMetrics;
using rnmpc::ScenarioSpec;
namespace {

double Tracking(const RunMetrics& m) {
  double total = 0;
  for (int i = 0; i < 2; ++i) {
    double iae = 0, ref = 0;
    int n = 0;
    for (const auto& s : m.segments) {
      iae += s.iae[i];
      ref += std::abs(s.setpoint[i]) * (s.end_k - s.start_k + 1);
      n += s.end_k - s.start_k + 1;
    }
    total += n > 0 && ref > 0 ? iae / (ref / n) : 0.0;
  }
  return total;
}

}  // namespace

bool SelectNominalOptions::IsValid(std::string* error) const {
  if (pair.empty()) return Fail(error, "select_nominal.pair: must not be empty");
  if (per_output < 1) return Fail(error, "select_nominal.per_output: must be >= 1");
  if (!(max_loss_ratio >= 1)) return Fail(error, "select_nominal.max_loss_ratio: must be >= 1");
  if (min_complexity < 1) return Fail(error, "select_nominal.min_complexity: must be >= 1");
  return true;
}

double MemberLoss(const sr::FrontMember& m) {
  return std::isfinite(m.validation_loss) ? m.validation_loss : m.loss;
}

std::vector<int> RankedComplexities(const sr::ParetoFront& front, const SelectNominalOptions& o,
                                    int count) {
  const auto loss = MemberLoss;
  double best = INFINITY;
  for (const auto& m : front.members) {
    if (m.complexity >= o.min_complexity) best = std::min(best, loss(m));
  }
  std::vector<const sr::FrontMember*> ok;
  for (const auto& m : front.members) {
    if (m.complexity >= o.min_complexity && loss(m) <= o.max_loss_ratio * best) ok.push_back(&m);
  }
  std::stable_sort(ok.begin(), ok.end(), [&](const sr::FrontMember* a, const sr::FrontMember* b) {
    return loss(*a) < loss(*b);
  });
  std::vector<int> out;
  for (size_t i = 0; i < ok.size() && static_cast<int>(i) < count; ++i) {
    out.push_back(ok[i]->complexity);
  }
  return out;
}

narx::ModelsManifest WithNominal(const narx::ModelsManifest& manifest, const std::string& pair,
                                 const NominalCandidate& winner) {
  narx::ModelsManifest m = manifest;
  const auto it = m.pairs.find(pair);
  if (it == m.pairs.end()) throw Error(manifest.source + ": no pair '" + pair + "' in \"pairs\"");
  it->second.models.at("H").select = sr::MemberSelection::Complexity(winner.H_complexity);
  it->second.models.at("qc").select = sr::MemberSelection::Complexity(winner.qc_complexity);
  return m;
}

SelectNominalResult SelectNominal(const esp::Model& plant_model,
                                  const narx::ModelsManifest& manifest, const ScenarioSpec& spec,
                                  const SelectNominalOptions& options, const NmpcOptions& base) {
  std::string error;
  if (!options.IsValid(&error)) throw Error(error);
  const auto it = manifest.pairs.find(options.pair);
  if (it == manifest.pairs.end()) {
    throw Error(manifest.source + ": no pair '" + options.pair + "' in \"pairs\"");
  }
  const auto& models = it->second.models;
  if (!models.count("H") || !models.count("qc")) {
    throw Error(manifest.source + ": pairs." + options.pair + " needs models for H and qc");
  }
  const sr::ParetoFront fh = sr::ReadFront(manifest.ResolveFront(models.at("H").front));
  const sr::ParetoFront fq = sr::ReadFront(manifest.ResolveFront(models.at("qc").front));
  std::vector<int> ch = RankedComplexities(fh, options, options.per_output);
  std::vector<int> cq = RankedComplexities(fq, options, options.per_output);
  // The pair's current members always compete, so that the test can only confirm or improve
  // the manifest's choice.
  const auto current = [&](const sr::ParetoFront& f, const std::string& out,
                           std::vector<int>* list) {
    const narx::ManifestModel& mm = models.at(out);
    const int c = f.members[sr::SelectMember(f, mm.select, mm.front)].complexity;
    if (std::find(list->begin(), list->end(), c) == list->end()) list->insert(list->begin(), c);
  };
  current(fh, "H", &ch);
  current(fq, "qc", &cq);

  SelectNominalResult result;
  for (int h : ch) {
    for (int q : cq) {
      NominalCandidate c;
      c.H_complexity = h;
      c.qc_complexity = q;
      try {
        narx::ModelsManifest trial = WithNominal(manifest, options.pair, c);
        ControllerConfig cfg;
        cfg.kind = ControllerKind::kNmpcSrm;
        cfg.nominal_pair = options.pair;
        Controller ctl = MakeController(plant_model, spec, cfg, &trial, base);
        const ClosedLoopResult run = RunClosedLoop(plant_model, spec, ctl.nmpc.get());
        c.metrics = run.metrics;
        c.tracking = Tracking(run.metrics);
        c.admissible = run.metrics.violation_samples == 0 && run.metrics.fallbacks == 0 &&
                       std::isfinite(c.tracking);
      } catch (const std::exception& e) {
        c.error = e.what();
      }
      result.candidates.push_back(c);
    }
  }
  for (int i = 0; i < static_cast<int>(result.candidates.size()); ++i) {
    const auto& c = result.candidates[i];
    if (!c.admissible) continue;
    if (result.best < 0 || c.tracking < result.candidates[result.best].tracking) result.best = i;
  }
  return result;
}

}  // namespace srmpc::selection
