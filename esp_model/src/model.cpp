#include "srmpc/esp_model/model.h"

#include <cmath>
#include <numbers>
#include <sstream>

#include "brent.h"
#include "srmpc/common/error.h"

namespace srmpc::esp {
namespace {
constexpr double kLaminarLimit = 2300.0;  // Reynolds number where the friction law switches
}  // namespace

bool ValidateInputs(const Inputs& u, const Disturbances& d, std::string* error) {
  std::ostringstream s;
  s.precision(17);
  if (!std::isfinite(u.f_Hz) || u.f_Hz <= 0 || u.f_Hz > kModelFMaxHz) {
    s << "frequency f = " << u.f_Hz << " Hz must be finite and in (0, " << kModelFMaxHz << "] Hz";
  } else if (!std::isfinite(u.zc) || u.zc <= 0 || u.zc > 1) {
    s << "choke opening Zc = " << u.zc << " must be a fraction in (0, 1]";
  } else if (!std::isfinite(d.pm_Pa) || d.pm_Pa < kMinGaugePressurePa || d.pm_Pa > kMaxPressurePa) {
    s << "manifold pressure p_m = " << d.pm_Pa << " Pa must be finite and in ["
      << kMinGaugePressurePa << ", " << kMaxPressurePa << "] Pa g";
  } else if (!std::isfinite(d.pr_Pa) || d.pr_Pa <= 0 || d.pr_Pa > kMaxPressurePa) {
    s << "reservoir pressure p_r = " << d.pr_Pa << " Pa must be finite and in (0, "
      << kMaxPressurePa << "] Pa g (p_r <= 0 gives no inflow)";
  } else {
    return true;
  }
  if (error) *error = s.str();
  return false;
}

bool ValidateState(const Parameters& p, const State& x, std::string* error) {
  std::ostringstream s;
  s.precision(17);
  const double h_max = p.h_p - p.h_c;
  if (!std::isfinite(x[0]) || x[0] < 0 || x[0] > h_max) {
    s << "level h = " << x[0] << " m must be finite and in [0, " << h_max
      << "] m (between the pump intake and the wellhead)";
  } else if (!std::isfinite(x[1]) || x[1] < kMinGaugePressurePa || x[1] > kMaxPressurePa) {
    s << "choke pressure p_c = " << x[1] << " Pa must be finite and in [" << kMinGaugePressurePa
      << ", " << kMaxPressurePa << "] Pa g";
  } else if (!std::isfinite(x[2]) || x[2] < 0 || x[2] > kMaxPumpFlowM3s) {
    s << "pump flow q_m = " << x[2] << " m3/s must be finite and in [0, " << kMaxPumpFlowM3s
      << "] m3/s";
  } else {
    return true;
  }
  if (error) *error = s.str();
  return false;
}

Model::Model(const Parameters& params) : p_(params) {
  std::string error;
  if (!p_.IsValid(&error)) throw Error("invalid ESP parameters: " + error);
  c_ = Derive(p_);
  rho_g_ = p_.rho * p_.g;
  wear2_ = p_.wear * p_.wear;
  const auto slope = [&](double q0) { return HeadWaterSlope(q0); };
  const double q_hi = kMaxPumpFlowM3s;
  const auto br = internal::FirstSignChange(slope, 0.0, q_hi, 20000);
  q0_turning_ = br.found ? internal::BrentRoot(slope, br.a, br.b, br.fa, br.fb).x : q_hi;
}

double Model::WaterEquivalentFlow(double q_m, double f_Hz) const {
  // Pump wear scales the flow axis of the curve by w (docs/robustness.md); w = 1 is exact.
  return (q_m / (c_.Cq * p_.wear)) * (p_.f0 / f_Hz);
}

double Model::HeadWater(double q0) const {
  return (((p_.a4 * q0 + p_.a3) * q0 + p_.a2) * q0 + p_.a1) * q0 + p_.a0;
}

double Model::HeadWaterSlope(double q0) const {
  return ((4 * p_.a4 * q0 + 3 * p_.a3) * q0 + 2 * p_.a2) * q0 + p_.a1;
}

double Model::Head(double f_Hz, double q_m) const {
  const double ratio = f_Hz / p_.f0;
  return c_.CH * wear2_ * HeadWater(WaterEquivalentFlow(q_m, f_Hz)) * ratio * ratio;
}

double Model::HeadSlope(double f_Hz, double q_m) const {
  const double ratio = f_Hz / p_.f0;
  const double dq0_dqm = p_.f0 / (f_Hz * c_.Cq * p_.wear);
  return c_.CH * wear2_ * ratio * ratio * dq0_dqm * HeadWaterSlope(WaterEquivalentFlow(q_m, f_Hz));
}

double Model::HeadFrequencySlope(double f_Hz, double q_m) const {
  // H = CH w^2 (f/f0)^2 H0(q0(f)), dq0/df = -q0/f.
  const double q0 = WaterEquivalentFlow(q_m, f_Hz);
  const double ratio = f_Hz / p_.f0;
  return c_.CH * wear2_ *
         (2 * ratio / p_.f0 * HeadWater(q0) - ratio * ratio * HeadWaterSlope(q0) * q0 / f_Hz);
}

double Model::Friction(double q_m) const {
  using std::numbers::pi;
  double F = 0;
  for (int i = 0; i < 2; ++i) {
    const double r = i == 0 ? p_.r1 : p_.r2;
    const double l = i == 0 ? p_.l1 : p_.l2;
    const double D = 2 * r;
    const double A = pi * r * r;
    const double Re = 4 * p_.rho * std::abs(q_m) / (pi * p_.mu * D);
    if (Re < kLaminarLimit) {
      F += 128 * p_.mu * l * q_m / (pi * D * D * D * D);
    } else {
      const double v = q_m / A;
      F += 0.3164 * std::pow(Re, -0.25) * (l / D) * (p_.rho / 2) * v * std::abs(v);
    }
  }
  return F;
}

double Model::FrictionSlope(double q_m) const {
  using std::numbers::pi;
  double dF = 0;
  for (int i = 0; i < 2; ++i) {
    const double r = i == 0 ? p_.r1 : p_.r2;
    const double l = i == 0 ? p_.l1 : p_.l2;
    const double D = 2 * r;
    const double A = pi * r * r;
    const double Re = 4 * p_.rho * std::abs(q_m) / (pi * p_.mu * D);
    if (Re < kLaminarLimit) {
      dF += 128 * p_.mu * l / (pi * D * D * D * D);
    } else {
      // F_i is proportional to sign(q)|q|^1.75, so dF_i/dq = 1.75 F_i / q.
      const double v = q_m / A;
      const double Fi = 0.3164 * std::pow(Re, -0.25) * (l / D) * (p_.rho / 2) * v * std::abs(v);
      dF += 1.75 * Fi / q_m;
    }
  }
  return dF;
}

double Model::ChokeFlow(double p_c, double zc, double pm) const {
  return p_.k_c * zc * std::sqrt(std::max(p_c - pm, 0.0));
}

double Model::BottomHolePressure(double h) const { return rho_g_ * h + rho_g_ * (p_.h_r - p_.h_p); }

double Model::ReservoirInflow(double h, double pr) const {
  return p_.IP * (pr - BottomHolePressure(h));
}

State Model::Rhs(const State& x, const Inputs& u, const Disturbances& d) const {
  const double h = x[0], p_c = x[1], q_m = x[2];
  const double q_r = ReservoirInflow(h, d.pr_Pa);
  const double q_ch = ChokeFlow(p_c, u.zc, d.pm_Pa);
  const double dP_p = rho_g_ * Head(u.f_Hz, q_m);
  State dx;
  dx[0] = (q_r - q_m) / p_.A_ann;
  dx[1] = (p_.beta / c_.V2) * (q_m - q_ch);
  dx[2] = (BottomHolePressure(h) - p_c - HydrostaticPressure() + dP_p - Friction(q_m)) / c_.M;
  return dx;
}

StateJacobian Model::Jacobian(const State& x, const Inputs& u, const Disturbances& d) const {
  const double p_c = x[1], q_m = x[2];
  const double dp = p_c - d.pm_Pa;
  StateJacobian J = StateJacobian::Zero();
  J(0, 0) = -p_.IP * rho_g_ / p_.A_ann;
  J(0, 2) = -1.0 / p_.A_ann;
  // The choke law has an infinite slope at p_c = p_m and none below it.
  J(1, 1) = dp > 0 ? -(p_.beta / c_.V2) * p_.k_c * u.zc / (2 * std::sqrt(dp)) : 0.0;
  J(1, 2) = p_.beta / c_.V2;
  J(2, 0) = rho_g_ / c_.M;
  J(2, 1) = -1.0 / c_.M;
  J(2, 2) = (rho_g_ * HeadSlope(u.f_Hz, q_m) - FrictionSlope(q_m)) / c_.M;
  return J;
}

InputJacobian Model::InputSensitivity(const State& x, const Inputs& u,
                                      const Disturbances& d) const {
  InputJacobian B = InputJacobian::Zero();
  B(1, 1) = -(p_.beta / c_.V2) * p_.k_c * std::sqrt(std::max(x[1] - d.pm_Pa, 0.0));
  B(2, 0) = rho_g_ * HeadFrequencySlope(u.f_Hz, x[2]) / c_.M;
  return B;
}

Outputs Model::Evaluate(const State& x, const Inputs& u, const Disturbances& d) const {
  Outputs y;
  y.h_m = x[0];
  y.p_c_Pa = x[1];
  y.q_m_m3s = x[2];
  y.p_in_Pa = rho_g_ * x[0];
  y.p_bh_Pa = BottomHolePressure(x[0]);
  y.H_m = Head(u.f_Hz, x[2]);
  y.qc_m3h = 3600.0 * ChokeFlow(x[1], u.zc, d.pm_Pa);
  return y;
}

OutputStateJacobian Model::OutputJacobianState(const State& x, const Inputs& u,
                                               const Disturbances& d) const {
  OutputStateJacobian C = OutputStateJacobian::Zero();
  C(0, 2) = HeadSlope(u.f_Hz, x[2]);
  const double dp = x[1] - d.pm_Pa;
  C(1, 1) = dp > 0 ? 3600.0 * p_.k_c * u.zc / (2 * std::sqrt(dp)) : 0.0;
  return C;
}

OutputInputJacobian Model::OutputJacobianInput(const State& x, const Inputs& u,
                                               const Disturbances& d) const {
  OutputInputJacobian D = OutputInputJacobian::Zero();
  D(0, 0) = HeadFrequencySlope(u.f_Hz, x[2]);
  D(1, 1) = 3600.0 * p_.k_c * std::sqrt(std::max(x[1] - d.pm_Pa, 0.0));
  return D;
}

}  // namespace srmpc::esp
