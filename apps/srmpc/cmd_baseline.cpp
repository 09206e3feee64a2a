// `srmpc baseline`: least-squares increment polynomials as accuracy baselines for the SR fronts.
// For a NARX data set with target <y>_t0, lag feature <y>_t1 and inputs u_t0, u_t1 (every other
// <v>_t0 feature with its <v>_t1), the model
//   y_t0 = y_t1 + G(u_t0) - G(u_t1),   G = the monomials of degree 1..d of the inputs
// is linear in G's coefficients (G's constant cancels) and is fitted by Eigen least squares on
// the training rows; the command prints train / validation / test MSE of the one-step prediction
// (in the data set's units, i.e. scaled values unless the set was written with --raw), the
// coefficients, and the model as a template (usable with `front import --template` or as a
// guess) and as a plain equation.
#include <cmath>
#include <filesystem>
#include <functional>
#include <iostream>
#include <optional>

#include <Eigen/Dense>

#include "command.h"
#include "srmpc/common/csv.h"
#include "srmpc/common/error.h"
#include "srmpc/common/flag_list.h"
#include "srmpc/common/json_io.h"
#include "srmpc/common/json_reader.h"
#include "srmpc/narx/dataset_io.h"
#include "srmpc/sr_engine/dataset.h"
#include "srmpc/sr_engine/expression.h"
#include "srmpc/sr_engine/parser.h"
#include "srmpc/sr_engine/template.h"

namespace srmpc::cli {
namespace {

namespace po = boost::program_options;
namespace fs = std::filesystem;

struct Monomial {
  std::vector<int> power;  // per input
};

std::vector<Monomial> Monomials(int inputs, int degree) {
  std::vector<Monomial> out;
  std::vector<int> p(inputs, 0);
  // All exponent vectors with 1 <= sum <= degree, by total degree then lexicographically.
  for (int d = 1; d <= degree; ++d) {
    std::function<void(int, int)> rec = [&](int i, int left) {
      if (i == inputs - 1) {
        p[i] = left;
        out.push_back({p});
        return;
      }
      for (int k = left; k >= 0; --k) {
        p[i] = k;
        rec(i + 1, left - k);
      }
    };
    rec(0, d);
  }
  return out;
}

double Eval(const Monomial& m, const std::vector<double>& u) {
  double v = 1;
  for (std::size_t i = 0; i < u.size(); ++i) v *= std::pow(u[i], m.power[i]);
  return v;
}

std::string MonomialInfix(const Monomial& m, const std::vector<std::string>& names) {
  std::string s;
  for (std::size_t i = 0; i < names.size(); ++i) {
    for (int k = 0; k < m.power[i]; ++k) s += (s.empty() ? "" : " * ") + names[i];
  }
  return s;
}

struct Layout {
  int lag = -1;                     // feature index of <y>_t1
  std::vector<std::string> inputs;  // variable names (f, zc)
  std::vector<int> now, before;     // feature indices of <v>_t0 and <v>_t1
};

Layout FindLayout(const sr::Dataset& d) {
  const std::string& t = d.target_name;
  if (t.size() < 4 || t.compare(t.size() - 3, 3, "_t0") != 0) {
    throw srmpc::Error("baseline: the target '" + t + "' is not a NARX target <y>_t0");
  }
  const std::string y = t.substr(0, t.size() - 3);
  Layout l;
  auto index = [&](const std::string& name) {
    for (int f = 0; f < d.features(); ++f) {
      if (d.feature_names[f] == name) return f;
    }
    return -1;
  };
  l.lag = index(y + "_t1");
  if (l.lag < 0) throw srmpc::Error("baseline: no feature " + y + "_t1");
  for (const std::string& name : d.feature_names) {
    if (name.size() < 4 || name.compare(name.size() - 3, 3, "_t0") != 0) continue;
    const std::string v = name.substr(0, name.size() - 3);
    const int before = index(v + "_t1");
    if (before < 0) throw srmpc::Error("baseline: input " + name + " has no " + v + "_t1");
    l.inputs.push_back(v);
    l.now.push_back(index(name));
    l.before.push_back(before);
  }
  if (l.inputs.empty()) throw srmpc::Error("baseline: no input features <u>_t0");
  return l;
}

// Regressor row k of data set d: monomial(u_t0) - monomial(u_t1).
Eigen::MatrixXd Design(const sr::Dataset& d, const Layout& l, const std::vector<Monomial>& ms) {
  Eigen::MatrixXd a(d.rows, static_cast<Eigen::Index>(ms.size()));
  std::vector<double> u0(l.inputs.size()), u1(l.inputs.size());
  for (std::int64_t r = 0; r < d.rows; ++r) {
    for (std::size_t i = 0; i < l.inputs.size(); ++i) {
      u0[i] = d.x[l.now[i] * d.rows + r];
      u1[i] = d.x[l.before[i] * d.rows + r];
    }
    for (std::size_t k = 0; k < ms.size(); ++k)
      a(r, static_cast<Eigen::Index>(k)) = Eval(ms[k], u0) - Eval(ms[k], u1);
  }
  return a;
}

Eigen::VectorXd Increment(const sr::Dataset& d, const Layout& l) {
  Eigen::VectorXd b(d.rows);
  for (std::int64_t r = 0; r < d.rows; ++r) b(r) = d.y[r] - d.x[l.lag * d.rows + r];
  return b;
}

double Mse(const sr::Dataset& d, const Layout& l, const std::vector<Monomial>& ms,
           const Eigen::VectorXd& c) {
  if (d.rows == 0) return std::nan("");
  const Eigen::VectorXd r = Design(d, l, ms) * c - Increment(d, l);
  return r.squaredNorm() / static_cast<double>(d.rows);
}

int RunBaseline(int argc, char** argv) {
  po::options_description flags("srmpc baseline flags");
  flags.add_options()("dataset", po::value<std::string>()->required(),
                      "data-set folder with dataset.json (narx layout)")(
      "target", po::value<std::string>(), "target column (default: dataset.json's target)")(
      "degrees", po::value<std::string>()->default_value("2,3"), "comma-separated degrees of G")(
      "json", "print a JSON object instead of text");
  po::variables_map vm;
  int exit_code = kExitOk;
  if (!ParseFlags(argv[0], "--dataset DIR [--target T] [--degrees 2,3] [--json]", flags, argc, argv,
                  &vm, &exit_code)) {
    return exit_code;
  }
  return RunGuarded(argv[0], [&]() -> int {
    const std::vector<int> degrees =
        ParseIntList("--degrees", vm["degrees"].as<std::string>(), 1, 6);
    const fs::path dir = vm["dataset"].as<std::string>();
    const nlohmann::json meta_json = ReadJsonFile(dir / "dataset.json");
    const JsonReader meta(meta_json, (dir / "dataset.json").string());
    meta.RequireObject();
    const std::string target =
        vm.count("target") ? vm["target"].as<std::string>() : meta.String("target", "");
    if (target.empty()) throw srmpc::Error(dir.string() + ": no target (give --target)");
    const sr::DatasetBundle data = narx::LoadDatasetDir(dir, target);
    const std::string values = meta.String("values", "scaled");
    std::optional<sr::Dataset> test;
    const std::string test_file = meta.Object("splits").String("test", "");
    if (!test_file.empty()) {
      const fs::path p = dir / test_file;
      if (fs::exists(p)) {
        CsvReadOptions o;
        o.allow_non_finite = true;
        const CsvTable table = ReadCsv(p, o);
        if (!table.rows.empty())
          test = sr::DatasetFromTable(table, target, data.train.feature_names);
      }
    }
    const Layout l = FindLayout(data.train);
    std::vector<std::string> args;
    std::string call_now, call_before;
    for (std::size_t i = 0; i < l.inputs.size(); ++i) {
      args.push_back("a" + std::to_string(i));
      call_now += (i ? ", " : "") + data.train.feature_names[l.now[i]];
      call_before += (i ? ", " : "") + data.train.feature_names[l.before[i]];
    }
    const std::string y1 = data.train.feature_names[l.lag];
    const std::string tmpl =
        target + " = " + y1 + " + G(" + call_now + ") - G(" + call_before + ")";
    const sr::TemplateSpec spec = sr::ParseTemplate(tmpl, data.train.feature_names);
    nlohmann::json results = nlohmann::json::array();
    for (int degree : degrees) {
      const std::vector<Monomial> ms = Monomials(static_cast<int>(l.inputs.size()), degree);
      const Eigen::MatrixXd a = Design(data.train, l, ms);
      const Eigen::VectorXd c = a.colPivHouseholderQr().solve(Increment(data.train, l));
      std::string g;
      for (std::size_t k = 0; k < ms.size(); ++k) {
        g += (k ? " + " : "") + sr::FormatNumber(c(static_cast<Eigen::Index>(k))) + " * " +
             MonomialInfix(ms[k], args);
      }
      sr::TemplateParts parts;
      parts.subs = {sr::ParseInfix(g, args)};
      const sr::Expression expanded = sr::ExpandTemplate(spec, parts);
      nlohmann::json coef = nlohmann::json::array();
      for (std::size_t k = 0; k < ms.size(); ++k) {
        coef.push_back({{"monomial", MonomialInfix(ms[k], l.inputs)},
                        {"value", c(static_cast<Eigen::Index>(k))}});
      }
      auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
      results.push_back({{"degree", degree},
                         {"coefficients", coef},
                         {"train_mse", num(Mse(data.train, l, ms, c))},
                         {"validation_mse", data.validation ? num(Mse(*data.validation, l, ms, c))
                                                            : nlohmann::json()},
                         {"test_mse", test ? num(Mse(*test, l, ms, c)) : nlohmann::json()},
                         {"template", tmpl},
                         {"definitions", "G = " + g},
                         {"equation", sr::ToInfix(expanded, data.train.feature_names)}});
    }
    const nlohmann::json out = {{"dataset", dir.string()},
                                {"target", target},
                                {"values", values},
                                {"model",
                                 "y_t0 = y_t1 + G(u_t0) - G(u_t1), G polynomial of degree d (no "
                                 "constant), least squares on train"},
                                {"baselines", results}};
    if (vm.count("json")) {
      PrintJson(out);
      return kExitOk;
    }
    std::cout << "increment-polynomial baselines for " << target << " (" << dir.string() << ", "
              << values << " values)\n"
              << "template: " << tmpl << "\n";
    for (const auto& r : results) {
      auto f = [](const nlohmann::json& v) {
        return v.is_number() ? sr::FormatNumber(v.get<double>()) : std::string("n/a");
      };
      std::cout << "  degree " << r["degree"].get<int>() << " (" << r["coefficients"].size()
                << " coefficients): train MSE " << f(r["train_mse"]) << ", validation MSE "
                << f(r["validation_mse"]) << ", test MSE " << f(r["test_mse"]) << "\n"
                << "    " << r["definitions"].get<std::string>() << "\n";
    }
    return kExitOk;
  });
}

SRMPC_REGISTER_COMMAND("baseline",
                       "least-squares increment polynomials (test MSE baselines for SR fits)",
                       RunBaseline);

}  // namespace
}  // namespace srmpc::cli
