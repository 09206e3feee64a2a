#include "srmpc/narx/excitation.h"

#include <algorithm>
#include <cmath>

#include "srmpc/common/error.h"
#include "srmpc/common/validation.h"
#include "srmpc/narx/lhs.h"

namespace srmpc::narx {

bool ExcitationOptions::IsValid(std::string* error) const {
  const auto& b = box;
  if (!(std::isfinite(b.f_min_Hz) && std::isfinite(b.f_max_Hz) && b.f_min_Hz > 0 &&
        b.f_min_Hz < b.f_max_Hz && b.f_max_Hz <= esp::kModelFMaxHz)) {
    return Fail(error, "excitation.box: must satisfy 0 < f_min_Hz < f_max_Hz <= " +
                           std::to_string(static_cast<int>(esp::kModelFMaxHz)) +
                           " Hz (the model's domain)");
  }
  if (!(std::isfinite(b.zc_min) && std::isfinite(b.zc_max) && b.zc_min > 0 && b.zc_min < b.zc_max &&
        b.zc_max <= 1)) {
    return Fail(error, "excitation.box: must satisfy 0 < zc_min < zc_max <= 1");
  }
  if (num_samples < 1) return Fail(error, "excitation.num_samples: must be >= 1");
  if (hold_min_samples < 1) return Fail(error, "excitation.hold_min_samples: must be >= 1");
  if (hold_max_samples < hold_min_samples)
    return Fail(error, "excitation.hold_max_samples: must be >= hold_min_samples");
  return true;
}

Excitation GenerateExcitation(const ExcitationOptions& options, std::uint64_t seed) {
  std::string error;
  if (!options.IsValid(&error)) throw Error(error);
  const int n = options.num_samples;
  const int hmin = options.hold_min_samples, hmax = options.hold_max_samples;
  const int span = hmax - hmin + 1;
  const auto hold_of = [&](double v) { return std::min(hmax, hmin + static_cast<int>(v * span)); };

  // The stratified holds sum to about M (hmin + hmax) / 2; start there and grow by 10 % until
  // they cover the signal (usually one or two tries).
  int m = std::max(1, static_cast<int>(std::ceil(n / (0.5 * (hmin + hmax)))));
  Eigen::MatrixXd x;
  for (;;) {
    x = LatinHypercube(m, 3, seed);
    long total = 0;
    for (int i = 0; i < m; ++i) total += hold_of(x(i, 2));
    if (total >= n) break;
    m += std::max(1, m / 10);
  }

  Excitation e;
  e.lhs_points = m;
  e.inputs.reserve(n);
  const auto& b = options.box;
  for (int i = 0; i < m && static_cast<int>(e.inputs.size()) < n; ++i) {
    ExcitationSegment s;
    s.start = static_cast<int>(e.inputs.size());
    s.drawn_length = hold_of(x(i, 2));
    s.length = std::min(s.drawn_length, n - s.start);
    s.u.f_Hz = b.f_min_Hz + x(i, 0) * (b.f_max_Hz - b.f_min_Hz);
    s.u.zc = b.zc_min + x(i, 1) * (b.zc_max - b.zc_min);
    e.inputs.insert(e.inputs.end(), s.length, s.u);
    e.segments.push_back(s);
  }
  return e;
}

}  // namespace srmpc::narx
