// The three parts of srmpc._core (python/src/module.cpp) and what they share.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

namespace srmpc::python {

namespace py = pybind11;

// C-contiguous float64 arrays (numpy converts other dtypes and layouts on the way in).
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

void BindSr(py::module_& m);      // sr.cpp: fit, Front
void BindQp(py::module_& m);      // qp.cpp: solve_qp, read_qp_problem
void BindModels(py::module_& m);  // models.cpp: NarxModel, load_manifest

// Checks that `a` is 2-D with `cols` columns (cols < 0: any) and returns its row count;
// throws py::value_error naming `what` otherwise.
inline std::int64_t CheckMatrix(const DoubleArray& a, int cols, const char* what) {
  if (a.ndim() != 2) throw py::value_error(std::string(what) + " must be a 2-D array");
  if (cols >= 0 && a.shape(1) != cols) {
    throw py::value_error(std::string(what) + " has " + std::to_string(a.shape(1)) +
                          " columns, expected " + std::to_string(cols));
  }
  return a.shape(0);
}

}  // namespace srmpc::python
