// The offset-free filter against the paper's closed forms: the one-step correction for
// omega = 0, K = 1, the transfer function e_pri/e_pos (eq. TransFuncEEpyslon) for any tuning,
// and integral action on a constant bias.
#include "srmpc/rnmpc/offset_free_filter.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "srmpc/common/error.h"

namespace srmpc::rnmpc {
namespace {

TEST(RnmpcOffsetFreeFilter, PaperTuningIsTheOneStepError) {
  OffsetFreeFilter filter(2);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n;
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector2d y_m(n(rng), n(rng)), y_model(n(rng), n(rng));
    filter.Update(y_m, y_model);
    EXPECT_NEAR((filter.correction() - (y_m - y_model)).norm(), 0.0, 1e-14);
  }
}

TEST(RnmpcOffsetFreeFilter, FollowsTheTransferFunction) {
  // e_pri(z)/e_pos(z) = (z^2 - (w+1) z + w) / (z^2 - (w + 1 - K (1 - w)) z + w), simulated as
  // its own difference equation and compared with the filter's a priori error.
  for (const auto& [w, K] : {std::pair{0.0, 1.0}, {0.5, 0.7}, {0.8, 1.9}, {0.3, 0.2}}) {
    OffsetFreeFilterOptions o;
    o.omega = w;
    o.K = K;
    OffsetFreeFilter filter(1, o);
    std::mt19937_64 rng(17);
    std::normal_distribution<double> n;
    const double a1 = w + 1 - K * (1 - w);
    double pos1 = 0, pos2 = 0, pri1 = 0, pri2 = 0;
    for (int k = 0; k < 200; ++k) {
      const double e_pos = n(rng);  // y_m - y_model
      filter.Update(Eigen::VectorXd::Constant(1, e_pos), Eigen::VectorXd::Zero(1));
      const double pri = a1 * pri1 - w * pri2 + e_pos - (w + 1) * pos1 + w * pos2;
      EXPECT_NEAR(filter.prior_error()[0], pri, 1e-10) << "w " << w << " K " << K << " k " << k;
      pos2 = pos1;
      pos1 = e_pos;
      pri2 = pri1;
      pri1 = pri;
    }
  }
}

TEST(RnmpcOffsetFreeFilter, RemovesAConstantBias) {
  for (const auto& [w, K] : {std::pair{0.0, 1.0}, {0.6, 0.5}, {0.2, 1.5}}) {
    OffsetFreeFilterOptions o;
    o.omega = w;
    o.K = K;
    OffsetFreeFilter filter(2, o);
    const Eigen::Vector2d bias(3.0, -0.2);
    for (int k = 0; k < 400; ++k)
      filter.Update(Eigen::Vector2d(10, 1) + bias, Eigen::Vector2d(10, 1));
    EXPECT_NEAR((filter.correction() - bias).norm(), 0.0, 1e-9);
    EXPECT_NEAR(filter.prior_error().norm(), 0.0, 1e-9);
  }
}

TEST(RnmpcOffsetFreeFilter, UnstableTuningsAreRejected) {
  std::string error;
  OffsetFreeFilterOptions o;
  EXPECT_TRUE(o.IsValid(&error));
  o.K = 2.0;  // omega = 0: pole at z = -1
  EXPECT_FALSE(o.IsValid(&error));
  o.omega = 0.5;
  o.K = 5.9;  // limit 2 (1.5) / 0.5 = 6
  EXPECT_TRUE(o.IsValid(&error));
  o.K = 6.1;
  EXPECT_FALSE(o.IsValid(&error));
  o = OffsetFreeFilterOptions();
  o.omega = 1.0;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_THROW(OffsetFreeFilter(2, o), srmpc::Error);
}

// The stationary Kalman gain of the random walk plus noise, by hand: Q = R = 1 gives the a
// priori variance P = (1 + sqrt 5) / 2 (the root of P^2 - P - 1 = 0) and L = P / (P + 1) =
// 1 / P = 0.618...; R = 0 gives L = 1.
TEST(RnmpcKalmanFilter, StationaryGainSolvesTheRiccatiEquationByHand) {
  const double phi = 0.5 * (1 + std::sqrt(5.0));
  EXPECT_NEAR(StationaryKalmanGain(1.0, 1.0), 1 / phi, 1e-15);
  EXPECT_DOUBLE_EQ(StationaryKalmanGain(0.3, 0.0), 1.0);
  // Q = 0.25, R = 1: P^2 - 0.25 P - 0.25 = 0, P = (0.25 + sqrt(0.0625 + 1)) / 2.
  const double p = 0.5 * (0.25 + std::sqrt(0.0625 + 1.0));
  EXPECT_NEAR(StationaryKalmanGain(0.5, 1.0), p / (p + 1), 1e-15);
}

// The same gain as the limit of the time-varying filter's covariance recursion (an
// independent computation): P- = P+ + Q, L = P- / (P- + R), P+ = (1 - L) P-.
TEST(RnmpcKalmanFilter, StationaryGainIsTheLimitOfTheCovarianceRecursion) {
  for (const auto& [sw, sv] : {std::pair{0.35, 0.3}, {0.03, 0.02}, {1e-3, 2.0}, {2.0, 1e-3}}) {
    double p_post = 100.0, gain = 0;
    for (int k = 0; k < 200000; ++k) {
      const double p_prior = p_post + sw * sw;
      gain = p_prior / (p_prior + sv * sv);
      p_post = (1 - gain) * p_prior;
    }
    EXPECT_NEAR(StationaryKalmanGain(sw, sv), gain, 1e-9) << sw << " " << sv;
  }
}

// With a noise-free sensor the Kalman form is the paper's dead-beat filter (eta = y_m - y_model,
// the history gets the measurement itself); with noise its gain is below 1 and the output
// estimate lies between the model's prior and the measurement.
TEST(RnmpcKalmanFilter, NoiseFreeSensorGivesThePapersFilter) {
  KalmanFilterOptions o;
  o.sigma_v = {0.0, 0.0};
  OffsetFreeFilter kalman(o);
  OffsetFreeFilter paper(2);
  EXPECT_TRUE(kalman.history_estimate());
  EXPECT_FALSE(paper.history_estimate());
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n;
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector2d y_m(n(rng), n(rng)), y_model(n(rng), n(rng));
    kalman.Update(y_m, y_model);
    paper.Update(y_m, y_model);
    EXPECT_NEAR((kalman.correction() - paper.correction()).norm(), 0.0, 1e-14);
    EXPECT_NEAR((kalman.output_estimate() - y_m).norm(), 0.0, 1e-14);
  }
  KalmanFilterOptions noisy;  // the defaults: the sensors' noise
  OffsetFreeFilter f(noisy);
  EXPECT_GT(f.gain()[0], 0.0);
  EXPECT_LT(f.gain()[0], 1.0);
  f.Update(Eigen::Vector2d(10, 1), Eigen::Vector2d(9, 0.9));
  EXPECT_GT(f.output_estimate()[0], 9.0);
  EXPECT_LT(f.output_estimate()[0], 10.0);
  KalmanFilterOptions bad;
  bad.sigma_w = {0.0, 0.1};
  EXPECT_THROW(OffsetFreeFilter{bad}, Error);
}

}  // namespace
}  // namespace srmpc::rnmpc
