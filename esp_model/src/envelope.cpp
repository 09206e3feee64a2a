#include "srmpc/esp_model/envelope.h"

#include <algorithm>
#include <cmath>

#include "brent.h"
#include "srmpc/common/error.h"

namespace srmpc::esp {

bool EnvelopeSpec::IsValid(std::string* error) const {
  const auto fail = [&](const std::string& m) {
    if (error) *error = "envelope '" + name + "': " + m;
    return false;
  };
  if (!(std::isfinite(q0_min_m3h) && q0_min_m3h > 0 && std::isfinite(q0_max_m3h) &&
        q0_min_m3h < q0_max_m3h)) {
    return fail("need 0 < q0_min_m3h < q0_max_m3h");
  }
  if (!(std::isfinite(f_min_Hz) && f_min_Hz > 0 && std::isfinite(f_max_Hz) &&
        f_min_Hz < f_max_Hz)) {
    return fail("need 0 < f_min_Hz < f_max_Hz");
  }
  if (std::isnan(H_max_m) || H_max_m <= 0) return fail("H_max_m must be > 0 (or +inf)");
  return true;
}

EnvelopeSpec EnvelopeSpec::Standard() { return EnvelopeSpec{}; }

EnvelopeSpec EnvelopeSpec::Tight() {
  EnvelopeSpec s;
  s.name = "tight";
  s.q0_min_m3h = 1.5;
  s.q0_max_m3h = 3.7;
  s.H_max_m = 115.0;
  return s;
}

Envelope::Envelope(const Model& model, const EnvelopeSpec& spec)
    : model_(model), spec_(spec), f0_(model.params().f0) {
  std::string error;
  if (!spec_.IsValid(&error)) throw Error(error);
  H_q0min_ = model.HeadAtReferenceFrequency(spec_.q0_min_m3h / 3600.0);
  H_q0max_ = model.HeadAtReferenceFrequency(spec_.q0_max_m3h / 3600.0);
  k_dt_ = H_q0min_ / (spec_.q0_min_m3h * spec_.q0_min_m3h);
  k_ut_ = H_q0max_ / (spec_.q0_max_m3h * spec_.q0_max_m3h);
}

double Envelope::IsoFrequencyHead(double f_Hz, double q_m3h) const {
  return model_.Head(f_Hz, q_m3h / 3600.0);
}

double Envelope::BandUpper(double q_m3h) const {
  return std::min(DownthrustHead(q_m3h), spec_.H_max_m);
}

double Envelope::BandMargin(double q_m3h, double H_m) const {
  return std::min(H_m - BandLower(q_m3h), BandUpper(q_m3h) - H_m);
}

double Envelope::RegionLower(double q_m3h) const {
  return std::max(UpthrustHead(q_m3h), IsoFrequencyHead(spec_.f_min_Hz, q_m3h));
}

double Envelope::RegionUpper(double q_m3h) const {
  return std::min({DownthrustHead(q_m3h), IsoFrequencyHead(spec_.f_max_Hz, q_m3h),
                   spec_.H_max_m});
}

double Envelope::RegionMargin(double q_m3h, double H_m) const {
  return std::min(H_m - RegionLower(q_m3h), RegionUpper(q_m3h) - H_m);
}

std::vector<EnvelopePoint> Envelope::Corners() const {
  const double lo = spec_.f_min_Hz / f0_, hi = spec_.f_max_Hz / f0_;
  std::vector<EnvelopePoint> c = {
      {"downthrust_fmin", spec_.q0_min_m3h * lo, H_q0min_ * lo * lo},
      {"downthrust_fmax", spec_.q0_min_m3h * hi, H_q0min_ * hi * hi},
      {"upthrust_fmax", spec_.q0_max_m3h * hi, H_q0max_ * hi * hi},
      {"upthrust_fmin", spec_.q0_max_m3h * lo, H_q0max_ * lo * lo},
  };
  if (std::isfinite(spec_.H_max_m)) {
    // Where the head cap cuts the downthrust parabola and the f_max curve (if it does).
    const double H = spec_.H_max_m;
    const double q_dt = std::sqrt(H / k_dt_);
    if (q_dt >= c[0].qc_m3h && q_dt <= c[1].qc_m3h) c.push_back({"hmax_downthrust", q_dt, H});
    const auto g = [&](double q) { return IsoFrequencyHead(spec_.f_max_Hz, q) - H; };
    const double a = c[1].qc_m3h, b = c[2].qc_m3h;
    const double ga = g(a), gb = g(b);
    if ((ga > 0) != (gb > 0)) {
      c.push_back({"hmax_fmax", internal::BrentRoot(g, a, b, ga, gb).x, H});
    }
  }
  return c;
}

}  // namespace srmpc::esp
