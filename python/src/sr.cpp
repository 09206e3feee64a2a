// srmpc._core, symbolic regression: fit() runs sr::RunSearch on numpy data and returns a Front,
// the wrapper of sr::ParetoFront that python/srmpc/regressor.py builds the estimator on
// (evaluation, infix/LaTeX/sympy forms, the "srmpc.pareto_front" JSON of sr::WriteFront).
//
// fit() releases the GIL and runs the search on a worker thread; the calling thread wakes every
// 50 ms, takes the GIL and calls PyErr_CheckSignals, so Ctrl-C (SIGINT, which Python handles on
// its main thread) sets RunControl::stop: the search ends at its next opportunity and the front
// found so far is returned, like `srmpc fit` on SIGINT (apps/srmpc/cmd_fit.cpp).
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <exception>
#include <future>
#include <iostream>
#include <thread>

#include <glog/logging.h>
#include <pybind11/stl.h>
#include <nlohmann/json.hpp>

#include "bindings.h"
#include "srmpc/common/error.h"
#include "srmpc/common/json_io.h"
#include "srmpc/sr_engine/dataset.h"
#include "srmpc/sr_engine/export.h"
#include "srmpc/sr_engine/expression.h"
#include "srmpc/sr_engine/interpreter.h"
#include "srmpc/sr_engine/options.h"
#include "srmpc/sr_engine/pareto.h"
#include "srmpc/sr_engine/progress.h"
#include "srmpc/sr_engine/search.h"

namespace srmpc::python {
namespace {

const sr::FrontMember& Member(const sr::ParetoFront& f, int index) {
  if (index < 0 || index >= static_cast<int>(f.members.size())) {
    throw py::index_error("member index " + std::to_string(index) +
                          " out of range (the front has " + std::to_string(f.members.size()) +
                          " members)");
  }
  return f.members[static_cast<std::size_t>(index)];
}

// Values of member `index` on the rows of X (n x features): EvaluateRow row by row, so the
// result of a row does not depend on the other rows, and NaN/Inf propagate (no protection).
py::array_t<double> Predict(const sr::ParetoFront& f, const DoubleArray& X, int index) {
  const sr::Expression& e = Member(f, index).expr;
  const int nf = static_cast<int>(f.features.size());
  const std::int64_t n = CheckMatrix(X, nf, "X");
  py::array_t<double> out(n);
  const double* x = X.data();
  double* y = out.mutable_data();
  {
    py::gil_scoped_release release;
    for (std::int64_t i = 0; i < n; ++i) y[i] = sr::EvaluateRow(e, x + i * nf);
  }
  return out;
}

py::dict SummaryDict(const sr::SearchSummary& s) {
  py::dict d;
  d["status"] = std::string(sr::ToString(s.status));
  d["message"] = s.message;
  d["iterations"] = s.iterations;
  d["evaluations"] = s.evaluations;
  d["seconds"] = s.seconds;
  d["evaluations_per_second"] = s.evaluations_per_second;
  d["baseline_loss"] = s.baseline_loss;
  return d;
}

// fit(X, y, feature_names, target_name, options_json, verbosity, threads, progress_interval)
py::tuple Fit(const DoubleArray& X, const DoubleArray& y, const std::vector<std::string>& names,
              const std::string& target, const std::string& options_json, int verbosity,
              int threads, double progress_interval) {
  const std::int64_t n = CheckMatrix(X, static_cast<int>(names.size()), "X");
  if (y.ndim() != 1 || y.shape(0) != n)
    throw py::value_error("y must be 1-D with one value per row of X");
  if (n < 1) throw py::value_error("fit needs at least one row");
  const std::string source = "srmpc.SymbolicRegressor options";
  sr::SearchOptions options =
      sr::OptionsFromJson(srmpc::ParseJsonText(options_json, source), source);
  std::string error;
  if (!options.IsValid(&error)) throw srmpc::Error(source + ": " + error);

  const int nf = static_cast<int>(names.size());
  std::vector<std::vector<double>> columns(static_cast<std::size_t>(nf),
                                           std::vector<double>(static_cast<std::size_t>(n)));
  const double* x = X.data();
  for (std::int64_t i = 0; i < n; ++i) {
    for (int f = 0; f < nf; ++f)
      columns[static_cast<std::size_t>(f)][static_cast<std::size_t>(i)] = x[i * nf + f];
  }
  sr::DatasetBundle data;
  data.train = sr::MakeDataset(columns, std::vector<double>(y.data(), y.data() + n), names);
  data.train.source = "python";
  data.train.target_name = target;
  data.metadata = {{"source", "python"},
                   {"target", target},
                   {"features", names},
                   {"n_train", n},
                   {"n_validation", 0}};

  std::atomic<bool> stop{false};
  sr::RunControl control;
  control.threads = threads;
  control.stop = &stop;
  control.progress_interval_seconds = progress_interval;
  sr::ProgressPrinter printer(std::cerr, ::isatty(STDERR_FILENO) == 1);
  if (verbosity > 0) control.progress = [&](const sr::ProgressInfo& i) { printer(i); };
  // As in `srmpc fit`: Ceres reports early refit terminations through glog; the outcome is in
  // the summaries already.
  FLAGS_minloglevel = google::GLOG_FATAL;

  sr::SearchResult result;
  std::exception_ptr failure;
  bool interrupted = false;
  {
    py::gil_scoped_release release;
    std::promise<void> done;
    std::future<void> finished = done.get_future();
    std::thread worker([&] {
      try {
        result = sr::RunSearch(data.train, options, control);
      } catch (...) {
        failure = std::current_exception();
      }
      done.set_value();
    });
    while (finished.wait_for(std::chrono::milliseconds(50)) != std::future_status::ready) {
      py::gil_scoped_acquire acquire;
      if (PyErr_CheckSignals() != 0) {
        // KeyboardInterrupt (or another signal handler's exception): stop and keep the front.
        PyErr_Clear();
        interrupted = true;
        stop.store(true);
      }
    }
    worker.join();
  }
  if (failure) std::rethrow_exception(failure);
  if (interrupted && verbosity > 0) {
    std::cerr << "srmpc: interrupted; keeping the front found so far\n";
  }
  return py::make_tuple(sr::MakeFront(result, options, data), SummaryDict(result.summary));
}

std::string ToJsonString(const sr::ParetoFront& f) { return sr::FrontToJson(f).dump(); }
sr::ParetoFront FromJsonString(const std::string& text, const std::string& source) {
  return sr::FrontFromJson(srmpc::ParseJsonText(text, source), source);
}

using FrontClass = py::class_<sr::ParetoFront>;

// The front's file I/O and its read-only fields.
void BindFrontFields(FrontClass* front) {
  (*front)
      .def_static(
          "read", [](const std::string& path) { return sr::ReadFront(path); }, py::arg("path"),
          "Reads a front JSON file (sr::ReadFront).")
      .def_static("from_json_string", &FromJsonString, py::arg("text"),
                  py::arg("source") = "<string>")
      .def(
          "write",
          [](const sr::ParetoFront& f, const std::string& path) { sr::WriteFront(path, f); },
          py::arg("path"), "Writes the front JSON file atomically (sr::WriteFront).")
      .def("to_json_string", &ToJsonString)
      .def_readonly("features", &sr::ParetoFront::features)
      .def_readonly("target", &sr::ParetoFront::target)
      .def_readonly("producer", &sr::ParetoFront::producer)
      .def_readonly("seed", &sr::ParetoFront::seed)
      .def_readonly("model_selection", &sr::ParetoFront::model_selection)
      .def_property_readonly("options_json",
                             [](const sr::ParetoFront& f) { return f.options.dump(); })
      .def_property_readonly("dataset_json",
                             [](const sr::ParetoFront& f) { return f.dataset.dump(); })
      .def_property_readonly("search_json",
                             [](const sr::ParetoFront& f) { return f.search.dump(); });
}

// The members as Python values.
void BindFrontMembers(FrontClass* front) {
  (*front)
      .def("__len__", [](const sr::ParetoFront& f) { return f.members.size(); })
      .def(
          "members",
          [](const sr::ParetoFront& f) {
            py::list out;
            for (const sr::FrontMember& mem : f.members) {
              py::dict d;
              d["complexity"] = mem.complexity;
              d["loss"] = mem.loss;
              d["validation_loss"] = mem.validation_loss;
              d["score"] = mem.score;
              d["equation"] = sr::ToInfix(mem.expr, f.features);
              out.append(d);
            }
            return out;
          },
          "One dict per member (complexity, loss, validation_loss, score, equation), simplest "
          "first.");
}

// Member selection by rule or complexity (sr::SelectMember).
void BindFrontSelection(FrontClass* front) {
  (*front)
      .def(
          "select",
          [](const sr::ParetoFront& f, const std::string& rule) {
            return sr::SelectMember(f, sr::MemberSelection::Rule(rule), "front");
          },
          py::arg("rule"), "Index of the member a rule (best, accuracy, score) selects.")
      .def(
          "select_complexity",
          [](const sr::ParetoFront& f, int c) {
            return sr::SelectMember(f, sr::MemberSelection::Complexity(c), "front");
          },
          py::arg("complexity"));
}

// Predictions and the exporters, and pickling through the JSON form.
void BindFrontExports(FrontClass* front) {
  (*front)
      .def("predict", &Predict, py::arg("X"), py::arg("index"),
           "Values of member `index` on the rows of X (n x len(features)).")
      .def(
          "infix",
          [](const sr::ParetoFront& f, int i) {
            return sr::ToInfix(Member(f, i).expr, f.features);
          },
          py::arg("index"))
      .def(
          "latex",
          [](const sr::ParetoFront& f, int i) {
            return sr::ToLatex(Member(f, i).expr, f.features);
          },
          py::arg("index"))
      .def(
          "sympy",
          [](const sr::ParetoFront& f, int i) {
            return sr::ToSympy(Member(f, i).expr, f.features);
          },
          py::arg("index"), "A string sympy.parse_expr reads (sr::ToSympy).")
      .def(
          "c_code",
          [](const sr::ParetoFront& f, int i, const std::string& name) {
            return sr::ToCFunction(Member(f, i).expr, f.features, name);
          },
          py::arg("index"), py::arg("function_name") = "srmpc_model")
      .def(
          "table",
          [](const sr::ParetoFront& f, const std::string& rule) { return sr::FrontTable(f, rule); },
          py::arg("rule"))
      .def(py::pickle([](const sr::ParetoFront& f) { return ToJsonString(f); },
                      [](const std::string& s) { return FromJsonString(s, "<pickle>"); }));
}

}  // namespace

void BindSr(py::module_& m) {
  py::register_exception<srmpc::Error>(m, "SrmpcError", PyExc_ValueError);

  FrontClass front(m, "Front", "A Pareto front (sr::ParetoFront)");
  BindFrontFields(&front);
  BindFrontMembers(&front);
  BindFrontSelection(&front);
  BindFrontExports(&front);

  m.def("fit", &Fit, py::arg("X"), py::arg("y"), py::arg("feature_names"), py::arg("target_name"),
        py::arg("options_json"), py::arg("verbosity") = 1, py::arg("threads") = 0,
        py::arg("progress_interval") = 1.0,
        "Runs the search (GIL released; Ctrl-C stops it and keeps the front). Returns "
        "(Front, summary dict).");
  m.def(
      "default_options_json", [] { return sr::ToJson(sr::SearchOptions{}).dump(); },
      "The engine's default options (sr::SearchOptions) as JSON.");
}

}  // namespace srmpc::python
