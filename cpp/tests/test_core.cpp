// C++-side checks of what Python cannot reach: the PCL adapter (pillarize and pillar_stats; with
// -DCAD_WITH_PCL=ON, as make test-native builds it) and the core's own error paths.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "cad/pillarizer.hpp"
#include "cad/pointcloud2.hpp"
#ifdef CAD_WITH_PCL
#include "cad/pcl_adapters.hpp"
#endif

namespace {

int failures = 0;

void check(bool ok, const char* what) {
  std::printf("%s %s\n", ok ? "ok  " : "FAIL", what);
  if (!ok) ++failures;
}

template <typename F>
bool throws_invalid_argument(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument&) {
    return true;
  }
  return false;
}

const cad::GridSpec kGrid{15.0, 128, 384, -3.0, 3.0, 0.0};

#ifdef CAD_WITH_PCL
// A point at the centre of pillar (i, j) lands there with zero offsets, through a PCL cloud.
void pcl_cloud_bins_like_numpy_rows() {
  const int i = 40, j = 100;
  const double r = (i + 0.5) * kGrid.radial_step();
  const double phi = -std::numbers::pi + (j + 0.5) * kGrid.direction_step();
  pcl::PointCloud<pcl::PointXYZI> cloud;
  pcl::PointXYZI p;
  p.x = static_cast<float>(r * std::cos(phi));
  p.y = static_cast<float>(r * std::sin(phi));
  p.z = 0.25f;
  p.intensity = 7.0f;
  cloud.push_back(p);
  cloud.push_back(p);
  const cad::PillarBatch batch = cad::pillarize({cad::Frame{cad::view_of(cloud), Eigen::Matrix4d::Identity()}}, kGrid);
  check(batch.pillar_index.size() == 2, "pcl: both points kept");
  check(batch.pillar_index[1] == static_cast<std::int64_t>(i) * 384 + j, "pcl: pillar index of the centre point");
  check(batch.features[cad::kIntensity] == 7.0f && batch.features[cad::kZ] == 0.25f, "pcl: intensity and z read through stride");
  check(std::fabs(batch.features[cad::kDr]) < 1e-5f, "pcl: radial offset from the centre is zero");
}

void model_frame_lifts_the_ground_to_zero() {
  // A PCL cloud's road 1.73 m below the sensor lands at z = 0 in the ground frame below it.
  pcl::PointCloud<pcl::PointXYZI> cloud;
  pcl::PointXYZI p;
  p.x = 6.0f, p.y = -2.0f, p.z = -1.73f, p.intensity = 1.0f;
  cloud.push_back(p);
  Eigen::Matrix4d ground = Eigen::Matrix4d::Identity();
  ground(2, 3) = 1.73;
  const cad::PillarBatch batch =
      cad::pillarize({cad::Frame{cad::view_of(cloud), Eigen::Matrix4d::Identity()}}, kGrid, ground);
  check(batch.pillar_index.size() == 1 && std::fabs(batch.features[cad::kZ]) < 1e-6f, "model frame: road at z = 0");
  check(std::fabs(batch.features[cad::kRange] - std::hypot(6.0f, 2.0f)) < 1e-5f, "model frame: range kept");
  Eigen::Matrix4d scaled = Eigen::Matrix4d::Identity();
  scaled(0, 0) = 2.0;
  check(throws_invalid_argument([&] {
          cad::pillarize({cad::Frame{cad::view_of(cloud), Eigen::Matrix4d::Identity()}}, kGrid, scaled);
        }), "model frame: a non-rigid transform is refused");
}

// Two PCL points in one pillar, through the statistics path: count, z range, mean, spread.
void pillar_stats_of_a_pcl_pillar() {
  const int i = 40, j = 100;
  const double r = (i + 0.5) * kGrid.radial_step();
  const double phi = -std::numbers::pi + (j + 0.5) * kGrid.direction_step();
  pcl::PointCloud<pcl::PointXYZI> cloud;
  for (float z : {0.2f, 0.6f}) {
    pcl::PointXYZI p;
    p.x = static_cast<float>(r * std::cos(phi)), p.y = static_cast<float>(r * std::sin(phi)), p.z = z;
    p.intensity = 4.0f;
    cloud.push_back(p);
  }
  const cad::PillarStats stats =
      cad::pillar_stats({cad::Frame{cad::view_of(cloud), Eigen::Matrix4d::Identity()}}, kGrid);
  const float* v = stats.values.data() + (static_cast<std::size_t>(i) * 384 + j) * cad::kNumStats;
  check(stats.values.size() == 128u * 384u * cad::kNumStats && stats.frame_counts[0] == 2, "stats: shape and count");
  check(std::fabs(v[cad::kLogCount] - std::log(3.0f)) < 1e-6f, "stats: log(1 + n)");
  check(v[cad::kZMin] == 0.2f && v[cad::kZMax] == 0.6f, "stats: z range");
  check(std::fabs(v[cad::kZMean] - 0.4f) < 1e-6f && std::fabs(v[cad::kZStd] - 0.2f) < 1e-6f, "stats: mean, spread");
  check(v[cad::kIntensityMean] == 4.0f && std::fabs(v[cad::kDrMean]) < 1e-4f, "stats: intensity, radial offset");
  check(v[cad::kNumStats] == 0.0f, "stats: the next pillar is empty and all zero");
  check(throws_invalid_argument([&] { cad::pillar_stats({}, kGrid); }), "stats: no frames");
}

#endif  // CAD_WITH_PCL

void bad_inputs_throw() {
  const float row[4] = {1, 0, 0, 0};
  const cad::PointView one{row, 1, 4, 3};
  Eigen::Matrix4d nan_pose = Eigen::Matrix4d::Identity();
  nan_pose(0, 3) = std::nan("");
  check(throws_invalid_argument([&] { cad::pillarize({}, kGrid); }), "no frames");
  check(throws_invalid_argument([&] { cad::pillarize({cad::Frame{one, nan_pose}}, kGrid); }), "non-finite pose");
  check(throws_invalid_argument([&] {
          cad::pillarize({cad::Frame{cad::PointView{nullptr, 3, 4, 3}, Eigen::Matrix4d::Identity()}}, kGrid);
        }), "points without data");
  check(throws_invalid_argument([&] {
          cad::pillarize({cad::Frame{cad::PointView{row, 1, 5, 3}, Eigen::Matrix4d::Identity()}}, kGrid);
        }), "unsupported point layout");
  cad::GridSpec bad = kGrid;
  bad.num_directions = 0;
  check(throws_invalid_argument([&] { cad::pillarize({cad::Frame{one, Eigen::Matrix4d::Identity()}}, bad); }),
        "invalid grid");
  const cad::CloudLayout layout{{{"x", 0, 7, 1}, {"y", 4, 7, 1}, {"z", 8, 7, 1}}, 1, 2, 12, 24, false};
  std::vector<std::uint8_t> short_buffer(20);
  check(throws_invalid_argument([&] { cad::parse_pointcloud2(layout, short_buffer.data(), short_buffer.size()); }),
        "PointCloud2 buffer shorter than its header");
}

}  // namespace

int main() {
#ifdef CAD_WITH_PCL
  pcl_cloud_bins_like_numpy_rows();
  model_frame_lifts_the_ground_to_zero();
  pillar_stats_of_a_pcl_pillar();
#endif
  bad_inputs_throw();
  std::printf("%d failed\n", failures);
  return failures == 0 ? 0 : 1;
}
