// Simulating a whole sampled input series: the engine behind `srmpc simulate`, the step-response
// study and (via Simulator) the data campaigns. Follows the reporting convention of
// docs/plant.md section 5: row k holds y_k, the output at t_k evaluated with the input held
// during [t_{k-1}, t_k), i.e. what is measured just before the input of row k is applied.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "srmpc/esp_model/simulator.h"

namespace srmpc::esp {

struct SeriesInput {
  double t_s = 0;  // time at which this row's inputs start to act [s], strictly increasing
  Inputs u;
  Disturbances d;
};

struct SeriesRow {
  double t_s = 0;
  Inputs u;  // this row's inputs (applied from t_s on)
  Disturbances d;
  Outputs y;  // y_k: measured at t_s, before u acts
};

struct SeriesResult {
  bool ok = false;
  std::string message;  // on failure: which row and why
  std::vector<SeriesRow> rows;
  long integrator_steps = 0;
};

// Simulates the series. The state starts at the steady state of the first row's inputs, or at
// x0 when given (then y_0 is evaluated with the first row's inputs). Never throws for bad
// values: the result carries a message naming the 0-based row.
SeriesResult SimulateSeries(const Model& model, const SimulatorOptions& options,
                            const std::vector<SeriesInput>& inputs,
                            const std::optional<State>& x0 = std::nullopt);

}  // namespace srmpc::esp
