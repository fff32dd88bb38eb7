// cad_layer._native: what the runtime calls (the PointCloud2 decoder, the pillarizer, the per-pillar
// statistics and the grid they share). Converts numpy/buffers to core types and back; no logic here.
#include <cstring>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "cad/pillarizer.hpp"
#include "cad/pointcloud2.hpp"
#include "numpy_arrays.hpp"

namespace py = pybind11;
using cad::bindings::to_numpy;

namespace {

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

NativeInput native_input(const std::vector<py::array>& points, const std::vector<py::array>& poses,
                         const cad::GridSpec& grid, const py::array& model_frame) {
  if (points.size() != poses.size())
    throw py::value_error("pillarize: got " + std::to_string(points.size()) + " frames but " +
                          std::to_string(poses.size()) + " poses");
  NativeInput in{{}, grid, as_matrix4(model_frame, "model_frame")};
  for (std::size_t k = 0; k < points.size(); ++k)
    in.frames.push_back(cad::Frame{view_of_frame(points[k], k), as_matrix4(poses[k], "frame " + std::to_string(k) + ": pose")});
  return in;
}

py::tuple pillarize(const std::vector<py::array>& points, const std::vector<py::array>& poses,
                    const cad::GridSpec& grid, const py::array& model_frame) {
  const NativeInput in = native_input(points, poses, grid, model_frame);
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

py::tuple pillar_stats(const std::vector<py::array>& points, const std::vector<py::array>& poses,
                       const cad::GridSpec& grid, const py::array& model_frame, bool planar) {
  const NativeInput in = native_input(points, poses, grid, model_frame);
  cad::PillarStats stats;
  const auto layout = planar ? cad::StatsLayout::kPlanar : cad::StatsLayout::kChannelsLast;
  {
    py::gil_scoped_release release;
    stats = cad::pillar_stats(in.frames, in.grid, in.model_frame, layout);
  }
  const auto f = static_cast<py::ssize_t>(stats.frame_counts.size());
  const py::ssize_t r = grid.num_radial, d = grid.num_directions, c = cad::kNumStats;
  auto values = planar ? to_numpy(std::move(stats.values), {f, c, r, d}) : to_numpy(std::move(stats.values), {f, r, d, c});
  return py::make_tuple(std::move(values), to_numpy(std::move(stats.frame_counts), {f}));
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

}  // namespace

PYBIND11_MODULE(_native, m) {
  m.doc() = "Native core of the CAD runtime: PointCloud2 decoding, the pillarizer, per-pillar statistics.";
  m.attr("__version__") = CAD_VERSION;
  py::list names;
  for (std::string_view name : cad::kFeatureNames) names.append(std::string(name));
  m.attr("FEATURE_NAMES") = py::tuple(names);
  py::list stat_names;
  for (std::string_view name : cad::kStatNames) stat_names.append(std::string(name));
  m.attr("STAT_NAMES") = py::tuple(stat_names);
  m.attr("MAX_DIRECTIONS") = cad::GridSpec::kMaxDirections;
  // The grid crosses the boundary as one object, validated once when it is made.
  py::class_<cad::GridSpec>(m, "_Grid")
      .def(py::init([](double radius, int num_radial, int num_directions, double z_min, double z_max,
                       double min_radius) {
             cad::GridSpec grid{radius, num_radial, num_directions, z_min, z_max, min_radius};
             grid.validate();
             return grid;
           }),
           py::arg("radius"), py::arg("num_radial"), py::arg("num_directions"), py::arg("z_min"), py::arg("z_max"),
           py::arg("min_radius"))
      .def_readonly("radius", &cad::GridSpec::radius)
      .def_readonly("num_radial", &cad::GridSpec::num_radial)
      .def_readonly("num_directions", &cad::GridSpec::num_directions)
      .def_readonly("z_min", &cad::GridSpec::z_min)
      .def_readonly("z_max", &cad::GridSpec::z_max)
      .def_readonly("min_radius", &cad::GridSpec::min_radius)
      .def(py::pickle(
          [](const cad::GridSpec& g) {
            return py::make_tuple(g.radius, g.num_radial, g.num_directions, g.z_min, g.z_max, g.min_radius);
          },
          [](const py::tuple& t) {
            if (t.size() != 6) throw py::value_error("_Grid: a pickled grid has 6 values");
            cad::GridSpec grid{t[0].cast<double>(), t[1].cast<int>(),    t[2].cast<int>(),
                               t[3].cast<double>(), t[4].cast<double>(), t[5].cast<double>()};
            grid.validate();
            return grid;
          }));
  m.def("_pillarize", &pillarize, py::arg("points"), py::arg("poses"), py::arg("grid"), py::arg("model_frame"));
  m.def("_pillar_stats", &pillar_stats, py::arg("points"), py::arg("poses"), py::arg("grid"), py::arg("model_frame"),
        py::arg("planar") = false);
  m.def("_parse_pointcloud2", &parse_pointcloud2, py::arg("data"), py::arg("fields"), py::arg("height"),
        py::arg("width"), py::arg("point_step"), py::arg("row_step"), py::arg("is_bigendian"));
}
