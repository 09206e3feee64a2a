#include "srmpc/selection/risk_curve.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <optional>
#include <sstream>

#include <tbb/global_control.h>

#include "srmpc/common/error.h"
#include "srmpc/common/format.h"
#include "srmpc/common/parallel.h"
#include "srmpc/common/validation.h"

namespace srmpc::selection {
namespace {

// One controller variant of the curve: its key in the report, the risk (0 for the two
// references) and the manifest it runs.
struct Variant {
  std::string key;
  double risk = 0;
  narx::ModelsManifest manifest;
};

std::string RiskKey(double risk) { return "eps_" + FormatNumber(risk); }

std::vector<Variant> Variants(const narx::ModelsManifest& calibrated, const Calibration& cal,
                              const std::vector<double>& risks, nlohmann::json* not_certified) {
  std::vector<Variant> v;
  narx::ModelsManifest paper = calibrated;
  paper.controller_options = nullptr;
  v.push_back({"paper", 0, paper});
  narx::ModelsManifest estimator = calibrated;
  estimator.controller_options = EstimatorOptions(cal.options.offset_filter, cal.kalman);
  v.push_back({"estimator", 0, estimator});
  for (double r : risks) {
    narx::ModelsManifest m = calibrated;
    try {
      m.controller_options = CalibratedControllerOptions(cal, r);
    } catch (const Error& e) {  // too few scores, or a back-off beyond the guarantee's reach
      not_certified->push_back({{"risk", r}, {"reason", e.what()}});
      continue;
    }
    v.push_back({RiskKey(r), r, m});
  }
  return v;
}

// Mean IAE of H of variant `key` over the episodes where it and the paper form both finished,
// divided by the paper form's over the same episodes.
double PairedIaeRatio(const std::vector<rnmpc::EpisodeRow>& rows, int num_variants, int index) {
  double a = 0, b = 0;
  for (std::size_t e = 0; e + num_variants <= rows.size(); e += num_variants) {
    const auto& paper = rows[e];
    const auto& row = rows[e + index];
    if (!paper.finished || !row.finished) continue;
    a += row.iae_H;
    b += paper.iae_H;
  }
  return b > 0 ? a / b : 0.0;
}

// Holm's step-down correction: significant[i] for p[i] at family level alpha.
std::vector<bool> Holm(const std::vector<double>& p, double alpha) {
  std::vector<std::size_t> order(p.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p[a] < p[b]; });
  std::vector<bool> significant(p.size(), false);
  for (std::size_t r = 0; r < order.size(); ++r) {
    if (p[order[r]] > alpha / static_cast<double>(order.size() - r)) break;
    significant[order[r]] = true;
  }
  return significant;
}

nlohmann::json PairedWithPaper(const nlohmann::json& aggregate, const std::string& key) {
  for (const auto& pair : aggregate["paired"]) {
    if (pair["a"] == "paper" && pair["b"] == key) return pair;
  }
  return nullptr;
}

nlohmann::json CurveRows(const nlohmann::json& aggregate, const std::vector<Variant>& variants,
                         const std::vector<rnmpc::EpisodeRow>& rows) {
  std::vector<double> p;
  for (std::size_t i = 2; i < variants.size(); ++i) {
    p.push_back(PairedWithPaper(aggregate, variants[i].key)["mcnemar_p"].get<double>());
  }
  const std::vector<bool> significant = Holm(p, 0.05);
  nlohmann::json curve = nlohmann::json::array();
  for (std::size_t i = 1; i < variants.size(); ++i) {
    const auto& c = aggregate["per_controller"][variants[i].key];
    const auto paired = PairedWithPaper(aggregate, variants[i].key);
    nlohmann::json row = {
        {"key", variants[i].key},
        {"risk", variants[i].risk},
        {"violation_episode_rate", c["violation_episode_rate"]},
        {"violation_episode_rate_ci95", c["violation_episode_rate_ci95"]},
        {"violation_samples_per_1000", c["violation_samples_per_1000"]},
        {"worst_violation_m", c["worst_violation_m"]},
        {"iae_mean", c["iae_mean"]},
        {"iae_H_ratio_vs_paper", PairedIaeRatio(rows, static_cast<int>(variants.size()), int(i))},
        {"only_paper_violates", paired["only_a_violates"]},
        {"only_this_violates", paired["only_b_violates"]},
        {"mcnemar_p_vs_paper", paired["mcnemar_p"]},
        {"solve_time_ms", c["solve_time_ms"]}};
    if (i >= 2) {
      row["holm_significant"] = static_cast<bool>(significant[i - 2]);
      // Holds when the measured rate is within its risk: the interval reaches EPS.
      row["calibration_holds"] =
          c["violation_episode_rate_ci95"][0].get<double>() <= variants[i].risk;
    }
    curve.push_back(row);
  }
  return curve;
}

}  // namespace

bool RiskCurveOptions::IsValid(std::string* error) const {
  if (risks.empty()) return Fail(error, "risk_curve.risks: must name at least one risk");
  for (double r : risks) {
    if (!(r > 0 && r < 1)) return Fail(error, "risk_curve.risks: each must be in (0, 1)");
  }
  if (episodes < 1) return Fail(error, "risk_curve.episodes: must be >= 1");
  if (threads < 0) return Fail(error, "risk_curve.threads: must be >= 0");
  return config.IsValid(error);
}

RiskCurveResult RunRiskCurve(const esp::Model& nominal, const narx::ModelsManifest& manifest,
                             const RiskCurveOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw Error(error);
  const Calibration cal = CalibrationFromManifest(manifest);
  if (cal.options.seed == options.seed) {
    throw Error("risk-curve: --seed " + std::to_string(options.seed) +
                " is the calibration's seed; evaluate on episodes the calibration never saw");
  }
  nlohmann::json not_certified = nlohmann::json::array();
  const std::vector<Variant> variants = Variants(manifest, cal, options.risks, &not_certified);
  std::string ensemble;
  for (int z : cal.options.ensemble) ensemble += (ensemble.empty() ? "" : ",") + std::to_string(z);
  const auto controllers = rnmpc::ParseCampaignControllers(cal.options.controller, ensemble);
  const int nv = static_cast<int>(variants.size());
  RiskCurveResult result;
  result.rows.resize(static_cast<std::size_t>(options.episodes) * nv);
  std::optional<tbb::global_control> threads;  // 0: TBB's default, all cores
  if (options.threads > 0) {
    threads.emplace(tbb::global_control::max_allowed_parallelism, options.threads);
  }
  // Each episode is drawn once and run by every variant.
  std::vector<rnmpc::EpisodeDraw> draws(options.episodes);
  ParallelFor(0, options.episodes, [&](int e) {
    draws[e] = rnmpc::DrawEpisode(options.config, nominal, options.seed, e);
  });
  ParallelFor(0, options.episodes * nv, [&](int task) {
    const int e = task / nv, v = task % nv;
    rnmpc::CampaignController c = controllers.at(0);
    c.key = variants[v].key;
    result.rows[task] = rnmpc::RunEpisode(draws[e], nominal, c, &variants[v].manifest);
  });
  rnmpc::CampaignInfo info;
  info.seed = options.seed;
  info.episodes = options.episodes;
  for (const auto& v : variants) info.controllers.push_back(v.key);
  info.config = options.config;
  info.models = manifest.source;
  const nlohmann::json aggregate = rnmpc::AggregateCampaign(info, result.rows);
  result.report = {{"schema", kRiskCurveSchema},
                   {"schema_version", kRiskCurveSchemaVersion},
                   {"controller", cal.options.controller},
                   {"ensemble", cal.options.ensemble},
                   {"calibration_seed", cal.options.seed},
                   {"calibration_episodes", cal.options.episodes},
                   {"calibration_scores", static_cast<int>(cal.scores.size())},
                   {"evaluation_seed", options.seed},
                   {"episodes", options.episodes},
                   {"curve", CurveRows(aggregate, variants, result.rows)},
                   {"not_certified", not_certified},
                   {"aggregate", aggregate}};
  return result;
}

std::string RiskCurveMarkdown(const nlohmann::json& report) {
  std::ostringstream md;
  md << "# Risk–performance curve\n\n"
     << report["controller"].get<std::string>() << ", calibrated on "
     << report["calibration_episodes"] << " episodes (seed " << report["calibration_seed"]
     << "), evaluated on " << report["episodes"] << " fresh episodes (seed "
     << report["evaluation_seed"] << "); paired against the paper form (`paper`).\n\n";
  const auto& paper = report["aggregate"]["per_controller"]["paper"];
  const auto rate = [](const nlohmann::json& c) {
    const auto& ci = c["violation_episode_rate_ci95"];
    return FormatNumberDigits(100 * c["violation_episode_rate"].get<double>(), 3) + " % [" +
           FormatNumberDigits(100 * ci[0].get<double>(), 3) + ", " +
           FormatNumberDigits(100 * ci[1].get<double>(), 3) + "]";
  };
  md << "| variant | risk | violating episodes (95 % Wilson) | viol. samples / 1000 | worst [m] "
        "| mean IAE H | IAE H / paper | only paper / only this | McNemar p | Holm | holds | "
        "solve mean / p99 / max [ms] |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  md << "| paper | – | " << rate(paper) << " | "
     << FormatNumberDigits(paper["violation_samples_per_1000"].get<double>(), 3) << " | "
     << FormatNumberDigits(paper["worst_violation_m"].get<double>(), 3) << " | "
     << FormatNumberDigits(paper["iae_mean"]["H_m"].get<double>(), 4) << " | 1 | – | – | – | – | "
     << FormatNumberDigits(paper["solve_time_ms"]["mean"].get<double>(), 3) << " / "
     << FormatNumberDigits(paper["solve_time_ms"]["p99"].get<double>(), 3) << " / "
     << FormatNumberDigits(paper["solve_time_ms"]["max"].get<double>(), 3) << " |\n";
  for (const auto& row : report["curve"]) {
    const auto& c = report["aggregate"]["per_controller"][row["key"].get<std::string>()];
    const double risk = row["risk"].get<double>();
    md << "| " << row["key"].get<std::string>() << " | "
       << (risk > 0 ? FormatNumber(risk) : std::string("–")) << " | " << rate(c) << " | "
       << FormatNumberDigits(row["violation_samples_per_1000"].get<double>(), 3) << " | "
       << FormatNumberDigits(row["worst_violation_m"].get<double>(), 3) << " | "
       << FormatNumberDigits(row["iae_mean"]["H_m"].get<double>(), 4) << " | "
       << FormatNumberDigits(row["iae_H_ratio_vs_paper"].get<double>(), 3) << " | "
       << row["only_paper_violates"] << " / " << row["only_this_violates"] << " | "
       << FormatNumberDigits(row["mcnemar_p_vs_paper"].get<double>(), 3) << " | "
       << (row.contains("holm_significant") ? (row["holm_significant"].get<bool>() ? "yes" : "no")
                                            : "–")
       << " | "
       << (row.contains("calibration_holds") ? (row["calibration_holds"].get<bool>() ? "yes" : "no")
                                             : "–")
       << " | " << FormatNumberDigits(c["solve_time_ms"]["mean"].get<double>(), 3) << " / "
       << FormatNumberDigits(c["solve_time_ms"]["p99"].get<double>(), 3) << " / "
       << FormatNumberDigits(c["solve_time_ms"]["max"].get<double>(), 3) << " |\n";
  }
  for (const auto& n : report["not_certified"]) {
    md << "\nRisk " << FormatNumber(n["risk"].get<double>())
       << " not certified: " << n["reason"].get<std::string>() << "\n";
  }
  return md.str();
}

}  // namespace srmpc::selection
