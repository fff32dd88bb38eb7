// libFuzzer harness for the pillarizer and the per-pillar statistics. Input: the grid (radius,
// radial bins, directions, z range, min radius), up to three frames' poses (a translation and a
// yaw), then float32 points (x, y, z, intensity; NaN and Inf included as the bytes give them).
// An invalid grid must throw std::invalid_argument; every kept point's pillar index must lie in the
// grid, the per-frame counts must sum to the points kept, and no sanitizer may report.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <vector>

#include <Eigen/Geometry>

#include "cad/pillarizer.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  cad::fuzz::Input in(data, size);
  cad::GridSpec grid{};
  grid.radius = in.take<std::uint16_t>() / 1000.0;  // 0 .. 65 m
  grid.num_radial = in.take<std::uint8_t>() % 70;  // small grids: the indexing is the same, runs are fast
  grid.num_directions = in.take<std::uint16_t>() % 520;
  grid.z_min = in.take<std::int8_t>() / 10.0;
  grid.z_max = in.take<std::int8_t>() / 10.0;
  grid.min_radius = in.take<std::uint8_t>() / 50.0;
  const int num_frames = 1 + in.take<std::uint8_t>() % 3;
  std::vector<Eigen::Matrix4d> poses;
  for (int f = 0; f < num_frames; ++f) {
    Eigen::Affine3d pose = Eigen::Translation3d(in.take<std::int8_t>() / 8.0, in.take<std::int8_t>() / 8.0, 0.0) *
                           Eigen::AngleAxisd(in.take<std::int8_t>() / 40.0, Eigen::Vector3d::UnitZ());
    poses.push_back(pose.matrix());
  }
  const float model_height = in.take<std::uint8_t>() / 50.0f;
  const std::size_t floats = in.rest_size() / sizeof(float);
  std::vector<float> points(floats);
  if (floats) std::memcpy(points.data(), in.rest(), floats * sizeof(float));
  const std::size_t per_frame = floats / 4 / num_frames;
  std::vector<cad::Frame> frames;
  for (int f = 0; f < num_frames; ++f) {
    frames.push_back({{points.data() + f * per_frame * 4, per_frame, 4, 3}, poses[f]});
  }
  Eigen::Matrix4d model_frame = Eigen::Matrix4d::Identity();
  model_frame(2, 3) = model_height;
  try {
    grid.validate();
  } catch (const std::invalid_argument&) {
    return 0;  // a refused grid: the contract
  }
  const auto batch = cad::pillarize(frames, grid, model_frame);
  const std::int64_t cells = static_cast<std::int64_t>(num_frames) * grid.num_radial * grid.num_directions;
  std::int64_t kept = 0;
  for (std::size_t f = 0; f < batch.frame_counts.size(); ++f) kept += batch.frame_counts.data()[f];
  if (kept != static_cast<std::int64_t>(batch.pillar_index.size())) std::abort();
  for (std::size_t m = 0; m < batch.pillar_index.size(); ++m) {
    const std::int64_t index = batch.pillar_index.data()[m];
    if (index < 0 || index >= cells) std::abort();
    for (int c = 0; c < cad::kNumFeatures; ++c) {
      if (!std::isfinite(batch.features.data()[m * cad::kNumFeatures + c])) std::abort();
    }
  }
  const auto stats = cad::pillar_stats(frames, grid, model_frame);
  if (stats.values.size() != static_cast<std::size_t>(cells) * cad::kNumStats) std::abort();
  // The planar layout holds the same values with the statistics in front of the grid.
  const auto planar = cad::pillar_stats(frames, grid, model_frame, cad::StatsLayout::kPlanar);
  const std::size_t pillars = static_cast<std::size_t>(grid.num_radial) * grid.num_directions;
  for (std::size_t q = 0; q < static_cast<std::size_t>(cells); ++q) {
    const std::size_t frame = q / pillars, pillar = q % pillars;
    for (int c = 0; c < cad::kNumStats; ++c) {
      const float a = stats.values.data()[q * cad::kNumStats + c];
      const float b = planar.values.data()[(frame * cad::kNumStats + c) * pillars + pillar];
      if (!(a == b || (std::isnan(a) && std::isnan(b)))) std::abort();
    }
  }
  return 0;
}
