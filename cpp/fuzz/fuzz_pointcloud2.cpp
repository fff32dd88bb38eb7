// libFuzzer harness for the PointCloud2 decoder. Input: a field count, the fields (a name from a
// table, offset, datatype, count), height, width, point_step, row_step, is_bigendian, then the data.
// A layout the decoder refuses must throw std::invalid_argument (pybind11 makes it a ValueError);
// anything else that escapes, any sanitizer report or a wrong output size is a finding.
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "cad/pointcloud2.hpp"
#include "fuzz_input.hpp"

namespace {
const char* kNames[] = {"x", "y", "z", "intensity", "i", "reflectivity", "remission", "ring", "t", ""};
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  cad::fuzz::Input in(data, size);
  cad::CloudLayout layout{};
  const int fields = in.take<std::uint8_t>() % 12;
  for (int k = 0; k < fields; ++k) {
    cad::PointField field;
    field.name = kNames[in.take<std::uint8_t>() % (sizeof(kNames) / sizeof(kNames[0]))];
    field.offset = in.take<std::uint16_t>();
    field.datatype = in.take<std::uint8_t>();
    field.count = in.take<std::uint8_t>();
    layout.fields.push_back(field);
  }
  layout.height = in.take<std::uint16_t>();
  layout.width = in.take<std::uint16_t>();
  layout.point_step = in.take<std::uint16_t>();
  layout.row_step = in.take<std::uint32_t>();
  layout.is_bigendian = in.take<std::uint8_t>() & 1;
  try {
    const auto rows = cad::parse_pointcloud2(layout, in.rest(), in.rest_size());
    if (rows.size() != static_cast<std::size_t>(layout.height) * layout.width * 4) std::abort();
  } catch (const std::invalid_argument&) {
    // a refused layout: the contract
  }
  return 0;
}
