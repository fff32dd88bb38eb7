#include "cad/pillarizer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>

#include <Eigen/LU>

// The per-point maths is auto-vectorised; on x86-64 an AVX2 clone is picked at load time. Not under
// ASan, whose runtime is not yet up when ifunc resolvers run.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_ADDRESS__)
#define CAD_VECTOR_CLONES [[gnu::target_clones("arch=x86-64-v3", "default")]]
#else
#define CAD_VECTOR_CLONES
#endif

namespace cad {

namespace {

constexpr int kBlock = 256;
constexpr float kPiF = std::numbers::pi_v<float>;
// Error bound (rad) of the kernel's atan2 polynomial, with room for float rounding of its input.
constexpr double kAtanError = 2e-5;

// T_k in float32, computed from the poses in float64 with a fixed order of operations (the numpy
// reference repeats it term by term, so both sides round identically).
struct Transform {
  float m[3][4];
};

Transform rigid_transform(const Eigen::Matrix4d& current, const Eigen::Matrix4d& history) {
  double inv[3][4];  // inv(current) = [R^T, -R^T t] for a rigid pose
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) inv[r][c] = current(c, r);
    inv[r][3] = -(current(0, r) * current(0, 3) + current(1, r) * current(1, 3) + current(2, r) * current(2, 3));
  }
  Transform t{};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) {
      double v = inv[r][0] * history(0, c) + inv[r][1] * history(1, c) + inv[r][2] * history(2, c);
      if (c == 3) v = v + inv[r][3];
      t.m[r][c] = static_cast<float>(v);
    }
  }
  return t;
}

constexpr Transform kIdentity{{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}}};

// Unit vectors of the direction bin edges and centres, and the centre radius of every radial bin.
struct PolarTables {
  std::vector<double> edge_cos, edge_sin, centre_cos, centre_sin, centre_radius;

  explicit PolarTables(const GridSpec& grid) {
    const double step = grid.direction_step();
    for (int j = 0; j <= grid.num_directions; ++j) {
      edge_cos.push_back(std::cos(-std::numbers::pi + j * step));
      edge_sin.push_back(std::sin(-std::numbers::pi + j * step));
    }
    for (int j = 0; j < grid.num_directions; ++j) {
      centre_cos.push_back(std::cos(-std::numbers::pi + (j + 0.5) * step));
      centre_sin.push_back(std::sin(-std::numbers::pi + (j + 0.5) * step));
    }
    for (int i = 0; i < grid.num_radial; ++i) centre_radius.push_back((i + 0.5) * grid.radial_step());
  }

  bool at_or_after_edge(int j, double x, double y) const { return edge_cos[j] * y - edge_sin[j] * x >= 0.0; }

  // The guess is within one bin of the truth; two cross products with the edges settle it.
  int exact_bin(int guess, double x, double y, int n) const {
    if (!at_or_after_edge(guess, x, y)) return guess == 0 ? n - 1 : guess - 1;
    if (at_or_after_edge(guess + 1, x, y)) return guess + 1 == n ? 0 : guess + 1;
    return guess;
  }
};

// Everything the vector pass needs, by value so no store in the loop can alias it.
struct KernelConstants {
  Transform t;
  float radius, min_radius, z_min, z_max, radial_step, inv_direction_step;
  float edge_margin;  // in bins: points nearer a direction edge than this get the exact test
  int num_radial, num_directions;
};

// One block of points, structure-of-arrays, as the vector pass leaves it for the emit pass.
struct Block {
  alignas(64) float x[kBlock], y[kBlock], z[kBlock], intensity[kBlock], range[kBlock];
  alignas(64) int radial[kBlock], direction[kBlock], keep[kBlock], near_edge[kBlock], kept_at[kBlock];
};

// Branch-free per-point maths: transform, crop, radial bin and a direction guess. Stride and
// intensity column are template constants so the interleaved loads vectorise; no table lookups
// here, as gathers would cost more than the rest of the loop.
template <int kStride, int kIntensityColumn>
[[gnu::always_inline]] inline void point_kernel(const float* __restrict rows, int n, const KernelConstants& constants, Block& __restrict b) {
  const KernelConstants c = constants;
  for (int p = 0; p < n; ++p) {
    const float* row = rows + p * kStride;
    const float x = row[0], y = row[1], z = row[2], intensity = row[kIntensityColumn];
    const float tx = c.t.m[0][0] * x + c.t.m[0][1] * y + c.t.m[0][2] * z + c.t.m[0][3];
    const float ty = c.t.m[1][0] * x + c.t.m[1][1] * y + c.t.m[1][2] * z + c.t.m[1][3];
    const float tz = c.t.m[2][0] * x + c.t.m[2][1] * y + c.t.m[2][2] * z + c.t.m[2][3];
    const float r = std::sqrt(tx * tx + ty * ty);
    // v * 0 == 0 is false exactly for NaN and +-inf, and vectorises where isfinite does not.
    const int finite = (x * 0.0f == 0.0f) & (y * 0.0f == 0.0f) & (z * 0.0f == 0.0f) & (intensity * 0.0f == 0.0f);
    const int keep = finite & (tz >= c.z_min) & (tz < c.z_max) & (r >= c.min_radius) & (r < c.radius);
    // Rejected points continue with harmless values so every conversion below stays defined.
    const float rs = keep ? r : 0.0f, xs = keep ? tx : 1.0f, ys = keep ? ty : 0.0f;
    // atan2 to ~1e-5 rad; the emit pass makes the bin exact for points near an edge.
    const float ax = std::fabs(xs), ay = std::fabs(ys);
    const float a = std::min(ax, ay) / std::max(std::max(ax, ay), 1e-30f);
    const float s = a * a;
    float phi = a * (0.9998660f + s * (-0.3302995f + s * (0.1801410f + s * (-0.0851330f + s * 0.0208351f))));
    phi = ay > ax ? 0.5f * kPiF - phi : phi;
    phi = xs < 0.0f ? kPiF - phi : phi;
    phi = ys < 0.0f ? -phi : phi;
    const float position = (phi + kPiF) * c.inv_direction_step;
    // A point on the axis (r == 0: no direction; drivers send (0, 0, 0) for no return) takes the
    // bin of angle 0, as the contract says, and skips the edge test, for which it lies on every edge.
    const int on_axis = rs == 0.0f;
    const int guess = std::min(std::max(static_cast<int>(position), 0), c.num_directions - 1);
    const int j = on_axis ? c.num_directions / 2 : guess;
    const float within = position - static_cast<float>(guess);
    b.x[p] = tx, b.y[p] = ty, b.z[p] = tz, b.intensity[p] = intensity, b.range[p] = r;
    b.radial[p] = std::min(static_cast<int>(rs / c.radial_step), c.num_radial - 1);  // r < radius can round up
    b.direction[p] = j;
    b.keep[p] = keep;
    // (1 - on_axis), not !on_axis: GCC 12 does not vectorise the loop with the logical not in it.
    b.near_edge[p] = keep & (1 - on_axis) & ((within < c.edge_margin) | (within > 1.0f - c.edge_margin));
  }
}

// Numpy's (N, 4) rows: the common case.
CAD_VECTOR_CLONES
void kernel_xyzi(const float* rows, int n, const KernelConstants& c, Block& b) { point_kernel<4, 3>(rows, n, c, b); }

// pcl::PointXYZI rows (x y z pad intensity pad pad pad).
CAD_VECTOR_CLONES
void kernel_pcl_xyzi(const float* rows, int n, const KernelConstants& c, Block& b) { point_kernel<8, 4>(rows, n, c, b); }

// Calls sink(b, p, i, j) for every kept point p of a block, with its exact pillar (i, j).
template <typename Sink>
[[gnu::always_inline]] inline void for_each_kept(Block& b, int n, int num_directions, const PolarTables& tables,
                                                 Sink& sink) {
  int m = 0;
  for (int p = 0; p < n; ++p) {  // compaction without branches: the keep pattern is unpredictable
    b.kept_at[m] = p;
    m += b.keep[p];
  }
  for (int q = 0; q < m; ++q) {
    const int p = b.kept_at[q];
    int j = b.direction[p];
    if (b.near_edge[p]) j = tables.exact_bin(j, b.x[p], b.y[p], num_directions);  // rare, so well predicted
    sink(b, p, b.radial[p], j);
  }
}

// Writes each kept point's features and pillar index (pillarize).
struct FeatureSink {
  const PolarTables& tables;
  int num_directions;
  float* features;
  std::int64_t* index;
  std::int64_t frame_offset = 0;

  void operator()(const Block& b, int p, int i, int j) {
    const double x = b.x[p], y = b.y[p];
    const double rc = tables.centre_radius[i];
    float* out = features;
    out[kX] = b.x[p];
    out[kY] = b.y[p];
    out[kZ] = b.z[p];
    out[kIntensity] = b.intensity[p];
    out[kRange] = b.range[p];
    out[kDx] = static_cast<float>(x - rc * tables.centre_cos[j]);
    out[kDy] = static_cast<float>(y - rc * tables.centre_sin[j]);
    out[kDr] = static_cast<float>(static_cast<double>(b.range[p]) - rc);
    *index++ = frame_offset + static_cast<std::int64_t>(i) * num_directions + j;
    features += kNumFeatures;
  }
};

// Sums per pillar of one frame (pillar_stats), 32 bytes so two share a cache line. z is summed as
// the offset from the pillar's first point, so float sums keep a flat pillar's spread at 0.
struct alignas(32) PillarSums {
  float count = 0, z0 = 0, dz = 0, dzz = 0;
  float z_min = std::numeric_limits<float>::infinity(), z_max = -std::numeric_limits<float>::infinity();
  float dr = 0, intensity = 0;
};

struct StatsSink {
  int num_directions;
  float inv_radial_step;
  std::vector<PillarSums>& sums;
  const float* centre_radius;  // float copy of tables.centre_radius

  void operator()(const Block& b, int p, int i, int j) {
    PillarSums& s = sums[static_cast<std::size_t>(i) * num_directions + j];
    const float z = b.z[p];
    s.z0 = s.count == 0.0f ? z : s.z0;
    const float d = z - s.z0;
    s.count += 1.0f;
    s.dz += d;
    s.dzz += d * d;
    s.z_min = std::min(s.z_min, z);
    s.z_max = std::max(s.z_max, z);
    s.dr += (b.range[p] - centre_radius[i]) * inv_radial_step;
    s.intensity += b.intensity[p];
  }
};

Transform to_float(const Eigen::Matrix4d& m) {
  Transform t{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) t.m[r][c] = static_cast<float>(m(r, c));
  return t;
}

void validate_rigid(const Eigen::Matrix4d& pose, const std::string& which) {
  if (!pose.allFinite()) throw std::invalid_argument("pillarize: " + which + " is not finite");
  const Eigen::RowVector4d bottom = pose.row(3);
  if ((bottom - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-9)
    throw std::invalid_argument("pillarize: " + which + " is not homogeneous (last row must be 0 0 0 1)");
  const Eigen::Matrix3d rotation = pose.topLeftCorner<3, 3>();
  if ((rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3 ||
      rotation.determinant() < 0.0)
    throw std::invalid_argument("pillarize: " + which + " is not rigid (rotation block must be orthonormal)");
}

void validate_frames(const std::vector<Frame>& frames) {
  if (frames.empty()) throw std::invalid_argument("pillarize: need at least one frame (the current one)");
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const Frame& frame = frames[k];
    const std::string which = "frame " + std::to_string(k);
    validate_rigid(frame.pose, "pose of " + which);
    const PointView& v = frame.points;
    if (v.count > 0 && v.data == nullptr) throw std::invalid_argument("pillarize: " + which + " has points but no data");
    if (!((v.stride == 4 && v.intensity_offset == 3) || (v.stride == 8 && v.intensity_offset == 4)))
      throw std::invalid_argument("pillarize: " + which + " has an unsupported point layout (need x y z i, or PCL XYZI)");
  }
}

// What every frame's pass shares, after validation: the kernel constants, and each frame's move
// into the model frame.
struct FramePlan {
  KernelConstants constants;
  std::vector<Transform> moves;  // moves[k]: frame k -> the model frame
};

FramePlan plan_frames(const std::vector<Frame>& frames, const GridSpec& grid, const Eigen::Matrix4d& model_frame) {
  grid.validate();
  validate_frames(frames);
  validate_rigid(model_frame, "model frame");
  const bool sensor_frame = model_frame.isIdentity(0.0);
  // Poses of the model frame in odom: history frame k lands at inv(pose_0 * inv(M)) * pose_k = M T_k.
  Eigen::Matrix4d reference = frames[0].pose;
  if (!sensor_frame) {
    Eigen::Matrix4d inverse = Eigen::Matrix4d::Identity();
    inverse.topLeftCorner<3, 3>() = model_frame.topLeftCorner<3, 3>().transpose();
    inverse.topRightCorner<3, 1>() = -inverse.topLeftCorner<3, 3>() * model_frame.topRightCorner<3, 1>();
    reference = frames[0].pose * inverse;
  }
  FramePlan plan{KernelConstants{kIdentity, static_cast<float>(grid.radius), static_cast<float>(grid.min_radius),
                                 static_cast<float>(grid.z_min), static_cast<float>(grid.z_max),
                                 static_cast<float>(grid.radial_step()), static_cast<float>(1.0 / grid.direction_step()),
                                 // atan error plus float rounding of the bin position (< num_directions * 2^-23)
                                 static_cast<float>(kAtanError / grid.direction_step() + grid.num_directions * 0x1p-21),
                                 grid.num_radial, grid.num_directions},
                 {}};
  for (std::size_t k = 0; k < frames.size(); ++k)  // the current frame is the reference: no round trip
    plan.moves.push_back(k == 0 ? (sensor_frame ? kIdentity : to_float(model_frame))
                                : rigid_transform(reference, frames[k].pose));
  return plan;
}

// The vector kernel over frame k's points; `sink` receives the kept ones.
template <typename Sink>
void visit_frame(const std::vector<Frame>& frames, std::size_t k, const FramePlan& plan, const PolarTables& tables,
                 Block& block, Sink& sink) {
  KernelConstants c = plan.constants;
  c.t = plan.moves[k];
  const PointView& points = frames[k].points;
  const auto kernel = points.stride == 4 ? kernel_xyzi : kernel_pcl_xyzi;
  for (std::size_t start = 0; start < points.count; start += kBlock) {
    const int n = static_cast<int>(std::min<std::size_t>(kBlock, points.count - start));
    kernel(points.data + start * points.stride, n, c, block);
    for_each_kept(block, n, c.num_directions, tables, sink);
  }
}

// Turns one frame's sums into its values, N_r x N_phi x kNumStats (channels last) or kNumStats x
// N_r x N_phi (planar); empty pillars are all 0. The pass also empties the sums for the next frame
// (only the pillars it finds filled: the rest are empty already) and returns the points they held,
// so no separate pass over the 1.5 MB of sums is paid per frame.
std::int64_t write_stats(std::vector<PillarSums>& sums, float* values, StatsLayout layout) {
  const bool planar = layout == StatsLayout::kPlanar;
  const std::size_t pillars = sums.size();
  const std::size_t channel = planar ? pillars : 1, pillar = planar ? 1 : kNumStats;
  std::int64_t kept = 0;
  for (std::size_t q = 0; q < pillars; ++q) {
    PillarSums& s = sums[q];
    float* v = values + q * pillar;
    if (s.count == 0.0f) {  // most pillars of a sparse scan: no log1p, sqrt or division for them
      for (int k = 0; k < kNumStats; ++k) v[k * channel] = 0.0f;
      continue;
    }
    const float inv = 1.0f / s.count;
    const float mean_offset = s.dz * inv;
    v[kLogCount * channel] = std::log1p(s.count);
    v[kZMax * channel] = s.z_max;
    v[kZMin * channel] = s.z_min;
    v[kZMean * channel] = s.z0 + mean_offset;
    v[kZStd * channel] = std::sqrt(std::max(s.dzz * inv - mean_offset * mean_offset, 0.0f));
    v[kDrMean * channel] = s.dr * inv;
    v[kIntensityMean * channel] = s.intensity * inv;
    kept += static_cast<std::int64_t>(s.count);
    s = PillarSums{};
  }
  return kept;
}

}  // namespace

PillarBatch pillarize(const std::vector<Frame>& frames, const GridSpec& grid, const Eigen::Matrix4d& model_frame) {
  grid.validate();  // before anything is sized by it
  std::size_t total = 0;
  for (const Frame& frame : frames) total += frame.points.count;
  PillarBatch out;
  // Sized for the worst case without initialisation, trimmed at the end without reallocating.
  out.features.resize(total * kNumFeatures);
  out.pillar_index.resize(total);
  const PolarTables tables(grid);
  const std::int64_t pillars_per_frame = static_cast<std::int64_t>(grid.num_radial) * grid.num_directions;
  FeatureSink sink{tables, grid.num_directions, out.features.data(), out.pillar_index.data()};
  const FramePlan plan = plan_frames(frames, grid, model_frame);
  auto block = std::make_unique<Block>();
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const std::int64_t* frame_start = sink.index;
    sink.frame_offset = static_cast<std::int64_t>(k) * pillars_per_frame;
    visit_frame(frames, k, plan, tables, *block, sink);
    out.frame_counts.push_back(sink.index - frame_start);
  }
  out.pillar_index.resize(static_cast<std::size_t>(sink.index - out.pillar_index.data()));
  out.features.resize(out.pillar_index.size() * kNumFeatures);
  return out;
}

PillarStats pillar_stats(const std::vector<Frame>& frames, const GridSpec& grid, const Eigen::Matrix4d& model_frame,
                         StatsLayout layout) {
  const FramePlan plan = plan_frames(frames, grid, model_frame);
  const PolarTables tables(grid);
  const std::size_t pillars = static_cast<std::size_t>(grid.num_radial) * grid.num_directions;
  PillarStats out;
  out.values.resize(frames.size() * kNumStats * pillars);
  std::vector<PillarSums> sums(pillars);
  const std::vector<float> centre_radius(tables.centre_radius.begin(), tables.centre_radius.end());
  StatsSink sink{grid.num_directions, static_cast<float>(1.0 / grid.radial_step()), sums, centre_radius.data()};
  auto block = std::make_unique<Block>();
  // One thread: reducing frames in parallel made CADModel.infer slower, the second thread taking
  // the core the inference backend's pool had just used (docs/cpu_realtime.md).
  for (std::size_t k = 0; k < frames.size(); ++k) {  // sums start empty and write_stats empties them
    visit_frame(frames, k, plan, tables, *block, sink);
    out.frame_counts.push_back(write_stats(sums, out.values.data() + k * kNumStats * pillars, layout));
  }
  return out;
}

}  // namespace cad
