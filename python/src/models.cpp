// srmpc._core, model runtime: narx::NarxModel (a front member in physical units, the scaler of
// its data set applied on the way in and out) and the models manifest (narx/manifest.h), for
// srmpc.load_front(...).model() and srmpc.load_models(manifest) (python/srmpc/models.py).
#include <pybind11/stl.h>

#include "bindings.h"
#include "srmpc/narx/manifest.h"
#include "srmpc/narx/model.h"

namespace srmpc::python {
namespace {

narx::MemberSelection Selection(const py::object& rule, const py::object& complexity,
                                const py::object& index) {
  const int given = static_cast<int>(!rule.is_none()) + static_cast<int>(!complexity.is_none()) +
                    static_cast<int>(!index.is_none());
  if (given > 1) throw py::value_error("give at most one of rule, complexity or index");
  if (!complexity.is_none()) return narx::MemberSelection::Complexity(py::cast<int>(complexity));
  if (!index.is_none()) return narx::MemberSelection::Index(py::cast<int>(index));
  return narx::MemberSelection::Rule(rule.is_none() ? std::string("best")
                                                    : py::cast<std::string>(rule));
}

py::array_t<double> Evaluate(const narx::NarxModel& model, const DoubleArray& X) {
  const int r = model.num_regressors();
  const std::int64_t n = CheckMatrix(X, r, "X");
  py::array_t<double> out(n);
  const double* x = X.data();
  double* y = out.mutable_data();
  for (std::int64_t i = 0; i < n; ++i) y[i] = model.Evaluate(x + i * r);
  return out;
}

py::tuple ValueAndGradient(const narx::NarxModel& model, const DoubleArray& X) {
  const int r = model.num_regressors();
  const std::int64_t n = CheckMatrix(X, r, "X");
  py::array_t<double> values(n);
  py::array_t<double> grads({n, static_cast<std::int64_t>(r)});
  for (std::int64_t i = 0; i < n; ++i) {
    values.mutable_data()[i] =
        model.ValueAndGradient(X.data() + i * r, grads.mutable_data() + i * r);
  }
  return py::make_tuple(values, grads);
}

}  // namespace

void BindModels(py::module_& m) {
  py::class_<narx::NarxModel>(m, "NarxModel", "A NARX model in physical units (narx::NarxModel)")
      .def_static(
          "from_file",
          [](const std::string& path, const py::object& rule, const py::object& complexity,
             const py::object& index) {
            return narx::NarxModel::FromFile(path, Selection(rule, complexity, index));
          },
          py::arg("path"), py::arg("rule") = py::none(), py::arg("complexity") = py::none(),
          py::arg("index") = py::none())
      .def_property_readonly("output", &narx::NarxModel::output)
      .def_property_readonly("source", &narx::NarxModel::source)
      .def_property_readonly("complexity", &narx::NarxModel::complexity)
      .def_property_readonly("regressors",
                             [](const narx::NarxModel& mo) {
                               std::vector<std::string> names;
                               for (const auto& r : mo.regressors()) names.push_back(r.name);
                               return names;
                             })
      .def("infix", &narx::NarxModel::Infix)
      .def("evaluate", &Evaluate, py::arg("X"),
           "y(t) for each row of X (physical regressors, in the order of `regressors`).")
      .def("value_and_gradient", &ValueAndGradient, py::arg("X"),
           "(values (n,), gradients (n, len(regressors))) in physical units.");

  m.def(
      "load_manifest",
      [](const std::string& path) {
        const narx::ModelsManifest man = narx::ReadManifest(path);
        py::dict pairs;
        for (const auto& [name, pair] : man.pairs) {
          py::dict models;
          for (const auto& [output, mm] : pair.models) {
            models[py::str(output)] =
                narx::NarxModel::FromFile(man.ResolveFront(mm.front), mm.select);
          }
          py::dict p;
          p["zone"] = pair.zone;
          p["models"] = models;
          pairs[py::str(name)] = p;
        }
        py::dict controllers;
        for (const auto& [name, c] : man.controllers) {
          py::dict d;
          d["nominal"] = c.nominal;
          d["constraints"] = c.constraints;
          d["zones"] = c.zones;
          controllers[py::str(name)] = d;
        }
        py::dict out;
        out["inputs"] = man.inputs;
        out["outputs"] = man.outputs;
        out["pairs"] = pairs;
        out["controllers"] = controllers;
        return out;
      },
      py::arg("path"), "Reads a models manifest and loads every model it names.");
}

}  // namespace srmpc::python
