#include "cad/pointcloud2.hpp"

#include <algorithm>
#include <cstring>
#include <optional>
#include <stdexcept>

namespace cad {

namespace {

std::size_t size_of(std::uint8_t datatype) {
  switch (static_cast<FieldType>(datatype)) {
    case FieldType::kInt8: case FieldType::kUInt8: return 1;
    case FieldType::kInt16: case FieldType::kUInt16: return 2;
    case FieldType::kInt32: case FieldType::kUInt32: case FieldType::kFloat32: return 4;
    case FieldType::kFloat64: return 8;
  }
  return 0;
}

template <typename T>
T load(const std::uint8_t* p, bool swap) {
  std::uint8_t bytes[sizeof(T)];
  std::memcpy(bytes, p, sizeof(T));
  if (swap) std::reverse(bytes, bytes + sizeof(T));
  T value;
  std::memcpy(&value, bytes, sizeof(T));
  return value;
}

// Reads one field of one point as float; `swap` when the cloud's byte order is not ours.
float read_as_float(const std::uint8_t* p, std::uint8_t datatype, bool swap) {
  switch (static_cast<FieldType>(datatype)) {
    case FieldType::kInt8: return static_cast<float>(load<std::int8_t>(p, false));
    case FieldType::kUInt8: return static_cast<float>(load<std::uint8_t>(p, false));
    case FieldType::kInt16: return static_cast<float>(load<std::int16_t>(p, swap));
    case FieldType::kUInt16: return static_cast<float>(load<std::uint16_t>(p, swap));
    case FieldType::kInt32: return static_cast<float>(load<std::int32_t>(p, swap));
    case FieldType::kUInt32: return static_cast<float>(load<std::uint32_t>(p, swap));
    case FieldType::kFloat32: return load<float>(p, swap);
    case FieldType::kFloat64: return static_cast<float>(load<double>(p, swap));
  }
  return 0.0f;
}

const PointField* find_field(const CloudLayout& layout, const std::string& name) {
  for (const PointField& field : layout.fields)
    if (field.name == name) return &field;
  return nullptr;
}

void check_field(const PointField& field, const CloudLayout& layout) {
  const std::size_t bytes = size_of(field.datatype);
  if (bytes == 0)
    throw std::invalid_argument("PointCloud2: field '" + field.name + "' has unknown datatype " +
                                std::to_string(field.datatype));
  if (field.count < 1)
    throw std::invalid_argument("PointCloud2: field '" + field.name + "' has count 0");
  if (static_cast<std::size_t>(field.offset) + bytes > layout.point_step)
    throw std::invalid_argument("PointCloud2: field '" + field.name + "' (offset " +
                                std::to_string(field.offset) + ", " + std::to_string(bytes) +
                                " bytes) does not fit in point_step " + std::to_string(layout.point_step));
}

const PointField& required_field(const CloudLayout& layout, const std::string& name) {
  const PointField* field = find_field(layout, name);
  if (field == nullptr) throw std::invalid_argument("PointCloud2: required field '" + name + "' is missing");
  check_field(*field, layout);
  return *field;
}

void check_size(const CloudLayout& layout, std::size_t size) {
  const std::size_t width = layout.width, height = layout.height;
  if (width * height == 0) return;
  if (layout.point_step == 0) throw std::invalid_argument("PointCloud2: point_step is 0");
  if (layout.row_step < width * layout.point_step)
    throw std::invalid_argument("PointCloud2: row_step " + std::to_string(layout.row_step) +
                                " is smaller than width * point_step = " +
                                std::to_string(width * layout.point_step));
  const std::size_t needed = static_cast<std::size_t>(layout.row_step) * height;
  if (size < needed)
    throw std::invalid_argument("PointCloud2: data holds " + std::to_string(size) +
                                " bytes but the header needs row_step * height = " + std::to_string(needed));
}

bool host_is_big_endian() {
  const std::uint16_t probe = 1;
  std::uint8_t first;
  std::memcpy(&first, &probe, 1);
  return first == 0;
}

}  // namespace

std::vector<float> parse_pointcloud2(const CloudLayout& layout, const std::uint8_t* data, std::size_t size) {
  check_size(layout, size);
  const std::size_t n = static_cast<std::size_t>(layout.width) * layout.height;
  std::vector<float> out(n * 4, 0.0f);
  if (n == 0) return out;
  if (data == nullptr) throw std::invalid_argument("PointCloud2: data is empty");
  const PointField* xyz[3] = {&required_field(layout, "x"), &required_field(layout, "y"),
                              &required_field(layout, "z")};
  const PointField* intensity = nullptr;
  for (const std::string& name : kIntensityFieldNames) {
    if ((intensity = find_field(layout, name)) != nullptr) break;
  }
  if (intensity != nullptr) check_field(*intensity, layout);

  const bool swap = layout.is_bigendian != host_is_big_endian();
  float* row = out.data();
  for (std::uint32_t v = 0; v < layout.height; ++v) {
    const std::uint8_t* point = data + static_cast<std::size_t>(v) * layout.row_step;
    for (std::uint32_t u = 0; u < layout.width; ++u, point += layout.point_step, row += 4) {
      for (int c = 0; c < 3; ++c) row[c] = read_as_float(point + xyz[c]->offset, xyz[c]->datatype, swap);
      if (intensity != nullptr) row[3] = read_as_float(point + intensity->offset, intensity->datatype, swap);
    }
  }
  return out;
}

}  // namespace cad
