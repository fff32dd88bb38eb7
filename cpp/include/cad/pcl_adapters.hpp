// Zero-copy views of PCL clouds, for C++ callers that already hold pcl::PointCloud data.
#pragma once

#include <cstddef>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "cad/point_view.hpp"

namespace cad {

inline PointView view_of(const pcl::PointCloud<pcl::PointXYZI>& cloud) {
  static_assert(sizeof(pcl::PointXYZI) % sizeof(float) == 0);
  // PointXYZI is not standard-layout (offsetof is not portable there): measure on an instance.
  const pcl::PointXYZI probe;
  const auto intensity_offset = static_cast<std::size_t>(&probe.intensity - &probe.x);
  return PointView{cloud.empty() ? nullptr : &cloud.points.front().x, cloud.size(),
                   sizeof(pcl::PointXYZI) / sizeof(float), intensity_offset};
}

}  // namespace cad
