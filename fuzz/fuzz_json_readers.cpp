// The JSON model and problem readers on arbitrary documents: the Pareto front
// (sr::FrontFromJson), the models manifest (narx::ManifestFromJson, with the fronts it names
// looked up in the shipped models/ folder, so that valid pairs reach the deeper checks), the QP
// problem (qp::ProblemFromJson) and the scenario
// file (rnmpc::ApplyScenarioJson). Which reader runs is chosen at build time (FUZZ_READER) so
// that each has its own target and corpus. Text that is not JSON is rejected by the harness.
#include <nlohmann/json.hpp>

#include "fuzz_util.h"
#if FUZZ_READER == 1
#include "srmpc/sr_engine/pareto.h"
#elif FUZZ_READER == 2
#include "srmpc/narx/manifest.h"
#elif FUZZ_READER == 3
#include "srmpc/qp/problem_io.h"
#elif FUZZ_READER == 4
#include "srmpc/rnmpc/scenario.h"
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const nlohmann::json j = nlohmann::json::parse(srmpc::fuzz::Text(data, size), nullptr,
                                                 /*allow_exceptions=*/false);
  if (j.is_discarded()) return 0;
  return srmpc::fuzz::Guarded([&] {
#if FUZZ_READER == 1
    srmpc::sr::FrontFromJson(j, "fuzz_front.json");
#elif FUZZ_READER == 2
    srmpc::narx::ManifestFromJson(j, SRMPC_MODELS_DIR, "fuzz_manifest.json");
#elif FUZZ_READER == 3
    srmpc::qp::ProblemFromJson(j, "fuzz_qp.json");
#elif FUZZ_READER == 4
    srmpc::rnmpc::ScenarioSpec spec = srmpc::rnmpc::ScenarioSpec::Builtin("2");
    srmpc::rnmpc::ApplyScenarioJson(j, "fuzz_scenario.json", &spec);
#else
#error "FUZZ_READER must be 1..4"
#endif
  });
}
