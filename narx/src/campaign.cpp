#include "srmpc/narx/campaign.h"

#include <atomic>
#include <chrono>
#include <cmath>

#include <tbb/task_arena.h>

#include "format.h"
#include "srmpc/common/error.h"
#include "srmpc/common/parallel.h"
#include "srmpc/common/random.h"
#include "srmpc/common/summary.h"
#include "srmpc/common/validation.h"
#include "srmpc/common/version.h"
#include "srmpc/esp_model/plant.h"
#include "srmpc/esp_model/sampled.h"
#include "srmpc/esp_model/steady_state.h"
#include "srmpc/esp_model/zones.h"

namespace srmpc::narx {
namespace {

// Disturbance trajectory of a campaign, one value per sample interval.
std::vector<esp::Disturbances> MakeDisturbances(const CampaignOptions& o) {
  const int n = o.excitation.num_samples;
  std::vector<esp::Disturbances> d(n, o.disturbances.nominal);
  if (o.disturbances.mode == DisturbanceMode::kNominal) return d;
  const auto& dc = o.disturbances;
  Rng rng(DeriveSeed(o.seed, "disturbances/" + o.name));
  const int p = dc.period_samples;
  const int knots = n / p + 2;
  std::vector<esp::Disturbances> knot(knots);
  for (auto& kv : knot) {
    kv.pm_Pa = dc.pm_min_Pa + rng.Uniform() * (dc.pm_max_Pa - dc.pm_min_Pa);
    kv.pr_Pa = dc.pr_min_Pa + rng.Uniform() * (dc.pr_max_Pa - dc.pr_min_Pa);
  }
  for (int k = 0; k < n; ++k) {
    const int i = k / p;
    const double w = static_cast<double>(k - i * p) / p;
    d[k].pm_Pa = (1 - w) * knot[i].pm_Pa + w * knot[i + 1].pm_Pa;
    d[k].pr_Pa = (1 - w) * knot[i].pr_Pa + w * knot[i + 1].pr_Pa;
  }
  return d;
}

bool ValidName(const std::string& s) {
  if (s.empty()) return false;
  for (const char c : s) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) return false;
  }
  return true;
}

nlohmann::json BoxJson(const esp::InputBox& b) {
  return {{"f_min_Hz", b.f_min_Hz},
          {"f_max_Hz", b.f_max_Hz},
          {"zc_min", b.zc_min},
          {"zc_max", b.zc_max}};
}

}  // namespace

const char* ToString(DisturbanceMode mode) {
  switch (mode) {
    case DisturbanceMode::kNominal:
      return "nominal";
    case DisturbanceMode::kSlowRandom:
      return "slow";
  }
  return "?";
}

std::string CampaignSummary::BriefReport() const {
  return BriefReportLine(ToString(status), message,
                         {{"samples", double(samples)},
                          {"integrator_steps", double(integrator_steps)},
                          {"wall_time_s", wall_time_s}});
}

const char* ToString(CampaignStatus status) {
  switch (status) {
    case CampaignStatus::kNotRun:
      return "not_run";
    case CampaignStatus::kSuccess:
      return "success";
    case CampaignStatus::kInvalidOptions:
      return "invalid_options";
    case CampaignStatus::kNoSteadyState:
      return "no_steady_state";
    case CampaignStatus::kIntegratorFailure:
      return "integrator_failure";
  }
  return "?";
}

bool DisturbanceOptions::IsValid(std::string* error) const {
  if (!std::isfinite(nominal.pm_Pa) || !std::isfinite(nominal.pr_Pa))
    return Fail(error, "disturbances.nominal: must be finite");
  if (!(std::isfinite(pm_min_Pa) && std::isfinite(pm_max_Pa) && pm_min_Pa <= pm_max_Pa))
    return Fail(error, "disturbances.pm_min_Pa: must be finite and <= pm_max_Pa (finite)");
  if (!(std::isfinite(pr_min_Pa) && std::isfinite(pr_max_Pa) && pr_min_Pa <= pr_max_Pa))
    return Fail(error, "disturbances.pr_min_Pa: must be finite and <= pr_max_Pa (finite)");
  if (period_samples < 1) return Fail(error, "disturbances.period_samples: must be >= 1");
  // Every pressure the campaign can apply must lie in the model's physical domain.
  std::string e;
  for (const esp::Disturbances& d : {nominal, esp::Disturbances{pm_min_Pa, pr_min_Pa},
                                     esp::Disturbances{pm_max_Pa, pr_max_Pa}}) {
    if (!esp::ValidateInputs(esp::Inputs(), d, &e)) return Fail(error, "disturbances: " + e);
  }
  return true;
}

bool CampaignOptions::IsValid(std::string* error) const {
  if (!ValidName(name)) {
    return Fail(error,
                "campaign.name: must be non-empty and use [A-Za-z0-9_-] (got '" + name + "')");
  }
  if (!excitation.IsValid(error)) return false;
  if (!(std::isfinite(sample_time_s) && sample_time_s > 0))
    return Fail(error, "campaign.sample_time_s: must be > 0");
  if (!(noise.sigma_H_m >= 0 && std::isfinite(noise.sigma_H_m)))
    return Fail(error, "campaign.noise.sigma_H_m: must be finite and >= 0");
  if (!(noise.sigma_qc_m3h >= 0 && std::isfinite(noise.sigma_qc_m3h)))
    return Fail(error, "campaign.noise.sigma_qc_m3h: must be finite and >= 0");
  if (!disturbances.IsValid(error)) return false;
  return simulator.IsValid(error);
}

const std::vector<std::string>& DefaultCampaignNames() {
  static const std::vector<std::string> names = {"single", "zone1", "zone2", "zone3", "zone4"};
  return names;
}

CampaignOptions DefaultCampaignOptions(const std::string& name) {
  CampaignOptions o;
  o.name = name;
  if (name == "single") {
    // The paper's data generation range: Zc 0.10-0.60 (a little beyond the 0.58 input bound).
    o.excitation.box = esp::InputBox{esp::kFMin, esp::kFMax, esp::kZcMin, 0.60};
  } else if (name.size() == 5 && name.rfind("zone", 0) == 0 && name[4] >= '1' && name[4] <= '4') {
    o.excitation.box = esp::ZoneBox(name[4] - '0');
  } else {
    throw Error("unknown campaign '" + name + "' (expected single, zone1, zone2, zone3 or zone4)");
  }
  return o;
}

Campaign RunCampaign(const esp::Model& model, const CampaignOptions& options,
                     const ProgressCallback& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  Campaign c;
  c.options = options;
  CampaignSummary& s = c.summary;
  const auto finish = [&](CampaignStatus status, std::string message) {
    s.status = status;
    s.message = std::move(message);
    s.samples = static_cast<long>(c.samples.size());
    s.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  std::string error;
  if (!options.IsValid(&error)) {
    finish(CampaignStatus::kInvalidOptions, error);
    return c;
  }

  c.excitation =
      GenerateExcitation(options.excitation, DeriveSeed(options.seed, "lhs/" + options.name));
  const std::vector<esp::Disturbances> d = MakeDisturbances(options);
  const int n = options.excitation.num_samples;
  const auto& box = options.excitation.box;
  const esp::Inputs u_start{0.5 * (box.f_min_Hz + box.f_max_Hz), 0.5 * (box.zc_min + box.zc_max)};
  const esp::SteadyState ss = esp::SolveSteadyState(model, u_start, d[0]);
  if (!ss.IsSolutionUsable()) {
    finish(CampaignStatus::kNoSteadyState,
           "campaign " + options.name + ": no steady state at the box centre: " + ss.message);
    return c;
  }
  esp::MeasurementNoise noise(options.noise.enabled ? options.noise.sigma_H_m : 0.0,
                              options.noise.enabled ? options.noise.sigma_qc_m3h : 0.0,
                              DeriveSeed(options.seed, "noise/" + options.name));
  esp::Simulator sim(model, options.simulator);
  esp::State x = ss.x;
  c.samples.reserve(n);
  constexpr int kProgressChunk = 1000;
  // Row k: the outputs at t_k (produced by row k-1's input and disturbances, held for Ts), then
  // row k's own input and disturbances.
  const esp::SampledRunSummary run =
      esp::SimulateSampled(&sim, &x, ss.y, n, [&](int k, const esp::Outputs& y) {
        CampaignSample row;
        row.t_s = k * options.sample_time_s;
        row.u = c.excitation.inputs[k];
        row.d = d[k];
        row.y_true = y;
        row.y = y;
        noise.Apply(&row.y);
        c.samples.push_back(row);
        if (progress && (k + 1) % kProgressChunk == 0) progress(kProgressChunk);
        return esp::SampleInterval{row.u, row.d, options.sample_time_s};
      });
  s.integrator_steps = run.integrator_steps;
  s.rhs_evaluations = run.rhs_evaluations;
  s.jacobian_evaluations = run.jacobian_evaluations;
  if (!run.ok) {
    finish(CampaignStatus::kIntegratorFailure,
           "campaign " + options.name + ": integration failed on the interval ending at sample " +
               std::to_string(run.failed_sample) + ": " + run.failed_step.message);
    return c;
  }
  if (progress && n % kProgressChunk != 0) progress(n % kProgressChunk);
  finish(CampaignStatus::kSuccess,
         "campaign " + options.name + ": " + std::to_string(n) + " samples simulated");
  return c;
}

std::vector<Campaign> RunCampaigns(const esp::Model& model,
                                   const std::vector<CampaignOptions>& options, int threads,
                                   const ProgressCallback& progress) {
  std::vector<Campaign> out(options.size());
  const auto body = [&] {
    // One task per campaign; each writes only its own slot.
    ParallelFor(size_t{0}, options.size(),
                [&](size_t i) { out[i] = RunCampaign(model, options[i], progress); });
  };
  if (threads > 0) {
    tbb::task_arena arena(threads);
    arena.execute(body);
  } else {
    body();
  }
  return out;
}

std::string CampaignCsv(const Campaign& c) {
  using internal::AppendNumber;
  static const std::string kColumns[] = {"t_s",     "f_Hz",    "zc",       "pm_Pa",      "pr_Pa",
                                         "H_m",     "qc_m3h",  "p_in_Pa",  "p_c_Pa",     "h_m",
                                         "q_m_m3s", "p_bh_Pa", "H_true_m", "qc_true_m3h"};
  const std::string file = "campaign.csv of campaign " + c.options.name;
  const bool noisy = c.options.noise.enabled;
  std::string s;
  s.reserve(c.samples.size() * (noisy ? 280 : 240) + 128);
  s += "t_s,f_Hz,zc,pm_Pa,pr_Pa,H_m,qc_m3h,p_in_Pa,p_c_Pa,h_m,q_m_m3s,p_bh_Pa";
  s += noisy ? ",H_true_m,qc_true_m3h\n" : "\n";
  for (std::size_t i = 0; i < c.samples.size(); ++i) {
    const auto& r = c.samples[i];
    const double v[] = {r.t_s,      r.u.f_Hz,    r.u.zc,     r.d.pm_Pa, r.d.pr_Pa,   r.y.H_m,
                        r.y.qc_m3h, r.y.p_in_Pa, r.y.p_c_Pa, r.y.h_m,   r.y.q_m_m3s, r.y.p_bh_Pa};
    for (size_t j = 0; j < std::size(v); ++j) {
      if (j) s += ',';
      AppendNumber(&s, v[j], file, kColumns[j], i);
    }
    if (noisy) {
      s += ',';
      AppendNumber(&s, r.y_true.H_m, file, kColumns[12], i);
      s += ',';
      AppendNumber(&s, r.y_true.qc_m3h, file, kColumns[13], i);
    }
    s += '\n';
  }
  return s;
}

nlohmann::json CampaignJson(const Campaign& c) {
  const CampaignOptions& o = c.options;
  nlohmann::json columns = nlohmann::json::array();
  const auto col = [&](const char* name, const char* unit, const char* what) {
    columns.push_back({{"name", name}, {"unit", unit}, {"description", what}});
  };
  col("t_s", "s", "sample time t_k = k Ts");
  col("f_Hz", "Hz", "pump frequency applied over [t_k, t_k+1)");
  col("zc", "fraction", "choke opening applied over [t_k, t_k+1)");
  col("pm_Pa", "Pa g", "manifold pressure over [t_k, t_k+1)");
  col("pr_Pa", "Pa g", "reservoir pressure over [t_k, t_k+1)");
  col("H_m", "m", "pump head at t_k");
  col("qc_m3h", "m3/h", "production flow through the choke at t_k");
  col("p_in_Pa", "Pa g", "pump intake pressure at t_k");
  col("p_c_Pa", "Pa g", "choke (wellhead) pressure at t_k");
  col("h_m", "m", "annulus level above the intake at t_k");
  col("q_m_m3s", "m3/s", "pump flow at t_k");
  col("p_bh_Pa", "Pa g", "bottom-hole pressure at t_k");
  if (o.noise.enabled) {
    col("H_true_m", "m", "noise-free pump head at t_k");
    col("qc_true_m3h", "m3/h", "noise-free production flow at t_k");
  }
  const auto& e = o.excitation;
  const auto& dist = o.disturbances;
  return {
      {"schema", kCampaignSchema},
      {"schema_version", kCampaignSchemaVersion},
      {"producer", kProducer},
      {"campaign", o.name},
      {"seed", o.seed},
      {"rng", kRngName},
      {"stream_seeds",
       {{"lhs", DeriveSeed(o.seed, "lhs/" + o.name)},
        {"noise", DeriveSeed(o.seed, "noise/" + o.name)},
        {"disturbances", DeriveSeed(o.seed, "disturbances/" + o.name)}}},
      {"box", BoxJson(e.box)},
      {"num_samples", e.num_samples},
      {"sample_time_s", o.sample_time_s},
      {"file", "campaign.csv"},
      {"time_column", "t_s"},
      {"input_timing", "from_sample"},
      {"record_convention",
       "row k: outputs measured at t_k = k Ts (produced by the input of row k-1); inputs and "
       "disturbances applied from t_k over [t_k, t_k+1). Row 0 is the steady state at the box "
       "centre."},
      {"start_inputs",
       {{"f_Hz", 0.5 * (e.box.f_min_Hz + e.box.f_max_Hz)},
        {"zc", 0.5 * (e.box.zc_min + e.box.zc_max)}}},
      {"generator",
       {{"method", "latin_hypercube_piecewise_constant"},
        {"hold_min_samples", e.hold_min_samples},
        {"hold_max_samples", e.hold_max_samples},
        {"lhs_points", c.excitation.lhs_points},
        {"segments", c.excitation.segments.size()},
        {"noise",
         {{"enabled", o.noise.enabled},
          {"sigma_H_m", o.noise.sigma_H_m},
          {"sigma_qc_m3h", o.noise.sigma_qc_m3h}}},
        {"disturbances",
         {{"mode", ToString(dist.mode)},
          {"nominal_pm_Pa", dist.nominal.pm_Pa},
          {"nominal_pr_Pa", dist.nominal.pr_Pa},
          {"pm_range_Pa", {dist.pm_min_Pa, dist.pm_max_Pa}},
          {"pr_range_Pa", {dist.pr_min_Pa, dist.pr_max_Pa}},
          {"period_samples", dist.period_samples}}},
        {"simulator",
         {{"integrator", "CVODES BDF, restarted every sample"},
          {"rtol", o.simulator.rtol},
          {"atol", o.simulator.atol}}}}},
      {"columns", columns},
      {"status", ToString(c.summary.status)},
      {"samples", c.samples.size()},
  };
}

}  // namespace srmpc::narx
