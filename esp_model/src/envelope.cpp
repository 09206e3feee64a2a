#include "srmpc/esp_model/envelope.h"

#include <algorithm>
#include <cmath>

#include "brent.h"
#include "srmpc/common/error.h"
#include "srmpc/common/validation.h"

namespace srmpc::esp {

bool EnvelopeSpec::IsValid(std::string* error) const {
  const std::string where = "envelope '" + name + "'.";
  if (!(std::isfinite(q0_min_m3h) && q0_min_m3h > 0 && std::isfinite(q0_max_m3h) &&
        q0_min_m3h < q0_max_m3h)) {
    return Fail(error, where + "q0_min_m3h: must satisfy 0 < q0_min_m3h < q0_max_m3h (finite)");
  }
  if (!(std::isfinite(f_min_Hz) && f_min_Hz > 0 && std::isfinite(f_max_Hz) &&
        f_min_Hz < f_max_Hz)) {
    return Fail(error, where + "f_min_Hz: must satisfy 0 < f_min_Hz < f_max_Hz (finite)");
  }
  if (std::isnan(H_max_m) || H_max_m <= 0)
    return Fail(error, where + "H_max_m: must be > 0 (or +inf)");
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
  return std::min({DownthrustHead(q_m3h), IsoFrequencyHead(spec_.f_max_Hz, q_m3h), spec_.H_max_m});
}

double Envelope::RegionMargin(double q_m3h, double H_m) const {
  return std::min(H_m - RegionLower(q_m3h), RegionUpper(q_m3h) - H_m);
}

std::vector<EnvelopePoint> Envelope::Corners() const {
  const double lo = spec_.f_min_Hz / f0_, hi = spec_.f_max_Hz / f0_;
  const EnvelopePoint dt_min{"downthrust_fmin", spec_.q0_min_m3h * lo, H_q0min_ * lo * lo};
  const EnvelopePoint dt_max{"downthrust_fmax", spec_.q0_min_m3h * hi, H_q0min_ * hi * hi};
  const EnvelopePoint ut_max{"upthrust_fmax", spec_.q0_max_m3h * hi, H_q0max_ * hi * hi};
  const EnvelopePoint ut_min{"upthrust_fmin", spec_.q0_max_m3h * lo, H_q0max_ * lo * lo};
  // Vertices in order around the region: up the downthrust parabola, along the f_max curve,
  // down the upthrust parabola, back along the f_min curve. A head cap cuts off the vertices
  // above it and adds the two points where it meets the upper boundary.
  std::vector<EnvelopePoint> c;
  const double H = spec_.H_max_m;
  const auto keep = [&](const EnvelopePoint& p) {
    if (p.H_m <= H) c.push_back(p);
  };
  keep(dt_min);
  if (dt_max.H_m > H && dt_min.H_m < H) {
    c.push_back({"hmax_downthrust", std::sqrt(H / k_dt_), H});
  }
  keep(dt_max);
  if (std::isfinite(H)) {
    // where the cap meets the f_max curve between the two thrust limits
    const auto g = [&](double q) { return IsoFrequencyHead(spec_.f_max_Hz, q) - H; };
    const double ga = g(dt_max.qc_m3h), gb = g(ut_max.qc_m3h);
    if ((ga > 0) != (gb > 0)) {
      c.push_back({"hmax_fmax", internal::BrentRoot(g, dt_max.qc_m3h, ut_max.qc_m3h, ga, gb).x, H});
    }
  }
  keep(ut_max);
  keep(ut_min);
  return c;
}

}  // namespace srmpc::esp
