// The pump's operating envelope (docs/plant.md section 7; docs/scenarios.md, "Envelope
// constraints"): downthrust and upthrust affinity parabolas, iso-frequency curves, and the
// admissible band that the controllers enforce. Flows here are in m3/h and heads in m, as
// engineers read the chart.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "srmpc/esp_model/model.h"

namespace srmpc::esp {

struct EnvelopeSpec {
  std::string name = "standard";
  // Downthrust / upthrust pump flow at the reference frequency f0 [m3/h]; 0 < min < max.
  double q0_min_m3h = 0.5;
  double q0_max_m3h = 4.0;
  // Frequency range [Hz]; 0 < f_min < f_max.
  double f_min_Hz = 30.0;
  double f_max_Hz = 60.0;
  // Extra upper bound on H [m]; +inf when there is none.
  double H_max_m = std::numeric_limits<double>::infinity();

  bool IsValid(std::string* error) const;

  static EnvelopeSpec Standard();  // 0.5 / 4.0 m3/h, no head cap
  static EnvelopeSpec Tight();     // scenario 2: 1.5 / 3.7 m3/h, H <= 115 m
};

struct EnvelopePoint {
  std::string name;
  double qc_m3h = 0;
  double H_m = 0;
};

class Envelope {
 public:
  // Throws srmpc::Error if the spec is invalid.
  Envelope(const Model& model, const EnvelopeSpec& spec = EnvelopeSpec::Standard());

  const EnvelopeSpec& spec() const { return spec_; }
  // H = k q^2 parabolas through the downthrust and upthrust points [m/(m3/h)^2].
  double k_dt() const { return k_dt_; }
  double k_ut() const { return k_ut_; }
  // H60 at q0_min and q0_max [m].
  double H_at_q0_min() const { return H_q0min_; }
  double H_at_q0_max() const { return H_q0max_; }

  double DownthrustHead(double q_m3h) const { return k_dt_ * q_m3h * q_m3h; }
  double UpthrustHead(double q_m3h) const { return k_ut_ * q_m3h * q_m3h; }
  // Iso-frequency curve H_f(q) = (f/f0)^2 H60(f0 q / f) [m].
  double IsoFrequencyHead(double f_Hz, double q_m3h) const;
  // Flow range of the iso-frequency curve between the thrust limits [m3/h].
  double IsoFrequencyMinFlow(double f_Hz) const { return spec_.q0_min_m3h * f_Hz / f0_; }
  double IsoFrequencyMaxFlow(double f_Hz) const { return spec_.q0_max_m3h * f_Hz / f0_; }

  // The band the controllers enforce: k_ut q^2 <= H <= min(k_dt q^2, H_max).
  double BandLower(double q_m3h) const { return UpthrustHead(q_m3h); }
  double BandUpper(double q_m3h) const;
  // Signed distance in H to the nearest band limit [m]: > 0 inside, < 0 outside.
  double BandMargin(double q_m3h, double H_m) const;

  // The full admissible region, including the iso-frequency curves at f_min and f_max:
  // max(H_ut, H_fmin) <= H <= min(H_dt, H_fmax, H_max).
  double RegionLower(double q_m3h) const;
  double RegionUpper(double q_m3h) const;
  double RegionMargin(double q_m3h, double H_m) const;

  // The vertices of the admissible region, in order around it: the thrust limits meeting
  // f_min and f_max; with a head cap, the vertices above it are replaced by the points where
  // H = H_max cuts the downthrust parabola and the f_max curve.
  std::vector<EnvelopePoint> Corners() const;

 private:
  Model model_;
  EnvelopeSpec spec_;
  double f0_ = 60;
  double k_dt_ = 0, k_ut_ = 0, H_q0min_ = 0, H_q0max_ = 0;
};

}  // namespace srmpc::esp
