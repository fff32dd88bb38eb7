// cad_train.sim._raycast: the simulator's LiDAR ray caster. It lives on the training side; the runtime
// never casts rays. Converts numpy arrays to core types and back; no logic here.
#include <cstdint>
#include <memory>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "cad/raycast.hpp"
#include "numpy_arrays.hpp"

namespace py = pybind11;
using cad::bindings::rows_of;

namespace {

std::shared_ptr<cad::HeightField> make_height_field(double x0, double y0, double resolution, const py::array& surface,
                                                    const py::array& void_floor, int block_cells) {
  auto s = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(surface);
  auto v = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(void_floor);
  if (!s || !v || s.ndim() != 2 || v.ndim() != 2 || s.shape(0) != v.shape(0) || s.shape(1) != v.shape(1))
    throw py::value_error("HeightField: surface and void_floor must be 2-D arrays of one shape (ny, nx)");
  const cad::HeightFieldSpec spec{x0, y0, resolution, static_cast<int>(s.shape(1)), static_cast<int>(s.shape(0))};
  return std::make_shared<cad::HeightField>(spec, std::vector<float>(s.data(), s.data() + s.size()),
                                            std::vector<float>(v.data(), v.data() + v.size()), block_cells);
}

py::tuple cast_rays(const cad::HeightField& ground, const py::array& boxes, const py::array& cylinders,
                    const py::array& origins, const py::array& directions, double max_range) {
  const auto b = rows_of<double>(boxes, 8, "boxes (cx, cy, yaw, hx, hy, z0, z1, object_id)");
  const auto c = rows_of<double>(cylinders, 6, "cylinders (cx, cy, radius, z0, z1, object_id)");
  const auto o = rows_of<double>(origins, 3, "origins");
  const auto d = rows_of<double>(directions, 3, "directions");
  if (o.shape(0) != d.shape(0)) throw py::value_error("cast_rays: origins and directions differ in length");
  std::vector<cad::Box> box_list;
  for (py::ssize_t i = 0; i < b.shape(0); ++i)
    box_list.push_back({b.at(i, 0), b.at(i, 1), b.at(i, 2), b.at(i, 3), b.at(i, 4), b.at(i, 5), b.at(i, 6),
                        static_cast<std::uint32_t>(b.at(i, 7))});
  std::vector<cad::Cylinder> cylinder_list;
  for (py::ssize_t i = 0; i < c.shape(0); ++i)
    cylinder_list.push_back({c.at(i, 0), c.at(i, 1), c.at(i, 2), c.at(i, 3), c.at(i, 4),
                             static_cast<std::uint32_t>(c.at(i, 5))});
  std::vector<cad::Ray> rays(static_cast<std::size_t>(o.shape(0)));
  for (py::ssize_t i = 0; i < o.shape(0); ++i)
    rays[i] = {o.at(i, 0), o.at(i, 1), o.at(i, 2), d.at(i, 0), d.at(i, 1), d.at(i, 2)};
  std::vector<cad::Hit> hits;
  {
    py::gil_scoped_release release;
    hits = cad::cast_rays(ground, box_list, cylinder_list, rays, max_range);
  }
  const auto n = static_cast<py::ssize_t>(hits.size());
  py::array_t<double> range(n);
  py::array_t<float> cos_incidence(n);
  py::array_t<std::uint32_t> object_id(n);
  py::array_t<std::uint8_t> kind(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    range.mutable_at(i) = hits[i].range;
    cos_incidence.mutable_at(i) = static_cast<float>(hits[i].cos_incidence);
    object_id.mutable_at(i) = hits[i].object_id;
    kind.mutable_at(i) = static_cast<std::uint8_t>(hits[i].kind);
  }
  return py::make_tuple(range, cos_incidence, object_id, kind);
}

}  // namespace

PYBIND11_MODULE(_raycast, m) {
  m.doc() = "The cad-sim ray caster: first hits of LiDAR rays on a height field, boxes and cylinders.";
  py::class_<cad::HeightField, std::shared_ptr<cad::HeightField>>(m, "_HeightField")
      .def(py::init(&make_height_field), py::arg("x0"), py::arg("y0"), py::arg("resolution"), py::arg("surface"),
           py::arg("void_floor"), py::arg("block_cells") = 16);
  m.def("_cast_rays", &cast_rays, py::arg("ground"), py::arg("boxes"), py::arg("cylinders"), py::arg("origins"),
        py::arg("directions"), py::arg("max_range"));
}
