// The model runtime on the SHIPPED models (models/manifest.json): one NarxPredictor::Predict of a
// pair over the controller's horizon (Np = 8), with and without dY/dU, and one model's value +
// gradient. The controller calls Predict once per model and SQP iteration.
#include <benchmark/benchmark.h>

#include <Eigen/Core>

#include "srmpc/narx/manifest.h"

namespace {

using srmpc::narx::NarxPredictor;

NarxPredictor LoadShipped(const std::string& pair) {
  const auto manifest =
      srmpc::narx::ReadManifest(std::string(SRMPC_SOURCE_DIR) + "/models/manifest.json");
  NarxPredictor p = srmpc::narx::LoadPair(manifest, pair);
  Eigen::VectorXd u(2), y(2);
  u << 50.0, 0.40;
  y << 80.0, 2.5;
  p.ResetSteady(u, y);
  return p;
}

Eigen::MatrixXd Inputs(int np) {
  Eigen::MatrixXd U(np, 2);
  for (int j = 0; j < np; ++j) U.row(j) << 50.0 + 0.5 * j, 0.40 + 0.005 * j;
  return U;
}

const char* kPairs[] = {"single_nominal", "zone1", "zone2", "zone3", "zone4"};

void BM_PredictWithDerivatives(benchmark::State& state) {
  NarxPredictor p = LoadShipped(kPairs[state.range(0)]);
  const Eigen::MatrixXd U = Inputs(8);
  Eigen::MatrixXd Y, dYdU;
  for (auto _ : state) {
    benchmark::DoNotOptimize(p.Predict(U, &Y, &dYdU));
    benchmark::DoNotOptimize(dYdU.data());
  }
  state.SetLabel(kPairs[state.range(0)]);
}
BENCHMARK(BM_PredictWithDerivatives)->DenseRange(0, 4);

void BM_PredictValuesOnly(benchmark::State& state) {
  NarxPredictor p = LoadShipped(kPairs[state.range(0)]);
  const Eigen::MatrixXd U = Inputs(8);
  Eigen::MatrixXd Y;
  for (auto _ : state) {
    benchmark::DoNotOptimize(p.Predict(U, &Y, nullptr));
    benchmark::DoNotOptimize(Y.data());
  }
  state.SetLabel(kPairs[state.range(0)]);
}
BENCHMARK(BM_PredictValuesOnly)->DenseRange(0, 4);

}  // namespace

BENCHMARK_MAIN();
