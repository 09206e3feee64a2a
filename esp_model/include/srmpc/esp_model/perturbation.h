// Plant-model mismatch for robustness campaigns (docs/robustness.md): a perturbed plant is the
// nominal Parameters with pump wear, fluid properties, well productivity and choke constant
// moved, plus offsets on the reservoir and manifold pressures. Everything downstream (Model,
// Simulator, Plant, SolveSteadyState, SolveInverse, Envelope) takes the perturbed Parameters /
// Model it is given; nothing reads the nominal constants behind its back.
#pragma once

#include <string>

#include "srmpc/esp_model/model.h"

namespace srmpc::esp {

struct Perturbation {
  double wear = 1.0;       // pump wear w, (0, 1]: H = CH w^2 H0(q0 / w) (f/f0)^2
  double mu_scale = 1.0;   // viscosity factor, (0, inf); Cq and CH follow through Derive
  double rho_scale = 1.0;  // density factor, (0, inf)
  double IP_scale = 1.0;   // productivity-index factor, (0, inf)
  double kc_scale = 1.0;   // choke-constant factor, (0, inf)
  double dpr_Pa = 0.0;     // reservoir-pressure offset [Pa], finite
  double dpm_Pa = 0.0;     // manifold-pressure offset [Pa], finite

  // The perturbed parameters, the nominal ones with the factors applied (wear replaced).
  Parameters Apply(const Parameters& nominal) const;
  // The perturbed disturbances: nominal plus the pressure offsets.
  Disturbances Apply(const Disturbances& nominal) const;

  // Checks the factors (finite, > 0; wear in (0, 1]), that Apply(nominal) passes
  // Parameters::IsValid (e.g. the viscosity correction keeps Cq, CH > 0), and that the perturbed
  // pressures stay physical: p_r > 0 (gauge), p_m > -1 atm (a positive absolute pressure) and
  // p_r > p_m (the well can flow). Fills *error naming the offending field.
  bool IsValid(const Parameters& nominal, const Disturbances& nominal_d, std::string* error) const;
};

}  // namespace srmpc::esp
