// The Options/Summary convention of CONTRIBUTING.md ("Options and summaries"), checked for every
// Options struct and every solver Summary of the libraries: a default-constructed Options is
// valid (its documented defaults are usable as they are), and a default Summary says that its
// solver was not called, is not usable and reports that in one line. A new Options or Summary
// type belongs in the lists below.
#include <string>

#include <gtest/gtest.h>

#include "srmpc/codegen/codegen.h"
#include "srmpc/esp_model/envelope.h"
#include "srmpc/esp_model/parameters.h"
#include "srmpc/esp_model/plant.h"
#include "srmpc/esp_model/simulator.h"
#include "srmpc/esp_model/steady_state.h"
#include "srmpc/narx/campaign.h"
#include "srmpc/narx/dataset.h"
#include "srmpc/narx/excitation.h"
#include "srmpc/narx/extrapolation.h"
#include "srmpc/narx/narx_builder.h"
#include "srmpc/narx/series_csv.h"
#include "srmpc/narx/split.h"
#include "srmpc/narx/validation.h"
#include "srmpc/nlp/ipopt_backend.h"
#include "srmpc/nlp/sqp_solver.h"
#include "srmpc/qp/settings.h"
#include "srmpc/qp/types.h"
#include "srmpc/results/bench_suite.h"
#include "srmpc/results/report.h"
#include "srmpc/rnmpc/nmpc.h"
#include "srmpc/rnmpc/offset_free_filter.h"
#include "srmpc/rnmpc/robustness.h"
#include "srmpc/rnmpc/scenario.h"
#include "srmpc/selection/calibration.h"
#include "srmpc/selection/ensemble_cover.h"
#include "srmpc/selection/manifest_build.h"
#include "srmpc/selection/risk_curve.h"
#include "srmpc/selection/select_nominal.h"
#include "srmpc/sr_engine/constant_fitter.h"
#include "srmpc/sr_engine/options.h"
#include "srmpc/sr_engine/search.h"

namespace srmpc {
namespace {

template <typename T>
class DefaultOptions : public ::testing::Test {};

using OptionsTypes = ::testing::Types<
    esp::SimulatorOptions, esp::PlantOptions, esp::EnvelopeSpec, esp::Parameters, qp::Settings,
    sr::SearchOptions, sr::ConstantFitOptions, sr::ConstantRefitOptions, nlp::SqpSolver::Options,
    nlp::IpoptBackend::Options, narx::DatasetOptions, narx::SplitOptions, narx::NarxOptions,
    narx::HorizonErrorOptions, narx::ExtrapolationRule, narx::DisturbanceOptions,
    narx::CampaignOptions, narx::ExcitationOptions, narx::SeriesCsvOptions, narx::ValidationOptions,
    rnmpc::OffsetFreeFilterOptions, selection::ManifestBuildOptions, rnmpc::CampaignConfig,
    selection::FrontCoverOptions, selection::SelectNominalOptions, rnmpc::ControllerTuning,
    rnmpc::SqpOptions, rnmpc::NmpcOptions, rnmpc::KalmanFilterOptions, rnmpc::BackoffTable,
    selection::CalibrationOptions, codegen::CodegenOptions, selection::RiskCurveOptions,
    results::ReportOptions, results::BenchSuiteOptions>;
TYPED_TEST_SUITE(DefaultOptions, OptionsTypes);

TYPED_TEST(DefaultOptions, AreValid) {
  const TypeParam options;
  std::string error = "untouched";
  EXPECT_TRUE(options.IsValid(&error)) << error;
  EXPECT_TRUE(options.IsValid(nullptr));  // the message is optional
}

template <typename T>
class DefaultSummary : public ::testing::Test {};

using SummaryTypes =
    ::testing::Types<qp::Info, esp::StepSummary, esp::SteadyState, esp::InverseSolution,
                     sr::SearchSummary, sr::FitSummary, nlp::SqpSolver::Summary,
                     nlp::IpoptBackend::Summary, narx::CampaignSummary, narx::HorizonErrorSummary,
                     narx::ValidationSummary, rnmpc::SqpSummary, results::ReportSummary>;
TYPED_TEST_SUITE(DefaultSummary, SummaryTypes);

TYPED_TEST(DefaultSummary, SaysNotCalledAndIsNotUsable) {
  const TypeParam summary;
  using Status = decltype(summary.status);
  EXPECT_EQ(summary.status, Status::kNotRun);
  const std::string message = summary.message;
  EXPECT_NE(message.find("was not called"), std::string::npos) << message;
  EXPECT_FALSE(summary.IsSolutionUsable());
  // ToString(Status) names the status; BriefReport starts with it and carries the message.
  const std::string name = ToString(summary.status);
  EXPECT_FALSE(name.empty());
  EXPECT_NE(name, "unknown");
  const std::string brief = summary.BriefReport();
  EXPECT_EQ(brief.rfind(name, 0), 0u) << brief;
  EXPECT_NE(brief.find(message), std::string::npos) << brief;
  EXPECT_EQ(brief.find('\n'), std::string::npos) << brief;  // one line
}

}  // namespace
}  // namespace srmpc
