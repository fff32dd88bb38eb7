// numpy <-> std::vector for the two binding modules: no copies on the way out, checked shapes in.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

namespace cad::bindings {

namespace py = pybind11;

// Hands a vector to numpy without copying; the capsule frees it with the array.
template <typename Vector, typename T = typename Vector::value_type>
py::array_t<T> to_numpy(Vector&& values, std::vector<py::ssize_t> shape) {
  if (values.empty()) return py::array_t<T>(shape);
  auto* owned = new Vector(std::move(values));
  py::capsule owner(owned, [](void* p) { delete static_cast<Vector*>(p); });
  return py::array_t<T>(shape, owned->data(), owner);
}

// `a` as a C-contiguous (N, columns) array of T (converted when it is another dtype).
template <typename T>
py::array_t<T, py::array::c_style> rows_of(const py::array& a, py::ssize_t columns, const char* what) {
  auto rows = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(a);
  if (!rows || rows.ndim() != 2 || rows.shape(1) != columns)
    throw py::value_error(std::string(what) + " must have shape (N, " + std::to_string(columns) + ")");
  return rows;
}

}  // namespace cad::bindings
