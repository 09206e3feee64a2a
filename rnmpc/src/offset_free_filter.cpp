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

OffsetFreeFilter::OffsetFreeFilter(int num_outputs, const OffsetFreeFilterOptions& options)
    : options_(options) {
  std::string error;
  if (!options_.IsValid(&error)) throw Error(error);
  if (num_outputs < 1) throw Error("offset-free filter: need at least one output");
  eta_ = delta_eta_ = e_pri_ = Eigen::VectorXd::Zero(num_outputs);
}

const Eigen::VectorXd& OffsetFreeFilter::Update(const Eigen::VectorXd& y_measured,
                                                const Eigen::VectorXd& y_model) {
  // e_pri[k] = y_m[k] - y_hat[k|k-1],  y_hat[k|k-1] = y_rm[k|k-1] + eta[k-1]
  e_pri_ = y_measured - y_model - eta_;
  // Delta eta[k] = omega Delta eta[k-1] + (1 - omega) e_pri[k];  eta[k] = eta[k-1] + K Delta eta[k]
  delta_eta_ = options_.omega * delta_eta_ + (1 - options_.omega) * e_pri_;
  eta_ += options_.K * delta_eta_;
  return eta_;
}

void OffsetFreeFilter::Reset() {
  eta_.setZero();
  delta_eta_.setZero();
  e_pri_.setZero();
}

}  // namespace srmpc::rnmpc
