#include "srmpc/rnmpc/offset_free_filter.h"

#include <cmath>
#include <sstream>

#include "srmpc/common/error.h"
#include "srmpc/common/validation.h"

namespace srmpc::rnmpc {

bool OffsetFreeFilterOptions::IsValid(std::string* error) const {
  std::ostringstream s;
  if (!(std::isfinite(omega) && omega >= 0 && omega < 1)) {
    s << "filter.omega: must be in [0, 1) (got " << omega << ")";
    return Fail(error, s.str());
  }
  if (!(std::isfinite(K) && K > 0 && K * (1 - omega) < 2 * (1 + omega))) {
    s << "filter.K: must be in (0, 2 (1 + omega) / (1 - omega)) (got " << K << ")";
    return Fail(error, s.str());
  }
  return true;
}

const char* ToString(OffsetFilterKind kind) {
  return kind == OffsetFilterKind::kKalman ? "kalman" : "paper";
}

bool Parse(const std::string& text, OffsetFilterKind* out) {
  if (text == "paper") {
    *out = OffsetFilterKind::kPaper;
  } else if (text == "kalman") {
    *out = OffsetFilterKind::kKalman;
  } else {
    return false;
  }
  return true;
}

bool KalmanFilterOptions::IsValid(std::string* error) const {
  for (int i = 0; i < 2; ++i) {
    if (!(std::isfinite(sigma_v[i]) && sigma_v[i] >= 0)) {
      return Fail(error, "kalman.sigma_v: must be finite and >= 0");
    }
    if (!(std::isfinite(sigma_w[i]) && sigma_w[i] > 0)) {
      return Fail(error, "kalman.sigma_w: must be finite and > 0");
    }
  }
  return true;
}

double StationaryKalmanGain(double sigma_w, double sigma_v) {
  const double q = sigma_w * sigma_w, r = sigma_v * sigma_v;
  // The a priori variance P = P R / (P + R) + Q at steady state: P^2 - Q P - Q R = 0.
  const double p = 0.5 * (q + std::sqrt(q * q + 4 * q * r));
  return p / (p + r);
}

OffsetFreeFilter::OffsetFreeFilter(int num_outputs, const OffsetFreeFilterOptions& options)
    : options_(options) {
  std::string error;
  if (!options_.IsValid(&error)) throw Error(error);
  if (num_outputs < 1) throw Error("offset-free filter: need at least one output");
  gain_ = Eigen::VectorXd::Constant(num_outputs, options_.K);
  eta_ = delta_eta_ = e_pri_ = y_hat_ = Eigen::VectorXd::Zero(num_outputs);
}

OffsetFreeFilter::OffsetFreeFilter(const KalmanFilterOptions& options) : kalman_(true) {
  std::string error;
  if (!options.IsValid(&error)) throw Error(error);
  options_.omega = 0;
  gain_.resize(2);
  for (int i = 0; i < 2; ++i)
    gain_[i] = StationaryKalmanGain(options.sigma_w[i], options.sigma_v[i]);
  eta_ = delta_eta_ = e_pri_ = y_hat_ = Eigen::VectorXd::Zero(2);
}

const Eigen::VectorXd& OffsetFreeFilter::Update(const Eigen::VectorXd& y_measured,
                                                const Eigen::VectorXd& y_model) {
  // e_pri[k] = y_m[k] - y_hat[k|k-1],  y_hat[k|k-1] = y_rm[k|k-1] + eta[k-1]
  e_pri_ = y_measured - y_model - eta_;
  // Delta eta[k] = omega Delta eta[k-1] + (1 - omega) e_pri[k];  eta[k] = eta[k-1] + K Delta eta[k]
  delta_eta_ = options_.omega * delta_eta_ + (1 - options_.omega) * e_pri_;
  eta_ += gain_.cwiseProduct(delta_eta_);
  y_hat_ = y_model + eta_;
  return eta_;
}

void OffsetFreeFilter::Reset() {
  eta_.setZero();
  delta_eta_.setZero();
  e_pri_.setZero();
  y_hat_.setZero();
}

}  // namespace srmpc::rnmpc
