// The one binding file: converts numpy/buffers to core types and back. No logic lives here.
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "cad/pillarizer.hpp"
#include "cad/pointcloud2.hpp"
#include "cad/raycast.hpp"

namespace py = pybind11;

namespace {

// Hands a vector to numpy without copying; the capsule frees it with the array.
template <typename Vector, typename T = typename Vector::value_type>
py::array_t<T> to_numpy(Vector&& values, std::vector<py::ssize_t> shape) {
  if (values.empty()) return py::array_t<T>(shape);
  auto* owned = new Vector(std::move(values));
  py::capsule owner(owned, [](void* p) { delete static_cast<Vector*>(p); });
  return py::array_t<T>(shape, owned->data(), owner);
}

cad::PointView view_of_frame(const py::array& points, std::size_t k) {
  const std::string which = "frame " + std::to_string(k);
  if (!py::isinstance<py::array_t<float>>(points))
    throw py::value_error(which + ": points must be float32 (native byte order), got dtype " +
                          std::string(py::str(points.dtype())));
  if (points.ndim() != 2 || points.shape(1) != 4)
    throw py::value_error(which + ": points must have shape (N, 4) for x, y, z, intensity, got " +
                          std::string(py::str(points.attr("shape"))));
  if (!(points.flags() & py::array::c_style))
    throw py::value_error(which + ": points must be C-contiguous");
  return cad::PointView{static_cast<const float*>(points.data()), static_cast<std::size_t>(points.shape(0)), 4, 3};
}

Eigen::Matrix4d as_matrix4(const py::array& pose, const std::string& which) {
  const auto as_double = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(pose);
  if (!as_double || as_double.ndim() != 2 || as_double.shape(0) != 4 || as_double.shape(1) != 4)
    throw py::value_error(which + " must be a 4x4 float array");
  Eigen::Matrix4d out;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out(r, c) = as_double.at(r, c);
  return out;
}

struct NativeInput {
  std::vector<cad::Frame> frames;
  cad::GridSpec grid;
  Eigen::Matrix4d model_frame;
};

NativeInput native_input(const std::vector<py::array>& points, const std::vector<py::array>& poses, double radius,
                         int num_radial, int num_directions, double z_min, double z_max, double min_radius,
                         const py::array& model_frame) {
  if (points.size() != poses.size())
    throw py::value_error("pillarize: got " + std::to_string(points.size()) + " frames but " +
                          std::to_string(poses.size()) + " poses");
  NativeInput in{{}, {radius, num_radial, num_directions, z_min, z_max, min_radius}, as_matrix4(model_frame, "model_frame")};
  for (std::size_t k = 0; k < points.size(); ++k)
    in.frames.push_back(cad::Frame{view_of_frame(points[k], k), as_matrix4(poses[k], "frame " + std::to_string(k) + ": pose")});
  return in;
}

py::tuple pillarize(const std::vector<py::array>& points, const std::vector<py::array>& poses,
                    double radius, int num_radial, int num_directions, double z_min, double z_max,
                    double min_radius, const py::array& model_frame) {
  const NativeInput in =
      native_input(points, poses, radius, num_radial, num_directions, z_min, z_max, min_radius, model_frame);
  cad::PillarBatch batch;
  {
    py::gil_scoped_release release;
    batch = cad::pillarize(in.frames, in.grid, in.model_frame);
  }
  const auto m = static_cast<py::ssize_t>(batch.pillar_index.size());
  const auto f = static_cast<py::ssize_t>(batch.frame_counts.size());
  return py::make_tuple(to_numpy(std::move(batch.features), {m, cad::kNumFeatures}),
                        to_numpy(std::move(batch.pillar_index), {m}),
                        to_numpy(std::move(batch.frame_counts), {f}));
}

py::tuple pillar_stats(const std::vector<py::array>& points, const std::vector<py::array>& poses, double radius,
                       int num_radial, int num_directions, double z_min, double z_max, double min_radius,
                       const py::array& model_frame) {
  const NativeInput in =
      native_input(points, poses, radius, num_radial, num_directions, z_min, z_max, min_radius, model_frame);
  cad::PillarStats stats;
  {
    py::gil_scoped_release release;
    stats = cad::pillar_stats(in.frames, in.grid, in.model_frame);
  }
  const auto f = static_cast<py::ssize_t>(stats.frame_counts.size());
  return py::make_tuple(to_numpy(std::move(stats.values), {f, py::ssize_t{num_radial}, py::ssize_t{num_directions}, py::ssize_t{cad::kNumStats}}),
                        to_numpy(std::move(stats.frame_counts), {f}));
}

void validate_grid(double radius, int num_radial, int num_directions, double z_min, double z_max,
                   double min_radius) {
  cad::GridSpec{radius, num_radial, num_directions, z_min, z_max, min_radius}.validate();
}

py::array_t<float> parse_pointcloud2(const py::buffer& data, const std::vector<py::tuple>& fields,
                                     std::uint32_t height, std::uint32_t width, std::uint32_t point_step,
                                     std::uint32_t row_step, bool is_bigendian) {
  cad::CloudLayout layout{{}, height, width, point_step, row_step, is_bigendian};
  for (const py::tuple& field : fields) {
    if (field.size() != 4) throw py::value_error("PointCloud2: each field must be (name, offset, datatype, count)");
    layout.fields.push_back(cad::PointField{field[0].cast<std::string>(), field[1].cast<std::uint32_t>(),
                                            field[2].cast<std::uint8_t>(), field[3].cast<std::uint32_t>()});
  }
  const py::buffer_info info = data.request();
  if (info.ndim != 1 || (info.size > 0 && info.strides[0] != info.itemsize))
    throw py::value_error("PointCloud2: data must be a one-dimensional contiguous byte buffer");
  const auto size = static_cast<std::size_t>(info.size * info.itemsize);
  std::vector<float> rows;
  {
    py::gil_scoped_release release;
    rows = cad::parse_pointcloud2(layout, static_cast<const std::uint8_t*>(info.ptr), size);
  }
  const auto n = static_cast<py::ssize_t>(rows.size() / 4);
  return to_numpy(std::move(rows), {n, 4});
}

template <typename T>
py::array_t<T, py::array::c_style> rows_of(const py::array& a, py::ssize_t columns, const char* what) {
  auto rows = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(a);
  if (!rows || rows.ndim() != 2 || rows.shape(1) != columns)
    throw py::value_error(std::string(what) + " must have shape (N, " + std::to_string(columns) + ")");
  return rows;
}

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

PYBIND11_MODULE(_native, m) {
  m.doc() = "Native core of the CAD obstacle layer (pillarizer, PointCloud2 decoding).";
  m.attr("__version__") = CAD_VERSION;
  py::list names;
  for (std::string_view name : cad::kFeatureNames) names.append(std::string(name));
  m.attr("FEATURE_NAMES") = py::tuple(names);
  py::list stat_names;
  for (std::string_view name : cad::kStatNames) stat_names.append(std::string(name));
  m.attr("STAT_NAMES") = py::tuple(stat_names);
  m.attr("MAX_DIRECTIONS") = cad::GridSpec::kMaxDirections;
  m.def("_pillarize", &pillarize, py::arg("points"), py::arg("poses"), py::arg("radius"),
        py::arg("num_radial"), py::arg("num_directions"), py::arg("z_min"), py::arg("z_max"),
        py::arg("min_radius"), py::arg("model_frame"));
  m.def("_pillar_stats", &pillar_stats, py::arg("points"), py::arg("poses"), py::arg("radius"),
        py::arg("num_radial"), py::arg("num_directions"), py::arg("z_min"), py::arg("z_max"),
        py::arg("min_radius"), py::arg("model_frame"));
  m.def("_validate_grid", &validate_grid, py::arg("radius"), py::arg("num_radial"),
        py::arg("num_directions"), py::arg("z_min"), py::arg("z_max"), py::arg("min_radius"));
  py::class_<cad::HeightField, std::shared_ptr<cad::HeightField>>(m, "_HeightField")
      .def(py::init(&make_height_field), py::arg("x0"), py::arg("y0"), py::arg("resolution"), py::arg("surface"),
           py::arg("void_floor"), py::arg("block_cells") = 16);
  m.def("_cast_rays", &cast_rays, py::arg("ground"), py::arg("boxes"), py::arg("cylinders"), py::arg("origins"),
        py::arg("directions"), py::arg("max_range"));
  m.def("_parse_pointcloud2", &parse_pointcloud2, py::arg("data"), py::arg("fields"), py::arg("height"),
        py::arg("width"), py::arg("point_step"), py::arg("row_step"), py::arg("is_bigendian"));
}
