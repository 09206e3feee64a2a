// NarxPredictor: the recursive horizon and its dY/dU, checked against an independent
// reimplementation of the recursion on ceres::Jet (forward-mode autodiff through the whole
// horizon, written from the timing convention of predictor.h rather than from its code), against
// central finite differences of the whole horizon, and against hand-computed values.
#include <cmath>
#include <functional>
#include <iostream>
#include <random>

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "common/test_util.h"
#include "runtime_test_util.h"
#include "srmpc/common/error.h"
#include "srmpc/narx/predictor.h"
#include "srmpc/sr_engine/interpreter.h"

namespace srmpc::narx {
namespace {

using namespace srmpc::narx::test;

const ScaleMap kScales = {
    {"H", {30.0, 12.0}}, {"qc", {2.0, 0.7}}, {"f", {45.0, 8.66}}, {"zc", {0.34, 0.14}}};
const std::vector<std::string> kHFeatures = {"H_t1", "qc_t1", "f_t0", "f_t1", "zc_t0"};
const std::vector<std::string> kQcFeatures = {"qc_t1", "H_t2", "f_t0", "zc_t0", "zc_t2"};

// H(t): 0.9 s0 + 0.05 s1 s2 + 0.2 sin(s2 - s3) + 0.1 tanh(s4)  (cross-output lag qc_t1)
sr::Expression HExpr() {
  return Add(
      Add(Add(Mul(C(0.9), V(0)), Mul(C(0.05), Mul(V(1), V(2)))), Mul(C(0.2), Sin(Sub(V(2), V(3))))),
      Mul(C(0.1), Tanh(V(4))));
}
// qc(t): 0.7 s0 + 0.1 s1 + 0.2 s2 s3 + 0.05 exp(0.5 s4)  (output lag 2, input lag 2)
sr::Expression QcExpr() {
  return Add(Add(Add(Mul(C(0.7), V(0)), Mul(C(0.1), V(1))), Mul(C(0.2), Mul(V(2), V(3)))),
             Mul(C(0.05), Exp(Mul(C(0.5), V(4)))));
}

NarxModel MakeModel(const std::vector<std::string>& features, const std::string& out,
                    const sr::Expression& e, bool raw = false) {
  const auto front = MakeFront(features, out + "_t0",
                               DatasetJson(out, {"H", "qc"}, {"f", "zc"}, kScales, raw), {e});
  return NarxModel::FromFront(front, 0, out + ".json");
}

NarxPredictor MakePair() {
  return NarxPredictor(
      {MakeModel(kHFeatures, "H", HExpr()), MakeModel(kQcFeatures, "qc", QcExpr())}, {"H", "qc"},
      {"f", "zc"});
}

// Past values: yh[l] = y(k-l), uh[l] = u(k-1-l).
struct History {
  std::vector<Eigen::Vector2d> yh, uh;
};

History RandomHistory(std::mt19937_64* rng, int ny, int nu) {
  std::uniform_real_distribution<double> H(30, 50), qc(1, 3), f(35, 55), zc(0.2, 0.5);
  History h;
  for (int l = 0; l < ny; ++l) h.yh.push_back({H(*rng), qc(*rng)});
  for (int l = 0; l < nu; ++l) h.uh.push_back({f(*rng), zc(*rng)});
  return h;
}

// Loads the history into the predictor through its public API (oldest sample first).
void LoadHistory(NarxPredictor* p, const History& h) {
  const int n = static_cast<int>(std::max(h.yh.size(), h.uh.size()));
  p->ResetSteady(h.uh.back(), h.yh.back());
  // After the Push of step s (s = n-1 .. 0) y(k-s) and u(k-1-s) are the newest samples.
  for (int s = n - 1; s >= 0; --s) {
    const Eigen::Vector2d u = h.uh[std::min<int>(s, h.uh.size() - 1)];
    const Eigen::Vector2d y = h.yh[std::min<int>(s, h.yh.size() - 1)];
    p->Push(u, y);
  }
}

// The reference recursion: time-indexed lookups y_at(t), u_at(t) and the scaled model on T.
template <typename T>
std::vector<std::array<T, 2>> ReferencePredict(const std::vector<NarxModel>& models,
                                               const History& h,
                                               const std::vector<std::array<T, 2>>& U) {
  const int Np = static_cast<int>(U.size());
  std::vector<std::array<T, 2>> Y(Np);
  // Times relative to k: y at k - l (l >= 0) from the history, at k + m (m >= 1) predicted.
  auto y_at = [&](int rel, int o) -> T {
    return rel <= 0 ? T(h.yh.at(-rel)(o)) : Y.at(rel - 1)[o];
  };
  auto u_at = [&](int rel, int i) -> T {
    return rel >= 0 ? U.at(rel)[i] : T(h.uh.at(-rel - 1)(i));
  };
  const std::vector<std::string> outs = {"H", "qc"}, ins = {"f", "zc"};
  for (int j = 0; j < Np; ++j) {
    const int t = j + 1;  // target time relative to k
    for (int o = 0; o < 2; ++o) {
      const NarxModel& m = models[o];
      std::vector<T> s;
      for (const NarxRegressor& r : m.regressors()) {
        const auto& os = kScales.at(r.variable);
        T x = r.is_output ? y_at(t - r.lag, r.variable == "H" ? 0 : 1)
                          : u_at(t - 1 - r.lag, r.variable == "f" ? 0 : 1);
        s.push_back((x - os.first) / os.second);
      }
      std::vector<T> c;
      for (double v : m.expression().constants) c.push_back(T(v));
      const auto& oy = kScales.at(outs[o]);
      Y[j][o] = oy.first + oy.second * sr::EvaluateRow<T>(m.expression(), s.data(), c.data());
    }
  }
  return Y;
}

Eigen::MatrixXd RandomInputs(std::mt19937_64* rng, int Np) {
  std::uniform_real_distribution<double> f(35, 55), zc(0.2, 0.5);
  Eigen::MatrixXd U(Np, 2);
  for (int j = 0; j < Np; ++j) U.row(j) << f(*rng), zc(*rng);
  return U;
}

TEST(NarxPredictor, HistoryLengthsFromLags) {
  NarxPredictor p = MakePair();
  EXPECT_EQ(p.output_history(), 2);  // H_t2
  EXPECT_EQ(p.input_history(), 2);   // zc_t2
  EXPECT_EQ(p.num_outputs(), 2);
  EXPECT_EQ(p.num_inputs(), 2);
}

TEST(NarxPredictor, DerivativesMatchAutodiffAndFiniteDifferences) {
  constexpr int Np = 8;
  using J = ceres::Jet<double, 2 * Np>;
  NarxPredictor p = MakePair();
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    const History h = RandomHistory(&rng, 2, 2);
    LoadHistory(&p, h);
    const Eigen::MatrixXd U = RandomInputs(&rng, Np);
    Eigen::MatrixXd Y, dYdU;
    ASSERT_TRUE(p.Predict(U, &Y, &dYdU));
    ASSERT_EQ(dYdU.rows(), 2 * Np);
    ASSERT_EQ(dYdU.cols(), 2 * Np);

    std::vector<std::array<J, 2>> Uj(Np);
    for (int j = 0; j < Np; ++j) {
      for (int i = 0; i < 2; ++i) Uj[j][i] = J(U(j, i), 2 * j + i);
    }
    const auto Yj = ReferencePredict<J>(p.models(), h, Uj);
    for (int j = 0; j < Np; ++j) {
      for (int o = 0; o < 2; ++o) {
        EXPECT_NEAR(Y(j, o), Yj[j][o].a, 1e-12 * std::max(1.0, std::abs(Y(j, o))));
        for (int c = 0; c < 2 * Np; ++c) {
          EXPECT_NEAR(dYdU(2 * j + o, c), Yj[j][o].v[c],
                      1e-11 * std::max(1.0, std::abs(Yj[j][o].v[c])))
              << "row " << 2 * j + o << " col " << c;
        }
      }
    }
    // Central differences of the whole horizon, one input at a time.
    Eigen::MatrixXd Yp, Ym;
    for (int c = 0; c < 2 * Np; ++c) {
      const double hstep = c % 2 == 0 ? 1e-4 : 1e-6;
      Eigen::MatrixXd Up = U, Um = U;
      Up(c / 2, c % 2) += hstep;
      Um(c / 2, c % 2) -= hstep;
      ASSERT_TRUE(p.Predict(Up, &Yp, nullptr));
      ASSERT_TRUE(p.Predict(Um, &Ym, nullptr));
      for (int j = 0; j < Np; ++j) {
        for (int o = 0; o < 2; ++o) {
          const double fd = (Yp(j, o) - Ym(j, o)) / (2 * hstep);
          EXPECT_NEAR(dYdU(2 * j + o, c), fd, 1e-5 * std::max(1.0, std::abs(fd)));
        }
      }
    }
  }
}

TEST(NarxPredictor, CausalBlocksAboveTheDiagonalAreZero) {
  constexpr int Np = 6;
  NarxPredictor p = MakePair();
  std::mt19937_64 rng(9);
  LoadHistory(&p, RandomHistory(&rng, 2, 2));
  Eigen::MatrixXd Y, dYdU;
  ASSERT_TRUE(p.Predict(RandomInputs(&rng, Np), &Y, &dYdU));
  for (int j = 0; j < Np; ++j) {
    for (int i = 0; i < Np; ++i) {
      const double block = dYdU.block(2 * j, 2 * i, 2, 2).cwiseAbs().maxCoeff();
      if (i > j) {
        EXPECT_EQ(block, 0.0) << "block (" << j << ", " << i << ")";
      } else {
        EXPECT_GT(block, 0.0) << "block (" << j << ", " << i << ")";  // f_t0 acts at once
      }
    }
  }
}

// Raw values and integer coefficients make every prediction an exact integer: the timing of
// each regressor is visible in the digits.
TEST(NarxPredictor, TimingConventionByHand) {
  // H(t) = f_t0 + 10 f_t1 + 100 H_t1 + 1000 H_t2  (raw units, no scaler)
  const sr::Expression e =
      Add(Add(Add(V(0), Mul(C(10), V(1))), Mul(C(100), V(2))), Mul(C(1000), V(3)));
  NarxModel m = MakeModel({"f_t0", "f_t1", "H_t1", "H_t2"}, "H", e, /*raw=*/true);
  NarxPredictor p({m}, {"H"}, {"f"});
  p.ResetSteady(Eigen::VectorXd::Constant(1, 0.0), Eigen::VectorXd::Constant(1, 0.0));
  p.Push(Eigen::VectorXd::Constant(1, 1.0),
         Eigen::VectorXd::Constant(1, 2.0));  // u(k-2)=1, y(k-1)=2
  p.Push(Eigen::VectorXd::Constant(1, 3.0), Eigen::VectorXd::Constant(1, 4.0));  // u(k-1)=3, y(k)=4
  Eigen::MatrixXd U(3, 1);
  U << 5, 7, 9;
  Eigen::MatrixXd Y, dYdU;
  ASSERT_TRUE(p.Predict(U, &Y, &dYdU));
  const double y1 = 5 + 10 * 3 + 100 * 4 + 1000 * 2;
  const double y2 = 7 + 10 * 5 + 100 * y1 + 1000 * 4;
  const double y3 = 9 + 10 * 7 + 100 * y2 + 1000 * y1;
  EXPECT_EQ(Y(0, 0), y1);
  EXPECT_EQ(Y(1, 0), y2);
  EXPECT_EQ(Y(2, 0), y3);
  // dy1/du0 = 1; dy2/du0 = 10 + 100; dy3/du0 = 100 * 110 + 1000 * 1 + 10 * 0 ...
  EXPECT_EQ(dYdU(0, 0), 1);
  EXPECT_EQ(dYdU(1, 0), 110);
  EXPECT_EQ(dYdU(1, 1), 1);
  EXPECT_EQ(dYdU(2, 0), 100 * 110 + 1000 * 1);
  EXPECT_EQ(dYdU(2, 1), 10 + 100 * 1);
  EXPECT_EQ(dYdU(2, 2), 1);
  Eigen::VectorXd y1v;
  ASSERT_TRUE(p.PredictOneStep(Eigen::VectorXd::Constant(1, 5.0), &y1v));
  EXPECT_EQ(y1v(0), y1);
}

// y(t) = y(t-1) + g(f_t0 - f_t1, zc_t0 - zc_t1) with g(0, 0) = 0: a constant input keeps any
// output constant over the horizon.
TEST(NarxPredictor, SteadyStateIsKeptAtConstantInput) {
  // s0 + 0.5 sin(s1 - s2) + 0.3 (s1 - s2) s3 + 0.2 (s3 - s4)
  const sr::Expression e = Add(
      Add(Add(V(0), Mul(C(0.5), Sin(Sub(V(1), V(2))))), Mul(C(0.3), Mul(Sub(V(1), V(2)), V(3)))),
      Mul(C(0.2), Sub(V(3), V(4))));
  NarxModel m = MakeModel({"H_t1", "f_t0", "f_t1", "zc_t0", "zc_t1"}, "H", e);
  NarxPredictor p({m}, {"H"}, {"f", "zc"});
  Eigen::VectorXd u(2), y(1);
  u << 47.3, 0.27;
  y << 41.9;
  p.ResetSteady(u, y);
  Eigen::MatrixXd U(8, 2);
  U.rowwise() = u.transpose();
  Eigen::MatrixXd Y, dYdU;
  ASSERT_TRUE(p.Predict(U, &Y, &dYdU));
  for (int j = 0; j < 8; ++j) EXPECT_NEAR(Y(j, 0), 41.9, 1e-12) << j;
  // A step in f at j = 2 then changes the output from j = 2 on only.
  U(2, 0) += 1.0;
  for (int j = 3; j < 8; ++j) U(j, 0) += 1.0;
  ASSERT_TRUE(p.Predict(U, &Y, nullptr));
  EXPECT_NEAR(Y(1, 0), 41.9, 1e-12);
  EXPECT_GT(std::abs(Y(2, 0) - 41.9), 1e-3);
}

TEST(NarxPredictor, ConstructorErrorsNameModelAndRegressor) {
  const auto& message = srmpc::test::ErrorMessage;
  const std::string wrong_output = message([] {
    NarxPredictor({MakeModel(kHFeatures, "H", HExpr())}, {"qc"}, {"f", "zc"});
  });
  EXPECT_NE(wrong_output.find("H.json"), std::string::npos) << wrong_output;
  const std::string missing_input = message([] {
    NarxPredictor({MakeModel(kHFeatures, "H", HExpr()), MakeModel(kQcFeatures, "qc", QcExpr())},
                  {"H", "qc"}, {"f"});
  });
  EXPECT_NE(missing_input.find("zc_t0"), std::string::npos) << missing_input;
  const std::string missing_output = message([] {
    NarxPredictor({MakeModel(kHFeatures, "H", HExpr())}, {"H"}, {"f", "zc"});  // qc_t1 has no model
  });
  EXPECT_NE(missing_output.find("qc_t1"), std::string::npos) << missing_output;
}

}  // namespace
}  // namespace srmpc::narx
