// srmpc._core: the compiled half of the Python package (python/srmpc/ is the other half).
#include <pybind11/pybind11.h>

#include "bindings.h"

PYBIND11_MODULE(_core, m) {
  m.doc() =
      "srmpc's C++ engine: symbolic regression (sr_engine), the dense QP solver (qp) and "
      "the NARX model runtime (narx). Use the package `srmpc`, not this module.";
  srmpc::python::BindSr(m);
  srmpc::python::BindQp(m);
  srmpc::python::BindModels(m);
}
