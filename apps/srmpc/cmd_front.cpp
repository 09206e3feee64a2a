// `srmpc front <action>`: work with Pareto-front JSON files. Actions are sub-subcommands in
// the table below: show, select (one member, optionally as a one-member front), export (C,
// LaTeX, sympy or infix), import (a hand-typed equation becomes a one-member front) and upgrade
// (a front rewritten in the current schema version).
#include <cctype>
#include <cmath>
#include <iostream>
#include <limits>
#include <map>
#include <optional>

#include "command.h"
#include "fit_data.h"
#include "srmpc/common/atomic_file.h"
#include "srmpc/common/error.h"
#include "srmpc/common/version.h"
#include "srmpc/narx/front_dataset.h"
#include "srmpc/sr_engine/constant_fitter.h"
#include "srmpc/sr_engine/dataset.h"
#include "srmpc/sr_engine/export.h"
#include "srmpc/sr_engine/interpreter.h"
#include "srmpc/sr_engine/pareto.h"
#include "srmpc/sr_engine/parser.h"
#include "srmpc/sr_engine/template.h"

namespace srmpc::cli {
namespace {

namespace po = boost::program_options;

// LaTeX of a member: templated members show each sub-expression once, the template and the
// expanded equation.
std::string MemberLatex(const sr::ParetoFront& front, const sr::FrontMember& m) {
  if (m.parts.empty() || front.template_expression.empty())
    return sr::ToLatex(m.expr, front.features);
  return sr::TemplateToLatex(front.Template(), m.parts, front.target);
}

int RunShow(int argc, char** argv) {
  po::options_description flags("srmpc front show flags");
  flags.add_options()("front", po::value<std::string>()->required(), "Pareto-front JSON file")(
      "select", po::value<std::string>(),
      "selection rule: best, accuracy or score (default: the file's)")(
      "latex", "print LaTeX instead of infix equations");
  po::positional_options_description positional;
  positional.add("front", 1);
  po::variables_map vm;
  int exit_code = kExitOk;
  if (!ParseFlags(argv[0], "FRONT.json [--select RULE] [--latex]", flags, argc, argv, &vm,
                  &exit_code, &positional)) {
    return exit_code;
  }
  return RunGuarded(argv[0], [&]() -> int {
    const sr::ParetoFront front = sr::ReadFront(vm["front"].as<std::string>());
    const std::string rule =
        vm.count("select") ? vm["select"].as<std::string>() : front.model_selection;
    if (vm.count("latex")) {
      const int pick = sr::SelectMember(front, rule);
      for (int i = 0; i < static_cast<int>(front.members.size()); ++i) {
        std::cout << (i == pick ? ">> " : "   ") << front.members[i].complexity << "  "
                  << MemberLatex(front, front.members[i]) << "\n";
      }
      return kExitOk;
    }
    std::cout << sr::FrontTable(front, rule);
    return kExitOk;
  });
}

// --- member selection flags shared by select and export ---------------------------------------

void AddSelectionFlags(po::options_description* flags) {
  flags->add_options()("rule", po::value<std::string>(),
                       "selection rule: best, accuracy or score (default: the file's)")(
      "complexity", po::value<int>(), "the member with exactly this complexity")(
      "index", po::value<int>(), "the member at this index (0 = simplest)");
}

sr::MemberSelection SelectionFromFlags(const po::variables_map& vm, const sr::ParetoFront& front) {
  const int given = static_cast<int>(vm.count("rule") + vm.count("complexity") + vm.count("index"));
  if (given > 1) UsageError("give at most one of --rule, --complexity or --index");
  if (vm.count("complexity")) return sr::MemberSelection::Complexity(vm["complexity"].as<int>());
  if (vm.count("index")) return sr::MemberSelection::Index(vm["index"].as<int>());
  return sr::MemberSelection::Rule(vm.count("rule") ? vm["rule"].as<std::string>()
                                                    : front.model_selection);
}

nlohmann::json NumOrNull(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

std::string Fmt(double v) { return std::isfinite(v) ? sr::FormatNumber(v) : "n/a"; }

// A one-member front holding member `index` of `front`; everything else is kept, so every front
// reader (the model runtime, the manifest) loads it like the original.
sr::ParetoFront OneMemberFront(const sr::ParetoFront& front, int index,
                               const sr::MemberSelection& sel, const std::string& source) {
  sr::ParetoFront one = front;
  one.dataset = narx::WithScalerOnce(front.dataset, source);  // written in the current form
  one.members = {front.members[index]};
  one.search["selected_from"] = {{"file", source},
                                 {"selection", sel.ToJson()},
                                 {"index", index},
                                 {"members", front.members.size()}};
  return one;
}

int RunSelect(int argc, char** argv) {
  po::options_description flags("srmpc front select flags");
  flags.add_options()("front", po::value<std::string>()->required(), "Pareto-front JSON file");
  AddSelectionFlags(&flags);
  flags.add_options()("json", "print the member as a JSON object")(
      "out", po::value<std::string>(), "write a one-member front file (same schema)");
  po::positional_options_description positional;
  positional.add("front", 1);
  po::variables_map vm;
  int exit_code = kExitOk;
  if (!ParseFlags(argv[0],
                  "FRONT.json (--rule best|accuracy|score | --complexity N | --index I) [--json] "
                  "[--out member.json]",
                  flags, argc, argv, &vm, &exit_code, &positional)) {
    return exit_code;
  }
  return RunGuarded(argv[0], [&]() -> int {
    const std::string source = vm["front"].as<std::string>();
    OutputGuard guard;
    guard.Input("--front", source);
    if (vm.count("out")) guard.Output("--out", vm["out"].as<std::string>());
    guard.Check();
    const sr::ParetoFront front = sr::ReadFront(source);
    const sr::MemberSelection sel = SelectionFromFlags(vm, front);
    const int index = sr::SelectMember(front, sel, source);
    const sr::FrontMember& m = front.members[index];
    if (vm.count("out"))
      sr::WriteFront(vm["out"].as<std::string>(), OneMemberFront(front, index, sel, source));
    const bool templated = !m.parts.empty() && !front.template_expression.empty();
    if (vm.count("json")) {
      nlohmann::json j = {{"front", source},
                          {"selection", sel.ToJson()},
                          {"index", index},
                          {"members", front.members.size()},
                          {"target", front.target},
                          {"features", front.features},
                          {"complexity", m.complexity},
                          {"loss", NumOrNull(m.loss)},
                          {"validation_loss", NumOrNull(m.validation_loss)},
                          {"score", NumOrNull(m.score)},
                          {"infix", sr::ToInfix(m.expr, front.features)},
                          {"latex", MemberLatex(front, m)}};
      if (templated) {
        j["template"] = front.template_expression;
        j["definitions"] = sr::PartsToString(front.Template(), m.parts);
      }
      PrintJson(j);
    } else {
      std::cout << "member " << index << " of " << front.members.size() << " (" << sel.ToString()
                << ")\n"
                << "  complexity       " << m.complexity << "\n"
                << "  loss             " << Fmt(m.loss) << "\n"
                << "  validation_loss  " << Fmt(m.validation_loss) << "\n"
                << "  score            " << Fmt(m.score) << "\n"
                << "  infix            " << front.target << " = "
                << sr::ToInfix(m.expr, front.features) << "\n"
                << "  latex            " << MemberLatex(front, m) << "\n";
      if (templated) {
        std::cout << "  template         " << front.template_expression << "\n"
                  << "  definitions      " << sr::PartsToString(front.Template(), m.parts) << "\n";
      }
    }
    if (vm.count("out")) std::cerr << argv[0] << ": wrote " << vm["out"].as<std::string>() << "\n";
    return kExitOk;
  });
}

// The target name mangled to a valid function name (H_t0 -> H_t0_model, "q c" -> q_c_model),
// else srmpc_model (sr::IsValidCFunctionName).
std::string DefaultFunctionName(const std::string& target) {
  std::string s;
  for (char c : target) s += (std::isalnum(static_cast<unsigned char>(c)) || c == '_') ? c : '_';
  s += "_model";
  return sr::IsValidCFunctionName(s) ? s : "srmpc_model";
}

int RunExport(int argc, char** argv) {
  po::options_description flags("srmpc front export flags");
  flags.add_options()("front", po::value<std::string>()->required(), "Pareto-front JSON file");
  AddSelectionFlags(&flags);
  flags.add_options()("format", po::value<std::string>()->required(), "c, latex, sympy or infix")(
      "name", po::value<std::string>(), "C function name (default: <target>_model)")(
      "out", po::value<std::string>(), "output file (default: standard output)");
  po::positional_options_description positional;
  positional.add("front", 1);
  po::variables_map vm;
  int exit_code = kExitOk;
  if (!ParseFlags(argv[0],
                  "FRONT.json [--rule R | --complexity N | --index I] --format c|latex|sympy|infix "
                  "[--name fn] [--out FILE]",
                  flags, argc, argv, &vm, &exit_code, &positional)) {
    return exit_code;
  }
  return RunGuarded(argv[0], [&]() -> int {
    const std::string source = vm["front"].as<std::string>();
    OutputGuard guard;
    guard.Input("--front", source);
    if (vm.count("out")) guard.Output("--out", vm["out"].as<std::string>());
    guard.Check();
    sr::ExportFormat format = sr::ExportFormat::kC;
    try {
      format = sr::ParseExportFormat(vm["format"].as<std::string>());
    } catch (const srmpc::Error& e) {
      UsageError(std::string("--format: ") + e.what());
    }
    if (vm.count("name") && format != sr::ExportFormat::kC)
      UsageError("--name applies to --format c only");
    std::string why;
    if (vm.count("name") && !sr::IsValidCFunctionName(vm["name"].as<std::string>(), &why))
      UsageError("--name: " + why);
    const sr::ParetoFront front = sr::ReadFront(source);
    const sr::MemberSelection sel = SelectionFromFlags(vm, front);
    const int index = sr::SelectMember(front, sel, source);
    const std::string name =
        vm.count("name") ? vm["name"].as<std::string>() : DefaultFunctionName(front.target);
    const sr::FrontMember& member = front.members[index];
    std::string text;
    if (!member.parts.empty() && !front.template_expression.empty() &&
        (format == sr::ExportFormat::kLatex || format == sr::ExportFormat::kSympy)) {
      // Templates: the sub-expressions once, the template, then the expanded equation.
      const sr::TemplateSpec spec = front.Template();
      text = (format == sr::ExportFormat::kLatex
                  ? sr::TemplateToLatex(spec, member.parts, front.target)
                  : sr::TemplateToSympy(spec, member.parts, front.target)) +
             "\n";
    } else {
      // C (value + gradient) and infix: the expanded plain expression.
      text = sr::ExportExpression(member.expr, front.features, format, name);
      if (format == sr::ExportFormat::kC && !member.parts.empty() &&
          !front.template_expression.empty()) {
        text = "/* Template: " + front.template_expression + "\n * " +
               sr::PartsToString(front.Template(), member.parts) +
               "\n * The functions below evaluate the expanded expression. */\n" + text;
      }
    }
    if (vm.count("out")) {
      WriteFileAtomically(vm["out"].as<std::string>(), text);
      std::cerr << argv[0] << ": wrote member " << index << " (" << sel.ToString() << ") to "
                << vm["out"].as<std::string>() << "\n";
    } else {
      std::cout << text;
    }
    return kExitOk;
  });
}

int RunImport(int argc, char** argv) {
  po::options_description flags("srmpc front import flags");
  flags.add_options()("equation", po::value<std::string>()->required(),
                      "the model, in infix over the dataset's regressor names "
                      "(with --template: the sub-expressions, \"G = a0 * a1; p1 = 2\")")(
      "template", po::value<std::string>(),
      "template expression, e.g. \"y = x0 + G(x1, x2) - G(x3, x4)\"")(
      "dataset", po::value<std::string>(), "dataset folder with dataset.json (narx layout)")(
      "train", po::value<std::string>(), "training CSV (header row, numeric columns)")(
      "valid", po::value<std::string>(), "validation CSV (same columns as --train)")(
      "features", po::value<std::string>(),
      "comma-separated feature columns (CSV form; default: all others)")(
      "target", po::value<std::string>()->required(), "target column, e.g. H_t0")(
      "fit-constants", "refit the equation's constants on the training data (Levenberg-Marquardt)")(
      "iterations", po::value<int>()->default_value(200), "LM iterations of --fit-constants, >= 1")(
      "out", po::value<std::string>()->required(), "output one-member Pareto-front JSON")(
      "json", "print a summary object (complexity, losses, infix) instead of text");
  po::variables_map vm;
  int exit_code = kExitOk;
  if (!ParseFlags(argv[0],
                  "--equation \"TEXT\" (--dataset DIR | --train A.csv [--valid B.csv]) --target T "
                  "--out front.json [--fit-constants]",
                  flags, argc, argv, &vm, &exit_code)) {
    return exit_code;
  }
  return RunGuarded(argv[0], [&]() -> int {
    CheckFitDataFlags(vm);
    OutputGuard guard;
    if (vm.count("dataset")) guard.InputDataset("--dataset", vm["dataset"].as<std::string>());
    if (vm.count("train")) guard.Input("--train", vm["train"].as<std::string>());
    if (vm.count("valid")) guard.Input("--valid", vm["valid"].as<std::string>());
    guard.Output("--out", vm["out"].as<std::string>());
    guard.Check();
    const int iterations = vm["iterations"].as<int>();
    if (iterations < 1) UsageError("--iterations must be >= 1");
    const std::string target = vm["target"].as<std::string>();
    // The same loaders as `srmpc fit`, so features, metadata and scaler are those a fit records.
    const sr::DatasetBundle data = LoadFitData(vm, target);
    const std::string equation = vm["equation"].as<std::string>();
    std::optional<sr::TemplateSpec> spec;
    sr::TemplateParts parts;
    sr::Expression expr;
    if (vm.count("template")) {
      spec = sr::ParseTemplate(vm["template"].as<std::string>(), data.train.feature_names);
      parts = sr::ParseParts(*spec, equation);
      expr = sr::ExpandTemplate(*spec, parts);
    } else {
      expr = sr::ParseInfix(equation, data.train.feature_names);
    }

    sr::BatchScratch<double> scratch;
    std::vector<double> buf;
    const double initial_loss =
        sr::MeanSquaredError(expr, data.train.view(), data.train.y.data(), &scratch, &buf);
    nlohmann::json fit = nullptr;
    if (vm.count("fit-constants")) {
      sr::ConstantRefitOptions refit;
      refit.max_iterations = iterations;
      sr::FitSummary s;
      if (spec) {
        s = sr::RefitTemplateConstants(*spec, data.train.view(), data.train.y.data(), refit,
                                       &parts);
        expr = sr::ExpandTemplate(*spec, parts);
      } else {
        s = sr::RefitConstants(data.train.view(), data.train.y.data(), refit, &expr);
      }
      fit = {{"status", sr::ToString(s.status)},
             {"message", s.message},
             {"iterations", s.iterations},
             {"initial_loss", NumOrNull(s.initial_loss)},
             {"final_loss", NumOrNull(s.final_loss)}};
      std::cerr << argv[0] << ": constant refit: " << s.message << " (loss " << Fmt(initial_loss)
                << " -> "
                << Fmt(sr::MeanSquaredError(expr, data.train.view(), data.train.y.data(), &scratch,
                                            &buf))
                << ", " << s.iterations << " iterations)\n";
    }

    sr::ParetoFront front;
    front.producer = kProducer;
    front.target = data.train.target_name;
    front.features = data.train.feature_names;
    front.seed = 0;
    front.dataset = data.metadata;
    // No search ran: the options are the defaults whose complexity weights gave `complexity`.
    sr::SearchOptions defaults;
    if (spec) {
      defaults.template_expression = spec->text;
      front.template_expression = spec->text;
    }
    front.options = sr::ToJson(defaults);
    front.model_selection = "best";
    sr::FrontMember m;
    m.expr = expr;
    m.parts = parts;
    m.complexity = spec ? sr::TemplateComplexity(parts, sr::ComplexityWeights{})
                        : sr::Complexity(expr, sr::ComplexityWeights{});
    m.loss = sr::MeanSquaredError(expr, data.train.view(), data.train.y.data(), &scratch, &buf);
    m.validation_loss = data.validation
                            ? sr::MeanSquaredError(expr, data.validation->view(),
                                                   data.validation->y.data(), &scratch, &buf)
                            : std::numeric_limits<double>::quiet_NaN();
    m.score = 0;
    front.members = {m};
    front.search = {{"status", "imported"},
                    {"message", "hand-typed equation imported by srmpc front import"},
                    {"equation", equation},
                    {"fit_constants", fit},
                    {"loss", "mse"}};
    const std::string out = vm["out"].as<std::string>();
    sr::WriteFront(out, front);
    if (vm.count("json")) {
      PrintJson({{"out", out},
                 {"target", front.target},
                 {"complexity", m.complexity},
                 {"loss", NumOrNull(m.loss)},
                 {"validation_loss", NumOrNull(m.validation_loss)},
                 {"infix", sr::ToInfix(expr, front.features)},
                 {"constants_refit", vm.count("fit-constants") > 0}});
    } else {
      if (spec) std::cout << sr::PartsToString(*spec, parts) << "\n";
      std::cout << front.target << " = " << sr::ToInfix(expr, front.features) << "\n"
                << "  complexity " << m.complexity << ", training loss " << Fmt(m.loss)
                << ", validation loss " << Fmt(m.validation_loss) << "\n";
      if (!std::isfinite(m.loss)) {
        std::cout << "  note: the equation is non-finite on some training rows (infinite loss)\n";
      }
    }
    std::cerr << argv[0] << ": wrote " << out << "\n";
    return kExitOk;
  });
}

// Rewrites a front file in the current schema version through the library (sr::ReadFront,
// sr::WriteFront): the dataset's scaler stored once (narx::WithScalerOnce); members, options
// and metadata are kept as read.
int RunUpgrade(int argc, char** argv) {
  po::options_description flags("srmpc front upgrade flags");
  flags.add_options()("front", po::value<std::string>()->required(), "Pareto-front JSON file")(
      "out", po::value<std::string>()->required(), "the upgraded front (not the input file)");
  po::positional_options_description positional;
  positional.add("front", 1);
  po::variables_map vm;
  int exit_code = kExitOk;
  if (!ParseFlags(argv[0], "FRONT.json --out NEW.json", flags, argc, argv, &vm, &exit_code,
                  &positional)) {
    return exit_code;
  }
  return RunGuarded(argv[0], [&]() -> int {
    const std::string source = vm["front"].as<std::string>();
    const std::string out = vm["out"].as<std::string>();
    OutputGuard guard;
    guard.Input("--front", source);
    guard.Output("--out", out);
    guard.Check();
    sr::ParetoFront front = sr::ReadFront(source);
    front.dataset = narx::WithScalerOnce(front.dataset, source);
    sr::WriteFront(out, front);
    std::cerr << argv[0] << ": wrote " << out << " (schema version " << sr::kParetoSchemaVersion
              << ")\n";
    return kExitOk;
  });
}

using Action = int (*)(int, char**);
const std::map<std::string, std::pair<Action, const char*>>& Actions() {
  static const std::map<std::string, std::pair<Action, const char*>> table = {
      {"show", {RunShow, "print the front as a table"}},
      {"select",
       {RunSelect,
        "print one member (--rule, --complexity, --index); --out writes a one-member front"}},
      {"export", {RunExport, "one member as C (value + gradient), LaTeX, sympy or infix"}},
      {"import",
       {RunImport,
        "a hand-typed equation becomes a one-member front, losses computed on the data"}},
      {"upgrade", {RunUpgrade, "rewrite a front in the current schema version (--out)"}},
  };
  return table;
}

int RunFront(int argc, char** argv) {
  auto usage = [&](std::ostream& out) {
    out << "usage: " << argv[0] << " <action> [flags]\n\nactions:\n";
    for (const auto& [name, a] : Actions()) out << "  " << name << "  " << a.second << "\n";
  };
  if (argc < 2) {
    usage(std::cerr);
    return kExitUsage;
  }
  const std::string action = argv[1];
  if (action == "--help" || action == "-h") {
    usage(std::cout);
    return kExitOk;
  }
  const auto it = Actions().find(action);
  if (it == Actions().end()) {
    std::cerr << argv[0] << ": unknown action '" << action << "'\n";
    usage(std::cerr);
    return kExitUsage;
  }
  std::string name = std::string(argv[0]) + " " + action;
  argv[1] = name.data();
  return it->second.first(argc - 1, argv + 1);
}

SRMPC_REGISTER_COMMAND("front", "Pareto-front JSON files (front show|select|export|import)",
                       RunFront);

}  // namespace
}  // namespace srmpc::cli
