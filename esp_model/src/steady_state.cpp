#include "srmpc/esp_model/steady_state.h"

#include <cmath>
#include <sstream>

#include "brent.h"
#include "srmpc/common/summary.h"
#include "srmpc/esp_model/zones.h"

namespace srmpc::esp {
namespace {

// R(q) is strictly decreasing on the physical branch of the pump curve (p_bh falls, p_c and F
// rise, H falls while q0 is left of the curve's turning point), so the first sign change on
// (0, q_hi] is the only one there. A short scan still guards the bracket against rounding.
constexpr int kScanIntervals = 16;

std::string Fmt(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

}  // namespace

std::string SteadyState::BriefReport() const {
  return BriefReportLine(ToString(status), message,
                         {{"iterations", double(iterations)}, {"residual_Pa", residual_Pa}});
}

std::string InverseSolution::BriefReport() const {
  return BriefReportLine(ToString(status), message,
                         {{"zone", double(zone)}, {"reachable", reachable ? 1.0 : 0.0}});
}

const char* ToString(SteadyStateStatus status) {
  switch (status) {
    case SteadyStateStatus::kNotRun:
      return "not_run";
    case SteadyStateStatus::kSolved:
      return "solved";
    case SteadyStateStatus::kNoRoot:
      return "no_root";
    case SteadyStateStatus::kInvalidInput:
      return "invalid_input";
  }
  return "unknown";
}

double SteadyStateResidual(const Model& model, const Inputs& u, const Disturbances& d, double q) {
  const Parameters& p = model.params();
  const double p_bh = d.pr_Pa - q / p.IP;
  const double r = q / (p.k_c * u.zc);
  const double p_c = d.pm_Pa + r * r;
  return p_bh - p_c - model.HydrostaticPressure() + model.rho_g() * model.Head(u.f_Hz, q) -
         model.Friction(q);
}

SteadyState SolveSteadyState(const Model& model, const Inputs& u, const Disturbances& d) {
  SteadyState ss;
  std::string error;
  if (!ValidateInputs(u, d, &error)) {
    ss.status = SteadyStateStatus::kInvalidInput;
    ss.message = error;
    return ss;
  }
  const Parameters& p = model.params();
  const double q_max = p.IP * d.pr_Pa;  // the inflow with zero bottom-hole pressure
  if (!(q_max > 0)) {
    ss.status = SteadyStateStatus::kNoRoot;
    ss.message = "reservoir pressure p_r <= 0: no inflow";
    return ss;
  }
  const auto R = [&](double q) { return SteadyStateResidual(model, u, d, q); };
  if (!(R(0.0) > 0)) {
    ss.status = SteadyStateStatus::kNoRoot;
    ss.message = "no flow: at f = " + Fmt(u.f_Hz) + " Hz the pump cannot lift the column";
    return ss;
  }
  // The flow must stay on the physical part of the pump curve: q0 below the turning point.
  const double q_physical =
      model.HeadCurveTurningPoint() * model.derived().Cq * p.wear * u.f_Hz / p.f0;
  const double q_hi = std::min(q_max, q_physical);
  const auto br = internal::FirstSignChange(R, 0.0, q_hi, kScanIntervals);
  if (!br.found) {
    ss.status = SteadyStateStatus::kNoRoot;
    ss.message = "no steady state on the physical branch of the pump curve";
    return ss;
  }
  const auto root = internal::BrentRoot(R, br.a, br.b, br.fa, br.fb);
  const double q = root.x;
  ss.iterations = root.iterations;
  ss.residual_Pa = root.fx;
  const double p_bh = d.pr_Pa - q / p.IP;
  const double r = q / (p.k_c * u.zc);
  ss.x[0] = p_bh / model.rho_g() - (p.h_r - p.h_p);
  ss.x[1] = d.pm_Pa + r * r;
  ss.x[2] = q;
  ss.y = model.Evaluate(ss.x, u, d);
  ss.status = SteadyStateStatus::kSolved;
  ss.message = "solved";
  return ss;
}

InverseSolution SolveInverse(const Model& model, double H_m, double qc_m3h, const Disturbances& d) {
  InverseSolution inv;
  if (!std::isfinite(H_m) || H_m <= 0 || !std::isfinite(qc_m3h) || qc_m3h <= 0) {
    inv.status = SteadyStateStatus::kInvalidInput;
    inv.message = "set-point H = " + Fmt(H_m) + " m, q_c = " + Fmt(qc_m3h) +
                  " m3/h: both must be finite and > 0";
    return inv;
  }
  if (!std::isfinite(d.pm_Pa) || !std::isfinite(d.pr_Pa)) {
    inv.status = SteadyStateStatus::kInvalidInput;
    inv.message = "disturbances p_m and p_r must be finite";
    return inv;
  }
  const Parameters& p = model.params();
  const double q = qc_m3h / 3600.0;
  // H(f, q) - H* is increasing in f wherever q0 is left of the turning point of the curve, so
  // the root is unique on (f_lo, inf).
  const double f_lo = p.f0 * q / (model.derived().Cq * p.wear * model.HeadCurveTurningPoint());
  const auto g = [&](double f) { return model.Head(f, q) - H_m; };
  double a = f_lo * (1 + 1e-9), ga = g(a);
  double b = std::max(2 * a, p.f0), gb = g(b);
  for (int i = 0; i < 60 && gb < 0; ++i) {
    a = b;
    ga = gb;
    b *= 2;
    gb = g(b);
  }
  if (!(ga < 0 && gb >= 0)) {
    inv.status = SteadyStateStatus::kNoRoot;
    inv.message = "no frequency gives H = " + Fmt(H_m) + " m at q = " + Fmt(qc_m3h) + " m3/h";
    return inv;
  }
  const double f = internal::BrentRoot(g, a, b, ga, gb).x;
  const double p_c =
      d.pr_Pa - q / p.IP - model.HydrostaticPressure() + model.rho_g() * H_m - model.Friction(q);
  if (!(p_c > d.pm_Pa)) {
    inv.status = SteadyStateStatus::kNoRoot;
    inv.message =
        "set-point needs a choke pressure below the manifold pressure (p_c = " + Fmt(p_c) +
        " Pa <= p_m)";
    inv.u = {f, 1.0};
    return inv;
  }
  inv.u = {f, q / (p.k_c * std::sqrt(p_c - d.pm_Pa))};
  const double p_bh = d.pr_Pa - q / p.IP;
  inv.x[0] = p_bh / model.rho_g() - (p.h_r - p.h_p);
  inv.x[1] = p_c;
  inv.x[2] = q;
  inv.zone = ClassifyZone(inv.u);
  inv.reachable = InputBox().Contains(inv.u, 1e-9);
  if (inv.u.zc > 1) {
    inv.status = SteadyStateStatus::kNoRoot;
    inv.message = "set-point needs a choke opening Zc = " + Fmt(inv.u.zc) + " > 1";
    inv.reachable = false;
    return inv;
  }
  inv.y = model.Evaluate(inv.x, inv.u, d);
  inv.status = SteadyStateStatus::kSolved;
  inv.message = inv.reachable ? "solved" : "solved, but the inputs are outside the input box";
  return inv;
}

}  // namespace srmpc::esp
