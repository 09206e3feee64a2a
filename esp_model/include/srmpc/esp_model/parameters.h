// Physical parameters of the ESP pilot plant (LEA loop) and the constants derived from them.
// Every value, its unit and where it comes from is in docs/plant.md, section 2.
// All pressures are gauge pressures in Pa; flows are m3/s inside the model.
#pragma once

#include <string>

namespace srmpc::esp {

struct Parameters {
  // Gravitational acceleration [m/s2], (0, inf).
  double g = 9.81;
  // Fluid density [kg/m3], (0, inf). Coriolis mean of the LEA runs (the paper gives 855).
  double rho = 836.8898;
  // Dynamic viscosity [Pa s], (0, inf). Enters the pump viscosity correction and friction.
  double mu = 0.012;
  // Bulk modulus of the fluid [Pa], (0, inf).
  double beta = 1.8e9;
  // Pipe radius below / above the pump [m], (0, inf).
  double r1 = 0.11;
  double r2 = 0.0375;
  // Pipe length bottom hole -> pump intake / pump intake -> choke [m], (0, inf).
  double l1 = 9.3;
  double l2 = 22.7;
  // Depths below the choke of the bottom hole, the pump intake and the choke [m];
  // h_r > h_p >= h_c.
  double h_r = 32.0;
  double h_p = 22.7;
  double h_c = 0.0;
  // Annulus cross-section [m2], (0, inf); sets the level dynamics (tau ~ 150 s).
  double A_ann = 0.033595;
  // Choke constant per unit *fraction* of opening [m3/(s Pa^0.5)], (0, inf).
  double k_c = 3.10049373466703e-6;
  // Well productivity index [m3/(s Pa)], (0, inf) (linear inflow performance).
  double IP = 2.7e-8;
  // Reference frequency of the pump curve [Hz], (0, inf).
  double f0 = 60.0;
  // Head polynomial at f0 with water: H0(q0) = a4 q0^4 + ... + a0 [m], q0 in m3/s.
  double a4 = 78255575038455.9;
  double a3 = -243021891442.447;
  double a2 = 154711075.976357;
  double a1 = -63654.8760768729;
  double a0 = 187.303058039876;
  // Best-efficiency point with water, in field units [ft] and [bbl/d]; used only by the
  // viscosity correction (Cq, CH). Both (0, inf).
  double H_bep_ft = 433.08;
  double Q_bep_bbl_d = 440.19;
  // Downthrust (minimum) and upthrust (maximum) pump flow at f0 [m3/s]; 0 < q0_min < q0_max.
  double q0_min = 0.5 / 3600.0;
  double q0_max = 4.0 / 3600.0;
  // Pump wear factor w, (0, 1] (1: a new pump). The head curve is scaled affinity-style, flow
  // by w and head by w^2: H = CH w^2 H0(q0 / w) (f/f0)^2 (docs/robustness.md).
  double wear = 1.0;

  // Returns false and fills *error with the first invalid field (name, value, allowed range).
  bool IsValid(std::string* error) const;
};

// Constants derived in double precision from Parameters (docs/plant.md section 2, second table).
struct DerivedConstants {
  double V1 = 0;                // l1 pi r1^2 [m3] (not used by the dynamics)
  double V2 = 0;                // l2 pi r2^2 [m3]: the compressible volume above the pump
  double l_bar = 0;             // (l1 + l2)/2 [m]
  double r_bar = 0;             // (r1 l1 + r2 l2)/(l1 + l2) [m]
  double A_bar = 0;             // pi r_bar^2 [m2]
  double rho_bar = 0;           // volume-weighted density [kg/m3] (= rho: one fluid)
  double M = 0;                 // rho_bar l_bar / A_bar [kg/m4]: fluid inertia of the column
  double y_v = 0;               // viscosity-correction intermediate (dimensionless)
  double Q_v = 0;               // viscosity-correction intermediate (dimensionless)
  double Cq = 0;                // flow correction factor for viscosity (dimensionless)
  double CH = 0;                // head correction factor for viscosity (dimensionless)
  double laminar_friction = 0;  // dF/dq_m on the laminar branch, 128 mu/pi (l1/D1^4 + l2/D2^4)
                                // [Pa s/m3]
};

DerivedConstants Derive(const Parameters& p);

}  // namespace srmpc::esp
