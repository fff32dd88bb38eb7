// Multi-frame polar pillarization (CAD paper, "Points to Polar Feature Extraction").
#pragma once

#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

#include "cad/buffer.hpp"
#include "cad/grid_spec.hpp"
#include "cad/point_view.hpp"

namespace cad {

// Per-point feature layout (columns of PillarBatch::features).
enum Feature : int { kX, kY, kZ, kIntensity, kRange, kDx, kDy, kDr, kNumFeatures };
inline constexpr std::array<std::string_view, kNumFeatures> kFeatureNames = {
    "x", "y", "z", "intensity", "range", "dx", "dy", "dr"};

// Points kept by the pillarizer, frame-major (all of frame 0 first, in input order, then frame 1 ...).
struct PillarBatch {
  Buffer<float> features;             // M x kNumFeatures, row-major
  Buffer<std::int64_t> pillar_index;  // M; (frame * num_radial + i) * num_directions + j
  Buffer<std::int64_t> frame_counts;  // points kept per frame; sums to M
};

// Per-pillar statistics of the kept points: the input of the CPU-first model, which needs no
// per-point layer (docs/cpu_realtime.md). Channels of PillarStats::values; empty pillars are all 0.
enum Stat : int { kLogCount, kZMax, kZMin, kZMean, kZStd, kDrMean, kIntensityMean, kNumStats };
inline constexpr std::array<std::string_view, kNumStats> kStatNames = {
    "log_count", "z_max", "z_min", "z_mean", "z_std", "dr_mean", "intensity_mean"};

// log_count = log(1 + n); z in metres in the model frame; z_std the population deviation; dr_mean the
// mean of (r - r_c) in radial steps, in [-0.5, 0.5); intensity_mean as given.
// How PillarStats::values is laid out: channels last, frames x num_radial x num_directions x
// kNumStats (what the full-resolution CPU network reads), or planar, frames x kNumStats x num_radial x
// num_directions (what a convolution reads without a transpose: the half-stem network's input).
enum class StatsLayout { kChannelsLast, kPlanar };

struct PillarStats {
  Buffer<float> values;  // frames x the layout's three axes
  std::vector<std::int64_t> frame_counts;  // points kept per frame
};

// frames[0] is the current frame; the others are history. Every frame is moved into the current
// sensor frame with T_k = inv(pose_0) * pose_k (poses must be rigid; the inverse is the rigid one),
// in float32 arithmetic as the features are float32, and points that are non-finite or outside the cylinder
// (min_radius <= r < radius, z_min <= z < z_max) are dropped, and each remaining point gets its
// features and sector pillar. Throws std::invalid_argument on bad input.
// `model_frame` (rigid, current sensor -> the model's frame) moves every point on into the frame the
// model works in: the ground below the LiDAR, levelled (design.md); identity keeps the sensor frame.
PillarBatch pillarize(const std::vector<Frame>& frames, const GridSpec& grid,
                      const Eigen::Matrix4d& model_frame = Eigen::Matrix4d::Identity());

// The same points as pillarize (same transform, crop and pillars), reduced to PillarStats.
PillarStats pillar_stats(const std::vector<Frame>& frames, const GridSpec& grid,
                         const Eigen::Matrix4d& model_frame = Eigen::Matrix4d::Identity(),
                         StatsLayout layout = StatsLayout::kChannelsLast);

}  // namespace cad
