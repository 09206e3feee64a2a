// The mechanistic ESP model of docs/plant.md, sections 1 and 3: three states
// x = [h, p_c, q_m], inputs u = [f, Zc], disturbances d = [p_m, p_r], outputs H and q_c.
// Everything here is algebraic (no integration); see simulator.h for the time stepping.
#pragma once

#include <string>

#include <Eigen/Core>

#include "srmpc/esp_model/parameters.h"

namespace srmpc::esp {

inline constexpr int kNumStates = 3;
// [h [m], p_c [Pa], q_m [m3/s]]
using State = Eigen::Matrix<double, kNumStates, 1>;
using StateJacobian = Eigen::Matrix<double, kNumStates, kNumStates>;
// d(dx/dt)/d[f, Zc]
using InputJacobian = Eigen::Matrix<double, kNumStates, 2>;
// d[H, q_c]/dx and d[H, q_c]/d[f, Zc], outputs in m and m3/h
using OutputStateJacobian = Eigen::Matrix<double, 2, kNumStates>;
using OutputInputJacobian = Eigen::Matrix<double, 2, 2>;

// Nominal disturbances (docs/plant.md section 6): the first sample of the recorded LEA run.
inline constexpr double kNominalPm = 1.3394e4;  // manifold pressure [Pa g]
inline constexpr double kNominalPr = 2.1788e5;  // reservoir pressure [Pa g]

struct Inputs {
  double f_Hz = 30.0;  // pump frequency [Hz], > 0 (operating range 30..60)
  double zc = 0.3;     // choke opening as a fraction, (0, 1] (operating range 0.10..0.58)
};

struct Disturbances {
  double pm_Pa = kNominalPm;  // manifold pressure downstream of the choke [Pa g]
  double pr_Pa = kNominalPr;  // reservoir pressure [Pa g]
};

struct Outputs {
  double H_m = 0;      // pump head (output 1) [m]
  double qc_m3h = 0;   // production flow through the choke (output 2) [m3/h]
  double p_in_Pa = 0;  // pump intake pressure rho g h [Pa g]
  double p_c_Pa = 0;   // choke (wellhead) pressure [Pa g]
  double h_m = 0;      // annulus level above the intake [m]
  double q_m_m3s = 0;  // pump flow [m3/s]
  double p_bh_Pa = 0;  // bottom-hole pressure [Pa g]
};

// The physical domain of the model (docs/plant.md section 6, "Physical domain"). Values outside
// it are not a plant this model describes (a 1e9 Hz pump, a reservoir under vacuum), so every
// entry point refuses them instead of integrating nonsense. The domain is much wider than the
// operating box (30-60 Hz, Zc 0.10-0.58): it only rules out what has no physical meaning.
inline constexpr double kModelFMaxHz = 120.0;              // f in (0, 120] Hz: twice the curve's f0
inline constexpr double kMinGaugePressurePa = -1.01325e5;  // a gauge pressure >= -1 atm (vacuum)
inline constexpr double kMaxPressurePa = 1.0e7;            // 100 bar g: far above this 32 m well
inline constexpr double kMaxPumpFlowM3s = 0.05;  // 180 m3/h, far beyond any pump of this size

// Checks 0 < f <= 120 Hz, 0 < Zc <= 1, -1 atm <= p_m <= 100 bar and 0 < p_r <= 100 bar, all
// finite; fills *error with the offending field, its value and the allowed range.
bool ValidateInputs(const Inputs& u, const Disturbances& d, std::string* error);

// Checks a state given from outside (an initial state): the level 0 <= h <= h_p - h_c (between
// the pump intake and the wellhead), -1 atm <= p_c <= 100 bar, 0 <= q_m <= 0.05 m3/s, all finite;
// fills *error like ValidateInputs.
bool ValidateState(const Parameters& p, const State& x, std::string* error);

class Model {
 public:
  // Throws srmpc::Error if the parameters are invalid.
  explicit Model(const Parameters& params = Parameters());

  const Parameters& params() const { return p_; }
  const DerivedConstants& derived() const { return c_; }

  // --- pump (affinity laws with the viscosity correction) ---
  // Water-equivalent flow at f0 on the new pump's curve: q0 = (q_m / (Cq w)) (f0 / f) [m3/s],
  // with w the pump wear factor (Parameters::wear, 1 for a new pump).
  double WaterEquivalentFlow(double q_m, double f_Hz) const;
  // Water head polynomial at f0, H0(q0) [m], and its derivative [m/(m3/s)].
  double HeadWater(double q0) const;
  double HeadWaterSlope(double q0) const;
  // Pump head H(f, q_m) = CH w^2 H0(q0) (f/f0)^2 [m] and dH/dq_m [m/(m3/s)].
  double Head(double f_Hz, double q_m) const;
  double HeadSlope(double f_Hz, double q_m) const;
  // dH/df at fixed q_m [m/Hz].
  double HeadFrequencySlope(double f_Hz, double q_m) const;
  // The first positive zero of dH0/dq0 [m3/s]: where the quartic water curve stops falling
  // (about 5.7 m3/h), in the water-equivalent flow q0 (the pump flow there is q0 Cq w f/f0). Beyond
  // it the polynomial leaves its fitted range and is not physical.
  double HeadCurveTurningPoint() const { return q0_turning_; }
  // The viscous pump curve at f0: H60(q) = CH w^2 H0(q / (Cq w)) [m], q in m3/s.
  double HeadAtReferenceFrequency(double q) const { return Head(p_.f0, q); }

  // --- hydraulics ---
  // Friction loss F(q_m) = F1 + F2 [Pa] (Hagen-Poiseuille below Re 2300, Blasius above) and
  // dF/dq_m.
  double Friction(double q_m) const;
  double FrictionSlope(double q_m) const;
  // Choke flow k_c Zc sqrt(max(p_c - p_m, 0)) [m3/s].
  double ChokeFlow(double p_c, double zc, double pm) const;
  // Reservoir inflow IP (p_r - p_bh) [m3/s], with p_bh from the level h.
  double ReservoirInflow(double h, double pr) const;
  double BottomHolePressure(double h) const;
  // rho g (h_r - h_c): the hydrostatic head of the whole column [Pa].
  double HydrostaticPressure() const { return rho_g_ * (p_.h_r - p_.h_c); }
  double rho_g() const { return rho_g_; }

  // --- dynamics ---
  // dx/dt = f(x, u, d).
  State Rhs(const State& x, const Inputs& u, const Disturbances& d) const;
  // Analytic Jacobian d f / d x (docs/plant.md section 5).
  StateJacobian Jacobian(const State& x, const Inputs& u, const Disturbances& d) const;
  // Analytic d f / d u, columns [f, Zc]; used by sensitivity analysis and the NMPC.
  InputJacobian InputSensitivity(const State& x, const Inputs& u, const Disturbances& d) const;

  // Outputs and auxiliary variables at a state with input u held.
  Outputs Evaluate(const State& x, const Inputs& u, const Disturbances& d) const;
  // Derivatives of the controlled outputs [H [m], q_c [m3/h]] with respect to the state and
  // to the inputs [f, Zc] held over the interval that ends at x.
  OutputStateJacobian OutputJacobianState(const State& x, const Inputs& u,
                                          const Disturbances& d) const;
  OutputInputJacobian OutputJacobianInput(const State& x, const Inputs& u,
                                          const Disturbances& d) const;

 private:
  Parameters p_;
  DerivedConstants c_;
  double rho_g_ = 0;
  double wear2_ = 1;  // wear^2
  double q0_turning_ = 0;
};

}  // namespace srmpc::esp
