// Pareto fronts: model selection (PySR's score, best / accuracy / score rules) and the
// versioned JSON file "srmpc.pareto_front" v3 (schema:
// sr_engine/schema/pareto_front.v3.schema.json; v1 and v2 files,
// sr_engine/schema/pareto_front.v{1,2}.schema.json, still load), plus a CSV table like PySR's
// hall_of_fame.csv.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "srmpc/common/json_reader.h"
#include "srmpc/sr_engine/dataset.h"
#include "srmpc/sr_engine/expression.h"
#include "srmpc/sr_engine/options.h"
#include "srmpc/sr_engine/search.h"

namespace srmpc::sr {

inline constexpr const char* kParetoSchema = "srmpc.pareto_front";
// Version 2 added templates (the top-level "template" and each member's "template" object).
// Version 3: the "dataset" metadata of a data-set fit holds the scaler once (inside its copy of
// dataset.json; narx/front_dataset.h). The reader loads versions 1 to 3.
inline constexpr int kParetoSchemaVersion = 3;

struct FrontMember {
  int complexity = 0;
  double loss = 0;             // training mean squared error
  double validation_loss = 0;  // NaN when there is no validation split
  double score = 0;            // -d log(loss) / d complexity against the previous member
  Expression expr;             // the plain expression (templated members: the expansion)
  TemplateParts parts;         // templated members: sub-expressions and parameters
};

struct ParetoFront {
  std::string producer;
  std::string target;
  std::vector<std::string> features;
  unsigned long long seed = 0;
  nlohmann::json options = nlohmann::json::object();
  nlohmann::json dataset = nlohmann::json::object();  // pass-through metadata (incl. scaler)
  nlohmann::json search = nlohmann::json::object();   // status, iterations, evaluations
  std::string model_selection = "best";
  std::string template_expression;   // the search's template, empty = plain
  std::vector<FrontMember> members;  // increasing complexity, decreasing loss

  // The parsed template (template_expression over `features`); throws when there is none.
  TemplateSpec Template() const;
};

// Losses below this x the baseline loss (the variance of the target) count as exact: the
// round-off level of double precision relative to the target's spread.
inline constexpr double kLossFloorRelative = 1e-24;

// PySR's score: member 0 gets 0; member i gets -log(loss_i / loss_{i-1}) / (c_i - c_{i-1}).
// Losses are floored at `loss_floor` (MakeFront uses 1e-24 x the baseline loss, i.e. the
// round-off level of double precision relative to the target's spread) so that members that
// only differ in round-off noise after an exact fit do not get spurious scores.
void ComputeScores(std::vector<FrontMember>* members, double loss_floor);

// Index of the selected member: "accuracy" = lowest loss; "score" = highest score; "best" =
// highest score among members with loss <= 1.5 x the lowest loss, where losses below the
// round-off floor (kLossFloorRelative x search.baseline_loss, when the front records it) count
// as equal, so that an exact law is not displaced by a larger member with less round-off.
// -1 when empty. Throws srmpc::Error for an unknown rule.
int SelectMember(const ParetoFront& front, const std::string& rule);

// Builds the front from a search result (validation losses computed when `validation`).
// Which member to take: a selection rule ("best", "accuracy", "score"), an exact complexity, or
// an index into the members (increasing complexity). Used by `srmpc front select`, the model
// runtime and the models manifest.
struct MemberSelection {
  enum class Kind { kRule, kComplexity, kIndex };
  Kind kind = Kind::kRule;
  std::string rule = "best";
  int value = 0;  // complexity or index

  static MemberSelection Rule(const std::string& rule);
  static MemberSelection Complexity(int complexity);
  static MemberSelection Index(int index);
  std::string ToString() const;  // "rule=best", "complexity=9", "index=3"
  // {"rule": "best"} | {"complexity": 9} | {"index": 3}; errors name the reader's file and
  // JSON path ("manifest.json: pairs.P.H.select.complexity: must be an integer ...").
  nlohmann::json ToJson() const;
  static MemberSelection FromJson(const JsonReader& j);
};

// Index of the selected member. Throws srmpc::Error naming `source` when the front is empty,
// the rule is unknown, no member has that complexity, or the index is out of range.
int SelectMember(const ParetoFront& front, const MemberSelection& selection,
                 const std::string& source);

ParetoFront MakeFront(const SearchResult& result, const SearchOptions& options,
                      const DatasetBundle& data);

nlohmann::json FrontToJson(const ParetoFront& front);
// Throws srmpc::Error naming `source` and the field for anything malformed or a newer version.
ParetoFront FrontFromJson(const nlohmann::json& j, const std::string& source);
void WriteFront(const std::filesystem::path& path, const ParetoFront& front);
ParetoFront ReadFront(const std::filesystem::path& path);

// CSV: complexity,loss,validation_loss,score,equation (one row per member).
std::string FrontCsv(const ParetoFront& front);
// A plain-text table for terminals; the selected member is marked with ">>".
std::string FrontTable(const ParetoFront& front, const std::string& rule);

}  // namespace srmpc::sr
