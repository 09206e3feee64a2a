// The JSON model and problem readers on arbitrary documents: the Pareto front
// (sr::FrontFromJson), the models manifest (narx::ManifestFromJson, with the fronts it names
// looked up in the shipped models/ folder, so that valid pairs reach the deeper checks), the QP
// problem (qp::ProblemFromJson), the scenario file (rnmpc::ApplyScenarioJson), a data set's
// dataset.json (narx::DatasetMetaFromJson), a campaign's campaign.json
// (narx::CampaignMetaFromJson), an SR checkpoint (sr::CheckpointFromJson) and a robustness
// study's campaign.json (rnmpc::StudyIdentityFromJson). Which reader runs is chosen at build time
// (FUZZ_READER) so that each has its own target and corpus. Text that is not JSON is rejected by
// the harness.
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
#elif FUZZ_READER == 5
#include "srmpc/narx/dataset_io.h"
#elif FUZZ_READER == 6
#include "srmpc/narx/pipeline.h"
#elif FUZZ_READER == 7
#include "srmpc/sr_engine/search.h"
#elif FUZZ_READER == 8
#include "srmpc/rnmpc/study_folder.h"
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
#elif FUZZ_READER == 5
    srmpc::narx::DatasetMetaFromJson(j, "fuzz_dataset.json");
#elif FUZZ_READER == 6
    srmpc::narx::CampaignMetaFromJson(j, "fuzz_campaign.json", "fuzz");
#elif FUZZ_READER == 7
    srmpc::sr::SearchOptions options;
    srmpc::sr::CheckpointFromJson(j, "fuzz_checkpoint.json", &options);
#elif FUZZ_READER == 8
    srmpc::rnmpc::StudyIdentityFromJson(j, "fuzz_study.json");
#else
#error "FUZZ_READER must be 1..8"
#endif
  });
}
