// Decoding of raw sensor_msgs/PointCloud2 buffers into x, y, z, intensity rows. No ROS dependency.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace cad {

// sensor_msgs/PointField datatype codes.
enum class FieldType : std::uint8_t {
  kInt8 = 1, kUInt8 = 2, kInt16 = 3, kUInt16 = 4, kInt32 = 5, kUInt32 = 6, kFloat32 = 7, kFloat64 = 8
};

struct PointField {
  std::string name;
  std::uint32_t offset;
  std::uint8_t datatype;
  std::uint32_t count;
};

struct CloudLayout {
  std::vector<PointField> fields;
  std::uint32_t height;
  std::uint32_t width;
  std::uint32_t point_step;
  std::uint32_t row_step;
  bool is_bigendian;
};

// Field names tried, in order, for the intensity column; a cloud with none of them gets zeros.
inline const std::vector<std::string> kIntensityFieldNames = {"intensity", "i", "reflectivity",
                                                               "remission"};

// Returns height * width rows of (x, y, z, intensity) as float32, row-major. Non-finite points are
// kept (the pillarizer drops them). Throws std::invalid_argument when the layout is inconsistent
// with itself or with the buffer size.
std::vector<float> parse_pointcloud2(const CloudLayout& layout, const std::uint8_t* data,
                                     std::size_t size);

}  // namespace cad
