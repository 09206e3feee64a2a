#include "srmpc/esp_model/perturbation.h"

#include <cmath>
#include <sstream>

#include "srmpc/common/validation.h"

namespace srmpc::esp {
namespace {

// "perturbation.<field>: <rule> (got v)", through the one validation helper.
bool FailField(std::string* error, const std::string& field, double v, const char* rule) {
  std::ostringstream s;
  s.precision(17);
  s << "perturbation." << field << ": " << rule << " (got " << v << ")";
  return Fail(error, s.str());
}

}  // namespace

Parameters Perturbation::Apply(const Parameters& nominal) const {
  Parameters p = nominal;
  p.wear = wear;
  p.mu = nominal.mu * mu_scale;
  p.rho = nominal.rho * rho_scale;
  p.IP = nominal.IP * IP_scale;
  p.k_c = nominal.k_c * kc_scale;
  return p;
}

Disturbances Perturbation::Apply(const Disturbances& nominal) const {
  return {nominal.pm_Pa + dpm_Pa, nominal.pr_Pa + dpr_Pa};
}

bool Perturbation::IsValid(const Parameters& nominal, const Disturbances& nominal_d,
                           std::string* error) const {
  if (!(std::isfinite(wear) && wear > 0 && wear <= 1)) {
    return FailField(error, "wear", wear, "must be in (0, 1] (1: a new pump)");
  }
  const struct {
    const char* name;
    double v;
  } factors[] = {{"mu_scale", mu_scale},
                 {"rho_scale", rho_scale},
                 {"IP_scale", IP_scale},
                 {"kc_scale", kc_scale}};
  for (const auto& f : factors) {
    if (!(std::isfinite(f.v) && f.v > 0))
      return FailField(error, f.name, f.v, "must be finite and > 0");
  }
  if (!std::isfinite(dpr_Pa)) return FailField(error, "dpr_Pa", dpr_Pa, "must be finite");
  if (!std::isfinite(dpm_Pa)) return FailField(error, "dpm_Pa", dpm_Pa, "must be finite");
  std::string inner;
  if (!Apply(nominal).IsValid(&inner)) {
    return Fail(error, "perturbation: the perturbed parameters are not physical: " + inner);
  }
  const Disturbances d = Apply(nominal_d);
  if (!(d.pr_Pa > 0)) {
    return FailField(error, "dpr_Pa", dpr_Pa, "gives a reservoir pressure p_r <= 0 Pa g");
  }
  if (!(d.pm_Pa > -101325.0)) {
    return FailField(error, "dpm_Pa", dpm_Pa, "gives a manifold pressure below vacuum");
  }
  if (!(d.pr_Pa > d.pm_Pa)) {
    return FailField(error, "dpr_Pa", dpr_Pa, "gives p_r <= p_m: the well cannot flow");
  }
  return true;
}

}  // namespace srmpc::esp
