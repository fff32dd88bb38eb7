// A non-owning view of a point array, so numpy buffers and PCL clouds feed the core without copies.
#pragma once

#include <cstddef>

#include <Eigen/Core>

namespace cad {

// Point p has x, y, z at data[p * stride + 0..2] and intensity at data[p * stride + intensity_offset].
// The pillarizer takes the two layouts met in practice: rows of x y z i (stride 4, numpy) and
// pcl::PointXYZI (stride 8, intensity at 4); see pcl_adapters.hpp.
struct PointView {
  const float* data = nullptr;
  std::size_t count = 0;
  std::size_t stride = 4;
  std::size_t intensity_offset = 3;
};

// One LiDAR frame in its own sensor frame, with the sensor -> odom pose at its capture time.
struct Frame {
  PointView points;
  Eigen::Matrix4d pose;
};

}  // namespace cad
