#include "srmpc/esp_model/parameters.h"

#include <cmath>
#include <numbers>
#include <sstream>

#include "srmpc/common/validation.h"

namespace srmpc::esp {
namespace {

bool Positive(const char* name, double v, std::string* error) {
  if (std::isfinite(v) && v > 0) return true;
  if (error) {
    std::ostringstream s;
    s.precision(17);
    s << "parameters." << name << ": must be finite and > 0 (got " << v << ")";
    *error = s.str();
  }
  return false;
}

bool Finite(const char* name, double v, std::string* error) {
  if (std::isfinite(v)) return true;
  return Fail(error, std::string("parameters.") + name + ": must be finite");
}

}  // namespace

bool Parameters::IsValid(std::string* error) const {
  if (!Positive("g", g, error) || !Positive("rho", rho, error) || !Positive("mu", mu, error) ||
      !Positive("beta", beta, error) || !Positive("r1", r1, error) || !Positive("r2", r2, error) ||
      !Positive("l1", l1, error) || !Positive("l2", l2, error) ||
      !Positive("A_ann", A_ann, error) || !Positive("k_c", k_c, error) ||
      !Positive("IP", IP, error) || !Positive("f0", f0, error) ||
      !Positive("H_bep_ft", H_bep_ft, error) || !Positive("Q_bep_bbl_d", Q_bep_bbl_d, error) ||
      !Positive("q0_min", q0_min, error) || !Positive("q0_max", q0_max, error)) {
    return false;
  }
  if (!Finite("h_r", h_r, error) || !Finite("h_p", h_p, error) || !Finite("h_c", h_c, error) ||
      !Finite("a4", a4, error) || !Finite("a3", a3, error) || !Finite("a2", a2, error) ||
      !Finite("a1", a1, error) || !Finite("a0", a0, error)) {
    return false;
  }
  if (!(h_r > h_p && h_p >= h_c))
    return Fail(error, "parameters.h_r, h_p, h_c: must satisfy h_r > h_p >= h_c");
  if (!(wear > 0 && wear <= 1)) {
    std::ostringstream s;
    s.precision(17);
    s << "parameters.wear: must be in (0, 1] (1: a new pump; got " << wear << ")";
    return Fail(error, s.str());
  }
  if (!(q0_min < q0_max)) return Fail(error, "parameters.q0_min: must be < q0_max");
  const DerivedConstants d = Derive(*this);
  if (!(d.Cq > 0 && d.CH > 0)) {
    return Fail(
        error,
        "parameters.mu: must keep the viscosity correction factors Cq and CH > 0 (too large for "
        "this pump)");
  }
  return true;
}

DerivedConstants Derive(const Parameters& p) {
  using std::numbers::pi;
  DerivedConstants d;
  d.V1 = p.l1 * pi * p.r1 * p.r1;
  d.V2 = p.l2 * pi * p.r2 * p.r2;
  d.l_bar = 0.5 * (p.l1 + p.l2);
  d.r_bar = (p.r1 * p.l1 + p.r2 * p.l2) / (p.l1 + p.l2);
  d.A_bar = pi * d.r_bar * d.r_bar;
  d.rho_bar = (p.rho * d.V1 + p.rho * d.V2) / (d.V1 + d.V2);
  d.M = d.rho_bar * d.l_bar / d.A_bar;
  d.y_v = -112.1374 + 6.6504 * std::log(p.H_bep_ft) + 12.8429 * std::log(p.Q_bep_bbl_d);
  d.Q_v = std::exp((39.5276 + 26.5605 * std::log(1000.0 * p.mu) - d.y_v) / 51.6565);
  d.Cq = 1.0 - 4.0327e-3 * d.Q_v - 1.7240e-4 * d.Q_v * d.Q_v;
  d.CH = 1.0 - 4.4723e-3 * d.Q_v - 4.1800e-5 * d.Q_v * d.Q_v;
  const double D1 = 2 * p.r1, D2 = 2 * p.r2;
  d.laminar_friction =
      128.0 * p.mu / pi * (p.l1 / (D1 * D1 * D1 * D1) + p.l2 / (D2 * D2 * D2 * D2));
  return d;
}

}  // namespace srmpc::esp
